"""``loligo bench dataset``: poses per second and bytes on disk of :class:`loligo.dataset.PoseDataset` against
the same clips stored as raw float32 ``.npz`` files read through memory maps (what a training pipeline does
without compression), on the same windows, in the same run.

Without a library of its own, the benchmark compresses the shared CMU BVH clips (31 joints, 120 fps, CMU's
length unit) into a temporary library first.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from loligo.bench.shared import BVH_UNITS, shared_dir
from loligo.dataset import PoseDataset

CMU_CLIPS = ("01_01", "12_01")
TARGETS = {"disk_ratio": 20.0, "speed_vs_raw_2_threads": 0.5}


def build_library(dst: Path, error_m: float = 1e-4, workers: int = 2) -> Path:
    """Compress the shared CMU BVH clips into a library at ``dst`` with the error bound ``error_m`` metres (with
    ``loligo library``'s own code)."""
    from loligo.library.run import compress_library, dask_client, plan
    from loligo.library.tree import Settings

    src = dst.parent / "cmu-source"
    src.mkdir(parents=True, exist_ok=True)
    for name in CMU_CLIPS:
        shutil.copyfile(shared_dir() / "data" / "bvh" / f"{name}.bvh", src / f"{name}.bvh")
    job = plan(src, dst, Settings(error_m=error_m, unit=str(BVH_UNITS[CMU_CLIPS[0]])))
    with dask_client(workers=workers) as client:
        compress_library(job, client)
    return dst


def _npz_member(path: Path, name: str) -> np.ndarray:
    """A read-only memory map of member ``name`` of an uncompressed ``.npz`` (NumPy's ``mmap_mode`` does not
    reach inside a zip)."""
    with zipfile.ZipFile(path) as z:
        info = z.getinfo(name + ".npy")
        if info.compress_type != zipfile.ZIP_STORED:
            raise ValueError(f"{path}: {name} is compressed; write raw arrays with np.savez")
    with open(path, "rb") as f:
        f.seek(info.header_offset)
        local = f.read(30)
        start = (
            info.header_offset + 30 + int.from_bytes(local[26:28], "little") + int.from_bytes(local[28:30], "little")
        )
        f.seek(start)
        np.lib.format.read_magic(f)
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        offset = f.tell()
    return np.memmap(path, dtype=dtype, mode="r", offset=offset, shape=shape, order="F" if fortran else "C")


class RawReader:
    """Windows of local poses from raw float32 ``.npz`` files (rotations, translations, scales per sample)."""

    def __init__(self, files: list[Path], window: int) -> None:
        self.window = window
        self.arrays = [tuple(_npz_member(f, k) for k in ("rotations", "translations", "scales")) for f in files]

    def poses(self, clips: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = self.window
        rot0, tr0, _ = self.arrays[0]
        n, b = len(clips), rot0.shape[1]
        out = (np.empty((n, w, b, 4), np.float32), np.empty((n, w, b, 3), np.float32),
               np.empty((n, w, b, 3), np.float32))  # fmt: skip
        for i, (c, s) in enumerate(zip(clips, starts, strict=True)):
            for dest, src in zip(out, self.arrays[c], strict=True):
                dest[i] = src[s : s + w]
        return out


def write_raw(dataset: PoseDataset, folder: Path) -> list[Path]:
    """The dataset's clips as raw float32 ``.npz`` files (the source clips, as loaded with the library's unit)."""
    import json

    from loligo.io import load_clip
    from loligo.library.catalogue import Catalogue

    with Catalogue(dataset.root) as cat:
        source_root = Path(cat.meta("source_root") or ".")
    files = []
    for i, rec in enumerate(dataset.clips):
        clip = load_clip(source_root / rec.source, unit=json.loads(rec.settings)["unit"])
        path = folder / f"{i}.npz"
        np.savez(path, rotations=clip.rotations.astype(np.float32),
                 translations=clip.translations.astype(np.float32), scales=clip.scales.astype(np.float32))  # fmt: skip
        files.append(path)
    return files


def _rate(fn: Callable[[], object], poses: int) -> float:
    start = time.perf_counter()
    fn()
    return poses / (time.perf_counter() - start)


def run(library: Path | None = None, where: str | None = None, window: int = 32, batch_size: int = 64,
        batches: int = 20, repeats: int = 5, seed: int = 0, error_m: float = 1e-4,
        on_step: Callable[[str], None] = lambda what: None) -> dict:  # fmt: skip
    """Measure both readers on the same ``batches`` random batches; see the module doc. ``error_m``: the bound of
    the library the benchmark makes when it is given none."""
    with tempfile.TemporaryDirectory(prefix="loligo-bench-dataset-") as tmp:
        tmp_path = Path(tmp)
        library_given = library is not None
        if library is None:
            on_step("compress the CMU clips")
            library = build_library(tmp_path / "library", error_m)
        load_before = os.getloadavg()[0]
        datasets = {(threads, space): PoseDataset(library, where, window=window, batch_size=batch_size, seed=seed,
                                                  threads=threads, space=space)
                    for threads in (1, 2) for space in ("local", "object")}  # fmt: skip
        ds = datasets[(1, "local")]
        rng = np.random.default_rng(seed)
        draws = [ds.draw(rng) for _ in range(batches)]
        raw = RawReader(write_raw(ds, tmp_path), window)
        poses = batches * batch_size * window
        for d in datasets.values():  # compile and warm up outside the timing
            d.poses(*draws[0])
        raw.poses(*draws[0])
        on_step("time the readers")
        rates = {key: 0.0 for key in [*datasets, "raw"]}
        for _ in range(repeats):  # interleaved, so that a change of machine load hits every reader alike
            for key, d in datasets.items():
                rates[key] = max(rates[key], _rate(lambda d=d: [d.poses(*x) for x in draws], poses))
            rates["raw"] = max(rates["raw"], _rate(lambda: [raw.poses(*x) for x in draws], poses))
        lanim_bytes = sum((library / r.output).stat().st_size for r in ds.clips)
        raw_bytes = sum(f.stat().st_size for f in tmp_path.glob("*.npz"))
        for d in datasets.values():
            d.close()
    result = {
        "clips": len(ds.clips), "bones": ds.num_bones, "frames": int(sum(r.samples for r in ds.clips)),
        "error_cm": None if library_given else error_m * 100, "window": window, "batch_size": batch_size, "batches": batches, "repeats": repeats,
        "lanim_bytes": lanim_bytes, "raw_npz_bytes": raw_bytes, "disk_ratio": raw_bytes / lanim_bytes,
        "raw_poses_per_s": rates["raw"],
        **{f"{space}_poses_per_s_{t}_thread{'s' if t > 1 else ''}": rates[(t, space)]
           for t in (1, 2) for space in ("local", "object")},
        "cpu_count": os.cpu_count(), "load_average_before": load_before, "load_average_after": os.getloadavg()[0],
    }  # fmt: skip
    result["speed_vs_raw_1_thread"] = rates[(1, "local")] / rates["raw"]
    result["speed_vs_raw_2_threads"] = rates[(2, "local")] / rates["raw"]
    result["targets"] = TARGETS
    result["targets_met"] = {k: bool(result[k] >= v) for k, v in TARGETS.items()}
    return result
