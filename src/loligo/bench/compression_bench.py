"""The compressor against ACL 2.1 on the shared clips: sizes, ratios, errors and compression time per clip.

ACL's figures come from ``../shared/reference/acl-2.1.0-shared-{clips,bvh}.csv`` (its own tool, default
settings, same clips). Sizes are counted as ACL counts them: raw = 10 float32 per bone per sample, compressed =
the whole ``.lanim`` without names (also given with names). Time is the ``compress`` call alone, on one core.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from loligo.anim.clip import Clip
from loligo.anim.error import measure_error
from loligo.anim.offline import compress
from loligo.anim.skeleton import Skeleton
from loligo.bench.shared import BVH_UNITS, shared_dir
from loligo.io import load_clip

SETS = {"acl": "acl-2.1.0-shared-clips.csv", "bvh": "acl-2.1.0-shared-bvh.csv"}


def shared_clip(data: Path, group: str, name: str) -> Clip:
    """A shared clip in metres: ``group`` ``"acl"`` (centimetres) or ``"bvh"`` (units above)."""
    if group == "bvh":
        return load_clip(data / "bvh" / f"{name}.bvh", unit=BVH_UNITS[name])
    return load_clip(data / "acl" / f"{name}.acl.sjson", unit=0.01)


def read_reference(path: Path) -> dict[str, dict[str, float]]:
    """ACL's rows by clip name (the TOTAL row left out)."""
    with open(path, newline="") as f:
        return {r["clip"]: {k: float(v) for k, v in r.items() if k != "clip" and v} for r in csv.DictReader(f)
                if r["clip"] != "TOTAL"}  # fmt: skip


def _warm_up() -> None:
    # Numba compiles on first use: keep that out of the first clip's time.
    sk = Skeleton(["a", "b"], [-1, 0])
    t = np.linspace(0.0, 1.0, 40)
    rot = np.zeros((40, 2, 4))
    rot[..., 2], rot[..., 3] = np.sin(t)[:, None], np.cos(t)[:, None]
    clip = Clip(sk, 30.0, rot, np.stack([np.stack([t, t, t], -1)] * 2, 1))
    for profile in ("default", "bitsquid"):
        compress(clip, profile=profile).decompress()


def run(
    data: Path | None = None, reference: Path | None = None, profiles: tuple[str, ...] = ("default", "bitsquid"),
    error: float = 1e-4, shell: float = 0.03, on_step: Callable[[str], None] | None = None,
) -> dict:  # fmt: skip
    """Compress every clip ACL was measured on with each profile; rows and per-set totals (ours and ACL's).

    ``data`` and ``reference`` default to the shared folder's (:func:`loligo.bench.shared.shared_dir`).
    """
    data = data or shared_dir() / "data"
    reference = reference or shared_dir() / "reference"
    _warm_up()
    rows = []
    for group, csv_name in SETS.items():
        for name, acl in read_reference(reference / csv_name).items():
            clip = shared_clip(data, group, name)
            for profile in profiles:
                start = time.perf_counter()
                compressed = compress(clip, error=error, shell=shell, profile=profile)
                seconds = time.perf_counter() - start
                report = measure_error(clip, compressed.decompress(), shell=shell)
                sizes = compressed.sizes()
                rows.append({
                    "set": group, "clip": name, "profile": profile, "bones": clip.num_bones,
                    "samples": clip.num_samples, "raw_bytes": clip.raw_size, "compressed_bytes": sizes["compressed"],
                    "bytes_with_names": sizes["total"], "ratio": clip.raw_size / sizes["compressed"],
                    "max_error_cm": report.max * 100, "p99_error_cm": report.p99 * 100, "seconds": seconds,
                    "mb_per_s": clip.raw_size / 1e6 / seconds, "acl_bytes": int(acl["compressed_bytes"]),
                    "acl_ratio": acl["ratio"], "acl_max_error_cm": acl["max_error_cm"], "acl_ms": acl["compress_ms"],
                    "size_vs_acl": sizes["compressed"] / acl["compressed_bytes"],
                })  # fmt: skip
                if on_step:
                    on_step(f"{name} {profile}")
    totals = []
    for group in SETS:
        for profile in profiles:
            sel = [r for r in rows if r["set"] == group and r["profile"] == profile]
            raw = sum(r["raw_bytes"] for r in sel)
            ours = sum(r["compressed_bytes"] for r in sel)
            acl = sum(r["acl_bytes"] for r in sel)
            seconds = sum(r["seconds"] for r in sel)
            totals.append({
                "set": group, "profile": profile, "clips": len(sel), "raw_bytes": raw, "compressed_bytes": ours,
                "bytes_with_names": sum(r["bytes_with_names"] for r in sel), "ratio": raw / ours,
                "acl_bytes": acl, "acl_ratio": raw / acl, "max_error_cm": max(r["max_error_cm"] for r in sel),
                "acl_max_error_cm": max(r["acl_max_error_cm"] for r in sel),
                "clips_over_threshold": sum(r["max_error_cm"] > error * 100 for r in sel),
                "worst_size_vs_acl": max(r["size_vs_acl"] for r in sel), "seconds": seconds,
                "mb_per_s": raw / 1e6 / seconds,
            })  # fmt: skip
    return {"error_cm": error * 100, "shell_cm": shell * 100, "rows": rows, "totals": totals}


def count_clips(reference: Path | None = None) -> int:
    """How many clips :func:`run` compresses per profile."""
    reference = reference or shared_dir() / "reference"
    return sum(len(read_reference(reference / n)) for n in SETS.values())
