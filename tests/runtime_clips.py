"""For the runtime playback tests: the shared clips compressed once per session (in a temporary folder), pose
comparison, and allocation counting."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
from conftest import DATA
from numba.core.runtime import rtsys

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
TOL = 1e-6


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


def assert_pose(pose, expected, what: str) -> None:
    """Poses equal to ``TOL``; a rotation may be either sign (at a key's own time two segments meet, each
    bringing its points into its own hemisphere)."""
    for got, want, part in zip(pose, expected, ("rotations", "translations", "scales"), strict=True):
        diff = np.abs(np.asarray(got, np.float64) - want).max(axis=-1, initial=0.0)
        if part == "rotations":
            diff = np.minimum(diff, np.abs(np.asarray(got, np.float64) + want).max(axis=-1, initial=0.0))
        err = float(diff.max(initial=0.0))
        assert err <= TOL, f"{what}: {part} differ by {err:.3g}"


def allocations(run_frames, empty_call) -> tuple[int, int, int]:
    """What ``run_frames()`` allocates beyond what as many calls of ``empty_call()`` (the same Numba dispatch,
    no work) do: ``(bytes it keeps, bytes its peak goes over the empty call's, Numba runtime allocations)``
    (counted by Numba when ``NUMBA_NRT_STATS`` is set, as ``conftest`` does before Numba loads).
    ``run_frames`` returns how many kernel calls it made. (Numba wraps every array argument in a runtime
    record when it enters compiled code: those are the dispatch's, not the kernel's.)"""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        base, _ = tracemalloc.get_traced_memory()
        nrt = rtsys.get_allocation_stats().alloc
        empty_call()
        nrt_per_call = rtsys.get_allocation_stats().alloc - nrt
        _, dispatch_peak = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        nrt = rtsys.get_allocation_stats().alloc
        before, _ = tracemalloc.get_traced_memory()
        calls = run_frames()
        after, peak = tracemalloc.get_traced_memory()
        nrt = rtsys.get_allocation_stats().alloc - nrt
    finally:
        tracemalloc.stop()
    return after - before, (peak - before) - (dispatch_peak - base), nrt - calls * nrt_per_call
