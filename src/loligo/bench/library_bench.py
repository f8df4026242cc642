"""``loligo bench library``: how ``loligo library compress`` scales, on the shared clips and on a synthetic
library (the shared clips copied N times into a temporary tree), with 1 and 2 local workers and with an external
``dask scheduler`` and 2 ``dask worker`` processes on 127.0.0.1; plus the costs that bound it at scale: one
catalogue transaction, one empty Dask task, hashing the sources.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from loligo.bench.shared import shared_dir
from loligo.library.catalogue import Catalogue, ClipRecord
from loligo.library.run import LOOPBACK_CLI, compress_library, dask_client, plan
from loligo.library.tree import Settings, find_sources, sha256_of


def synthetic_tree(dst: Path, copies: int) -> Path:
    """The shared clip folders (acl, bvh, gltf) copied ``copies`` times below ``dst``."""
    data = shared_dir() / "data"
    for k in range(copies):
        for sub in ("acl", "bvh", "gltf"):
            shutil.copytree(data / sub, dst / f"copy{k:03d}" / sub)
    return dst


def _worker_peak_rss(client: object) -> list[int]:
    def peak() -> int:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB

    return sorted(client.run(peak).values())


@contextmanager
def external_cluster(workers: int, folder: Path) -> Iterator[str]:
    """A ``dask scheduler`` and ``workers`` ``dask worker`` processes on 127.0.0.1; yields the address."""
    dask = Path(sys.executable).parent / "dask"
    info = folder / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True}
    procs = [subprocess.Popen([dask, "scheduler", *LOOPBACK_CLI, "--port", "0", "--scheduler-file", info], **quiet)]
    try:
        while not (info.is_file() and info.read_text().strip()):
            time.sleep(0.05)
        address = json.loads(info.read_text())["address"]
        procs += [subprocess.Popen([dask, "worker", address, "--nthreads", "1", *LOOPBACK_CLI], **quiet)
                  for _ in range(workers)]  # fmt: skip
        yield address
    finally:
        for p in procs:
            os.killpg(p.pid, signal.SIGTERM)
            p.wait(timeout=30)


def measure_run(src: Path, dst: Path, workers: int | None = None, scheduler: str | None = None) -> dict:
    """One ``compress`` run from an empty library: wall time including the cluster's start, work time, rates."""
    start = time.perf_counter()
    job = plan(src, dst, Settings())
    planned = time.perf_counter() - start
    with dask_client(workers, scheduler) as client:
        if scheduler:
            client.wait_for_workers(2, timeout=120)
        started = time.perf_counter() - start
        summary = compress_library(job, client)
        rss = _worker_peak_rss(client)
    with Catalogue(dst) as cat:
        raw = cat.totals()["done"]["raw_bytes"]
    wall = time.perf_counter() - start
    return {
        "clips": summary.done + summary.failed, "failed": summary.failed, "source_mb": summary.source_bytes / 1e6,
        "raw_mb": raw / 1e6, "plan_s": planned, "start_s": started - planned, "work_s": summary.seconds,
        "wall_s": wall, "clips_per_s": (summary.done + summary.failed) / summary.seconds,
        "source_mb_per_s": summary.source_bytes / 1e6 / summary.seconds, "raw_mb_per_s": raw / 1e6 / summary.seconds,
        "worker_peak_rss_mb": [r / 1e6 for r in rss],
    }  # fmt: skip


def overheads(folder: Path, src: Path) -> dict:
    """Per-item costs of the client's side: a catalogue transaction, an empty task, hashing."""
    rows = 2000
    with Catalogue(folder / "cat", create=True) as cat:
        start = time.perf_counter()
        for i in range(rows):
            cat.record(ClipRecord(source=f"c{i}.bvh", source_bytes=1, sha256="0" * 64, settings="{}", status="done",
                                  output=f"c{i}.bvh.lanim", max_error_m=1e-5))  # fmt: skip
        row_s = (time.perf_counter() - start) / rows
    sources = find_sources(src)
    start = time.perf_counter()
    for c in sources:
        sha256_of(c.path)
    hash_mb_per_s = sum(c.size for c in sources) / 1e6 / (time.perf_counter() - start)
    tasks = 2000
    with dask_client(workers=2) as client:
        client.submit(int, 0).result()
        start = time.perf_counter()
        client.gather(client.map(int, range(tasks), pure=False))  # submitted at once, as a compress run does
        task_s = (time.perf_counter() - start) / tasks
    return {"catalogue_row_ms": row_s * 1e3, "hash_mb_per_s": hash_mb_per_s, "empty_task_ms": task_s * 1e3,
            "tasks_per_s": 1 / task_s}  # fmt: skip


def run(copies: int = 50, on_step: Callable[[str], None] = lambda what: None) -> dict:
    """Every measurement of the module doc; ``copies``: how many times the shared clips make the synthetic tree."""
    shared = shared_dir() / "data"
    results = {"copies": copies, "cpu_count": os.cpu_count(), "load_average_before": os.getloadavg()[0], "runs": []}
    with tempfile.TemporaryDirectory(prefix="loligo-bench-library-") as tmp:
        tmp_path = Path(tmp)
        on_step(f"copy the shared clips {copies} times")
        synthetic = synthetic_tree(tmp_path / "synthetic", copies)
        cases = [("shared", shared, 1, False), ("shared", shared, 2, False), (f"synthetic x{copies}", synthetic, 1, False),
                 (f"synthetic x{copies}", synthetic, 2, False), (f"synthetic x{copies}", synthetic, 2, True)]  # fmt: skip
        for i, (name, src, workers, external) in enumerate(cases):
            on_step(f"{name}, {workers} {'external' if external else 'local'} worker(s)")
            dst = tmp_path / f"lib{i}"
            if external:
                with external_cluster(workers, tmp_path) as address:
                    row = measure_run(src, dst, scheduler=address)
            else:
                row = measure_run(src, dst, workers=workers)
            results["runs"].append({"tree": name, "workers": workers, "scheduler": "external" if external else "local",
                                    **row})  # fmt: skip
        on_step("per-item overheads")
        results["overheads"] = overheads(tmp_path, synthetic)
    results["load_average_after"] = os.getloadavg()[0]
    return results
