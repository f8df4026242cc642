"""Peak memory of ``loligo inspect`` and ``loligo compress`` per bone sample, measured on real subprocesses.

Each command runs on 01_01 (2752 samples x 31 bones) and on the same skeleton cut to its first 2 samples, in its
own process; the peak resident set size of each comes from ``wait4``. The difference divided by the difference
in bone samples is the memory a bone sample costs (the interpreter, NumPy, Numba and the code are in both).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from loligo.bench.shared import BVH_UNITS, shared_dir

COMMANDS = {
    "inspect": ["inspect", "{clip}", "--no-tree", "--unit", "{unit}"],
    "compress": ["compress", "{clip}", "-o", "{out}", "--unit", "{unit}"],
}


def _peak_rss_bytes(args: list[str]) -> int:
    """Peak resident memory of ``python -m loligo ARGS`` (its exit code must be 0)."""
    proc = subprocess.Popen([sys.executable, "-m", "loligo", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)  # fmt: skip
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    stderr = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    if proc.returncode != 0:
        raise RuntimeError(f"loligo {' '.join(args)} failed: {stderr.strip()}")
    return usage.ru_maxrss * 1024  # kilobytes on Linux


def _short_copy(clip: Path, samples: int, folder: Path) -> Path:
    """``clip`` (a BVH file) cut to its first ``samples`` frames."""
    lines = clip.read_text().splitlines()
    motion = next(i for i, line in enumerate(lines) if line.strip().upper() == "MOTION")
    head = lines[: motion + 1] + [f"Frames: {samples}", lines[motion + 2]]
    out = folder / f"{clip.stem}_short.bvh"
    out.write_text("\n".join(head + lines[motion + 3 : motion + 3 + samples]) + "\n")
    return out


def run(repeats: int = 1, on_step: Callable[[], None] = lambda: None) -> dict:
    """Peak memory per command on 01_01 and on its 2-sample cut; the least of ``repeats`` runs of each."""
    from loligo.io import load_clip

    clip_path = shared_dir() / "data" / "bvh" / "01_01.bvh"
    unit = str(BVH_UNITS["01_01"])
    clip = load_clip(clip_path, unit=BVH_UNITS["01_01"])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        short = _short_copy(clip_path, 2, folder)
        for name, template in COMMANDS.items():
            peaks = {}
            for label, path, samples in (("full", clip_path, clip.num_samples), ("short", short, 2)):
                args = [a.format(clip=path, out=folder / f"{label}.lanim", unit=unit) for a in template]
                peaks[label] = min(_peak_rss_bytes(args) for _ in range(repeats))
                peaks[f"{label}_bone_samples"] = samples * clip.num_bones
                on_step()
            per = (peaks["full"] - peaks["short"]) / (peaks["full_bone_samples"] - peaks["short_bone_samples"])
            rows.append({"command": name, "peak_bytes": peaks["full"], "baseline_bytes": peaks["short"],
                         "bone_samples": peaks["full_bone_samples"], "bytes_per_bone_sample": per})  # fmt: skip
    return {"clip": "01_01", "bones": clip.num_bones, "samples": clip.num_samples, "repeats": repeats,
            "clip_bytes_per_bone_sample": 80, "commands": rows}  # fmt: skip
