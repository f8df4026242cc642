"""Running the library's work on Dask distributed: a local cluster of processes, or any scheduler by address.

The client plans (which clips need work), submits one task per clip, and writes each result into the catalogue
as it arrives; the workers only read sources and write their own output files. So killing the client or a worker
loses at most the clips in flight: a rerun skips every clip the catalogue records as done with the same source
hash and settings.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from loligo.errors import LoligoError
from loligo.library.catalogue import Catalogue, ClipRecord
from loligo.library.clip_job import compress_clip, export_clip, verify_clip
from loligo.library.tree import Settings, SourceClip, find_sources, sha256_of

LOOPBACK_ANY_PORT = "127.0.0.1:0"
# What `dask scheduler` and `dask worker` need to listen on 127.0.0.1 only (their HTTP servers default to
# every interface).
LOOPBACK_CLI = ("--host", "127.0.0.1", "--no-dashboard", "--dashboard-address", LOOPBACK_ANY_PORT)


@contextlib.contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[object]:
    """A ``distributed.Client``: connected to ``scheduler`` (``tcp://HOST:PORT``) if given, else to a new
    ``LocalCluster`` of ``workers`` processes (default one per core) with one thread each, on 127.0.0.1."""
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="5s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise LoligoError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    # One thread per process: the compressor holds the GIL most of the time. Every server of the cluster (the
    # diagnostics HTTP servers too, which run even without a dashboard) on a free port of 127.0.0.1; its logs
    # only when critical (a clip's failure reaches the client as that clip's result).
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=LOOPBACK_ANY_PORT,
                           worker_dashboard_address=LOOPBACK_ANY_PORT, silence_logs=logging.CRITICAL)  # fmt: skip
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close(timeout=10)


def map_tasks(client: object, fn: Callable, items: list, on_result: Callable[[int, dict], None]) -> None:
    """Run ``fn(*item)`` for every item on the cluster, calling ``on_result(index, result)`` in the client as each
    finishes. A task that raised, or whose workers kept dying under it (``KilledWorker``), gives
    ``{"error": one line, "lost": True}``."""
    from distributed import as_completed

    futures = {client.submit(fn, *item, pure=False): i for i, item in enumerate(items)}
    for future in as_completed(list(futures)):
        try:
            result = future.result()
        except Exception as exc:  # noqa: BLE001 - that task's failure only, never the run's
            result = {"error": f"{type(exc).__name__}: {' '.join(str(exc).split())}", "lost": True}
        on_result(futures.pop(future), result)
        future.release()


@dataclass
class CompressPlan:
    """The clips of a source tree, and those of them that need work (with their SHA-256)."""

    src: Path
    dst: Path
    settings: Settings
    total: int
    todo: list[tuple[SourceClip, str]]

    @property
    def skipped(self) -> int:
        return self.total - len(self.todo)


@dataclass
class RunSummary:
    """What one ``compress`` run did; ``seconds`` is the wall time of the work (not planning)."""

    total: int = 0
    skipped: int = 0
    done: int = 0
    failed: int = 0
    lost: int = 0  # tasks whose workers died: not recorded, so the next run does them again
    source_bytes: int = 0  # of the clips worked on in this run
    seconds: float = 0.0
    failures: list[tuple[str, str]] = field(default_factory=list)


def plan(src: Path, dst: Path, settings: Settings, retry_failed: bool = False) -> CompressPlan:
    """Which clips below ``src`` need work. A clip recorded with the same source hash and settings is skipped:
    as done if its output file is there, as failed (a bad file stays bad) unless ``retry_failed``."""
    if not src.is_dir():
        raise LoligoError(f"{src}: not a folder of clips")
    with Catalogue(dst, create=True) as cat:
        prior = cat.prior_keys()
    key = settings.key()
    sources = [c for c in find_sources(src) if not _inside(c.path, dst)]
    todo = []
    for clip in sources:
        sha = sha256_of(clip.path)
        status, *same = prior.get(clip.rel, (None, None, None, None))
        if same[:2] == [sha, key] and (status == "done" and (dst / same[2]).is_file() or
                                      status == "failed" and not retry_failed):  # fmt: skip
            continue
        todo.append((clip, sha))
    # Largest first, so that the last clips to finish are short ones (a shorter tail on many workers).
    todo.sort(key=lambda t: -t[0].size)
    return CompressPlan(src, dst, settings, len(sources), todo)


def compress_library(job: CompressPlan, client: object,
                     on_clip: Callable[[ClipRecord], None] = lambda rec: None) -> RunSummary:  # fmt: skip
    """Compress the clips of ``job`` on the cluster and record each in the catalogue as it finishes."""
    summary = RunSummary(total=job.total, skipped=job.skipped)
    start = time.perf_counter()
    with Catalogue(job.dst, create=True) as cat:
        cat.set_meta("source_root", str(job.src.resolve()))

        def record(i: int, result: dict) -> None:
            clip, sha = job.todo[i]
            rec = _record(clip, sha, job.settings, result)
            summary.source_bytes += clip.size
            if result.get("lost"):
                summary.lost += 1
            else:
                cat.record(rec)
            if rec.status == "done":
                summary.done += 1
            else:
                summary.failed += not result.get("lost")
                summary.failures.append((clip.rel, rec.error or ""))
            on_clip(rec)

        items = [(str(c.path), str(job.dst / c.output_rel), job.settings) for c, _ in job.todo]
        map_tasks(client, compress_clip, items, record)
    summary.seconds = time.perf_counter() - start
    return summary


def _inside(path: Path, folder: Path) -> bool:
    return path.resolve().is_relative_to(folder.resolve())


def _record(clip: SourceClip, sha: str, settings: Settings, result: dict) -> ClipRecord:
    common = {"source": clip.rel, "source_bytes": clip.size, "sha256": sha, "settings": settings.key(),
              "seconds": result.get("seconds")}  # fmt: skip
    if "error" in result:
        return ClipRecord(status="failed", error=result["error"], **common)
    figures = {k: v for k, v in result.items() if k != "seconds"}
    return ClipRecord(status="done", output=clip.output_rel, **common, **figures)


def verify_library(dst: Path, client: object, source_root: Path | None = None,
                   on_clip: Callable[[ClipRecord, dict], None] = lambda rec, result: None) -> list[tuple[ClipRecord, dict]]:  # fmt: skip
    """Decode every file recorded as done again and measure it against its source, in parallel; the
    ``(row, result)`` pairs, result ``{"ok", "max_error_m", ...}`` or ``{"error"}``."""
    with Catalogue(dst) as cat:
        rows = cat.rows("status = 'done'")
        root = source_root or Path(cat.meta("source_root") or ".")
    items = [(str(root / r.source), str(dst / r.output), Settings(**_settings(r)), _bound(r)) for r in rows]
    return _map_rows(client, verify_clip, rows, items, on_clip)


def _map_rows(client: object, fn: Callable, rows: list[ClipRecord], items: list,
              on_clip: Callable[[ClipRecord, dict], None]) -> list[tuple[ClipRecord, dict]]:  # fmt: skip
    results: list[tuple[ClipRecord, dict]] = []

    def collect(i: int, result: dict) -> None:
        results.append((rows[i], result))
        on_clip(rows[i], result)

    map_tasks(client, fn, items, collect)
    return sorted(results, key=lambda pair: pair[0].source)


EXPORT_SUFFIXES = {"npz": ".npz", "acl": ".acl.sjson", "bvh": ".bvh"}


def export_library(dst: Path, out: Path, fmt: str, client: object, where: str | None = None,
                   on_clip: Callable[[ClipRecord, dict], None] = lambda rec, result: None) -> list[tuple[ClipRecord, dict]]:  # fmt: skip
    """Decode the clips recorded as done (those matching ``where``) into ``out``, mirroring the source tree, as
    ``fmt`` (npz, acl or bvh), in parallel."""
    if fmt not in EXPORT_SUFFIXES:
        raise LoligoError(f"unknown export format {fmt!r}: expected one of {', '.join(EXPORT_SUFFIXES)}")
    with Catalogue(dst) as cat:
        rows = cat.rows("status = 'done'" + (f" AND ({where})" if where else ""))
    items = [(str(dst / r.output), str(out / (r.source + EXPORT_SUFFIXES[fmt]))) for r in rows]
    return _map_rows(client, export_clip, rows, items, on_clip)


def _settings(rec: ClipRecord) -> dict:
    return json.loads(rec.settings)


def _bound(rec: ClipRecord) -> float:
    settings = _settings(rec)
    # The default profile guarantees its bound; the bitsquid profile's object-space error is whatever its
    # fixed formats give, so its file must reproduce the error recorded when it was made.
    bound = settings["error_m"] if settings["profile"] == "default" else rec.max_error_m
    return bound * (1 + 1e-9)
