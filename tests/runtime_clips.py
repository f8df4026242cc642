"""The shared clips compressed once per test session (in a temporary folder), for the runtime playback tests."""

from __future__ import annotations

from pathlib import Path

from conftest import DATA

from loligo.anim.offline.compress import compress
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.bench.compression_bench import shared_clip
from loligo.bench.shared import BVH_UNITS

ACL_CLIPS = sorted(p.name[: -len(".acl.sjson")] for p in (DATA / "acl").glob("*.acl.sjson") if "track_list" not in p.name
                   and p.name != "format_reference.acl.sjson")  # fmt: skip
BVH_CLIPS = sorted(BVH_UNITS)
# (name, profile, error in metres): every shared clip with the default profile, and the variants that bring the
# other track encodings into the stream (SPARSE at 1 cm on the 120 fps clips, BITSQUID with the post's profile).
CASES = [(n, "default", 1e-4) for n in ACL_CLIPS + BVH_CLIPS] + [
    ("12_01", "default", 1e-2),
    ("pymo_AV_8Walk_Meredith_HVHA_Rep1", "default", 1e-2),
    ("pybvh_bvh_test2", "default", 1e-4),
    ("12_01", "bitsquid", 1e-2),
    ("bvhpython_test_mocapbank", "bitsquid", 1e-2),
]
CASES = list(dict.fromkeys(CASES))


def case_id(case: tuple[str, str, float]) -> str:
    name, profile, error = case
    return f"{name}-{profile}-{error * 100:g}cm"


def compressed(folder: Path, case: tuple[str, str, float]) -> CompressedClip:
    """The clip of ``case`` compressed, read from ``folder`` when an earlier test already compressed it."""
    path = folder / f"{case_id(case)}.lanim"
    if not path.exists():
        name, profile, error = case
        clip = shared_clip(DATA, "bvh" if name in BVH_UNITS else "acl", name)
        compress(clip, profile=profile, error=error).save(path)
    return CompressedClip.load(path)
