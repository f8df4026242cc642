"""``loligo library compress|status|verify|export``: a whole tree of clips, compressed on Dask distributed."""

from __future__ import annotations

import json
import time
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from loligo.cli.apps import app, bench_app
from loligo.cli.output import print_error, wide_console
from loligo.library.run import RunSummary

library_app = typer.Typer(
    help="Motion libraries: compress a tree of clips on Dask (resumable), check it, export it.", no_args_is_help=True
)
app.add_typer(library_app, name="library")

WORKERS_HELP = "Local worker processes (default: one per core). Ignored with --scheduler."
SCHEDULER_HELP = "Address of a running Dask scheduler (tcp://HOST:8786) to use instead of a local cluster."


class _Bar:
    """A progress bar on stderr with clips/s, source MB/s, ETA and the failures so far."""

    def __init__(self, what: str, total: int) -> None:
        columns = (TextColumn(what), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"),
                   TextColumn("[red]{task.fields[failed]}"), TimeElapsedColumn(), TextColumn("ETA"),
                   TimeRemainingColumn())  # fmt: skip
        self.progress = Progress(*columns, console=Console(stderr=True), transient=True)
        self.task = self.progress.add_task(what, total=total, rate="", failed="")
        self.start, self.clips, self.bytes, self.failed = time.perf_counter(), 0, 0, 0

    def __enter__(self) -> _Bar:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()

    def step(self, source_bytes: int, failed: bool) -> None:
        self.clips += 1
        self.bytes += source_bytes
        self.failed += failed
        s = max(time.perf_counter() - self.start, 1e-9)
        self.progress.update(self.task, advance=1, rate=f"{self.clips / s:.1f} clips/s {self.bytes / s / 1e6:.2f} MB/s",
                             failed=f"{self.failed} failed" if self.failed else "")  # fmt: skip


@library_app.command("compress")
def compress_cmd(
    src: Path = typer.Argument(..., help="Folder of clips (.bvh, .gltf/.glb, .acl.sjson, .npz), walked recursively."),
    dst: Path = typer.Argument(..., help="Library folder: the mirrored tree of .lanim files and catalogue.sqlite3."),
    error: str = typer.Option("0.01cm", "--error", help="Object-space error bound, a length such as 0.01cm."),
    shell: str = typer.Option("3cm", "--shell", help="Shell distance of the virtual vertices of the error metric."),
    profile: str = typer.Option("default", "--profile", help="default (guaranteed bound) or bitsquid."),
    unit: str | None = typer.Option(None, "--unit", help="File unit of every source (default: each format's own)."),
    workers: int = typer.Option(0, "--workers", min=0, help=WORKERS_HELP),
    scheduler: str | None = typer.Option(None, "--scheduler", help=SCHEDULER_HELP),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Try again the clips recorded as failed."),
    as_json: bool = typer.Option(False, "--json", help="Print the run's summary as one JSON object."),
) -> None:
    """Compress every clip below SRC into DST, verify each file and record it in the catalogue.

    Resumable: a clip recorded with the same source hash and settings is skipped, so a rerun after an
    interruption (Ctrl-C, a killed worker or client) finishes the rest. A clip that fails is recorded with its
    one-line error (and not tried again without --retry-failed) while the others go on; the exit code is 2 if
    any clip of this run failed.
    """
    from loligo.io.units import parse_length, parse_unit
    from loligo.library.run import compress_library, dask_client, plan
    from loligo.library.tree import Settings

    if unit is not None:
        parse_unit(unit)  # a bad unit fails here, not once per clip on the workers
    if profile not in ("default", "bitsquid"):
        raise typer.BadParameter(f"expected default or bitsquid, got {profile!r}", param_hint="--profile")
    settings = Settings(error_m=parse_length(error), shell_m=parse_length(shell), profile=profile, unit=unit)
    job = plan(src, dst, settings, retry_failed)
    summary = RunSummary(total=job.total, skipped=job.skipped)
    try:
        if job.todo:  # no cluster to start when everything is done already
            with dask_client(workers or None, scheduler) as client, _Bar("compress", len(job.todo)) as bar:
                summary = compress_library(job, client,
                                           on_clip=lambda rec: bar.step(rec.source_bytes, rec.status == "failed"))  # fmt: skip
    except KeyboardInterrupt:
        Console(stderr=True).print("interrupted: the clips recorded so far are kept; rerun the same command to finish")
        raise typer.Exit(130) from None
    _print_run(dst, summary, as_json)
    if summary.failed or summary.lost:
        raise typer.Exit(2)


def _print_run(dst: Path, summary: RunSummary, as_json: bool) -> None:
    worked = summary.done + summary.failed + summary.lost
    seconds = max(summary.seconds, 1e-9)
    result = {"clips": summary.total, "skipped": summary.skipped, "done": summary.done, "failed": summary.failed,
              "lost": summary.lost, "seconds": summary.seconds, "clips_per_s": worked / seconds,
              "source_mb_per_s": summary.source_bytes / seconds / 1e6,
              "failures": [{"source": s, "error": e} for s, e in summary.failures]}  # fmt: skip
    if as_json:
        typer.echo(json.dumps(result))
        return
    for source, message in summary.failures:
        print_error(f"{source}: {message}", "failed:")
    lost = f", {summary.lost} lost with their workers (rerun to redo)" if summary.lost else ""
    typer.echo(f"{dst}: {summary.done} compressed, {summary.skipped} already recorded, {summary.failed} failed{lost} "
               f"of {summary.total} clips in {summary.seconds:.1f} s ({result['clips_per_s']:.1f} clips/s, "
               f"{result['source_mb_per_s']:.2f} MB/s of source)")  # fmt: skip


@library_app.command("status")
def status_cmd(
    dst: Path = typer.Argument(..., help="Library folder (made by `loligo library compress`)."),
    worst: int = typer.Option(5, "--worst", min=0, help="How many clips with the largest error to list."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Counts, sizes, ratio, the worst errors and the failures recorded in the catalogue."""
    from loligo.library.catalogue import Catalogue

    with Catalogue(dst) as cat:
        totals = cat.totals()
        worst_rows = cat.rows("status = 'done'", order="max_error_m DESC", limit=worst)
        failures = cat.rows("status = 'failed'")
        schema = cat.version
    done = totals.get("done", {})
    ratio = done.get("raw_bytes", 0) / done["compressed_bytes"] if done.get("compressed_bytes") else 0.0
    result = {"schema_version": schema, "done": int(done.get("clips", 0)),
              "failed": len(failures), "source_bytes": int(done.get("source_bytes", 0)),
              "raw_bytes": int(done.get("raw_bytes", 0)), "compressed_bytes": int(done.get("compressed_bytes", 0)),
              "file_bytes": int(done.get("file_bytes", 0)), "ratio": ratio,
              "max_error_cm": (done.get("max_error_m") or 0.0) * 100,
              "worst": [{"source": r.source, "max_error_cm": r.max_error_m * 100, "p99_error_cm": r.p99_error_m * 100}
                        for r in worst_rows],
              "failures": [{"source": r.source, "error": r.error} for r in failures]}  # fmt: skip
    if as_json:
        typer.echo(json.dumps(result))
        return
    console = wide_console()
    console.print(f"{dst}: {result['done']} clips done, {result['failed']} failed; raw {result['raw_bytes']:,} B -> "
                  f"{result['compressed_bytes']:,} B compressed ({ratio:.2f} : 1), {result['file_bytes']:,} B of files; "
                  f"max error {result['max_error_cm']:.5f} cm", highlight=False)  # fmt: skip
    if worst_rows:
        table = Table(title="largest errors")
        for col in ("clip", "max cm", "p99 cm"):
            table.add_column(col, justify="left" if col == "clip" else "right")
        for w in result["worst"]:
            table.add_row(w["source"], f"{w['max_error_cm']:.5f}", f"{w['p99_error_cm']:.5f}")
        console.print(table)
    for f in result["failures"]:
        console.print(f"failed: {f['source']}: {f['error']}", highlight=False, markup=False, soft_wrap=True)


@library_app.command("verify")
def verify_cmd(
    dst: Path = typer.Argument(..., help="Library folder."),
    source: Path | None = typer.Option(None, "--source", help="Source folder, if it moved since compress."),
    workers: int = typer.Option(0, "--workers", min=0, help=WORKERS_HELP),
    scheduler: str | None = typer.Option(None, "--scheduler", help=SCHEDULER_HELP),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Decode every file again, measure it against its source and check the error bound, in parallel.
    Exit code 2 if any file is damaged, missing or over its bound."""
    from loligo.library.catalogue import Catalogue
    from loligo.library.run import dask_client, verify_library

    with Catalogue(dst) as cat:
        total = len(cat.rows("status = 'done'"))
    with dask_client(workers or None, scheduler) as client, _Bar("verify", total) as bar:
        results = verify_library(dst, client, source,
                                 on_clip=lambda rec, r: bar.step(rec.source_bytes, not r.get("ok")))  # fmt: skip
    bad = [(rec, r) for rec, r in results if not r.get("ok")]
    worst = max((r["max_error_m"] for _, r in results if "max_error_m" in r), default=0.0)
    if as_json:
        typer.echo(json.dumps({"checked": len(results), "bad": [{"source": rec.source, **r} for rec, r in bad],
                               "max_error_cm": worst * 100}))  # fmt: skip
    else:
        for rec, r in bad:
            why = r.get("error") or f"max error {r['max_error_m'] * 100:.5f} cm over its bound"
            print_error(f"{rec.output}: {why}", "bad:")
        typer.echo(f"{dst}: {len(results) - len(bad)} of {len(results)} files verified, max error {worst * 100:.5f} cm")
    if bad:
        raise typer.Exit(2)


@library_app.command("export")
def export_cmd(
    dst: Path = typer.Argument(..., help="Library folder."),
    out: Path = typer.Argument(..., help="Folder to write the decoded clips into (the source tree mirrored)."),
    fmt: str = typer.Option("npz", "--format", help="npz, acl (.acl.sjson) or bvh."),
    where: str | None = typer.Option(None, "--where", help="SQL filter on catalogue columns, e.g. \"format = 'bvh'\"."),
    workers: int = typer.Option(0, "--workers", min=0, help=WORKERS_HELP),
    scheduler: str | None = typer.Option(None, "--scheduler", help=SCHEDULER_HELP),
) -> None:
    """Decode the library's clips into ordinary clip files, in parallel."""
    from loligo.library.catalogue import Catalogue
    from loligo.library.run import EXPORT_SUFFIXES, dask_client, export_library

    if fmt not in EXPORT_SUFFIXES:
        raise typer.BadParameter(f"expected one of {', '.join(EXPORT_SUFFIXES)}, got {fmt!r}", param_hint="--format")
    with Catalogue(dst) as cat:
        total = len(cat.rows("status = 'done'" + (f" AND ({where})" if where else "")))
    with dask_client(workers or None, scheduler) as client, _Bar("export", total) as bar:
        results = export_library(dst, out, fmt, client, where,
                                 on_clip=lambda rec, r: bar.step(rec.source_bytes, "error" in r))  # fmt: skip
    failed = [(rec, r) for rec, r in results if "error" in r]
    for rec, r in failed:
        Console(stderr=True).print(f"failed: {rec.output}: {r['error']}", highlight=False, markup=False, soft_wrap=True)
    typer.echo(f"{out}: {len(results) - len(failed)} clips written as {fmt}")
    if failed:
        raise typer.Exit(2)


@bench_app.command("dataset")
def bench_dataset(
    library: Path | None = typer.Option(
        None, "--library", help="A library to read (default: compress the shared CMU BVH clips into a temporary one)."
    ),  # fmt: skip
    where: str | None = typer.Option(None, "--where", help="SQL filter on the catalogue (one hierarchy)."),
    window: int = typer.Option(32, min=1, help="Frames per window."),
    batch_size: int = typer.Option(64, "--batch-size", min=1, help="Windows per batch."),
    batches: int = typer.Option(20, min=1, help="Random batches per timed repeat."),
    repeats: int = typer.Option(5, min=1, help="Timed repeats (interleaved); the fastest of each reader is kept."),
    error: str = typer.Option("0.01cm", "--error", help="Error bound of the library it makes (without --library)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
) -> None:
    """PoseDataset (1 and 2 threads, local and object space) against raw float32 .npz files read through
    memory maps, on the same random windows: poses per second and bytes on disk."""
    from loligo.bench import dataset_bench
    from loligo.io.units import parse_length

    error_m = parse_length(error)
    with Progress(TextColumn("bench dataset: {task.description}"), console=Console(stderr=True), transient=True) as p:
        task = p.add_task("start")
        result = dataset_bench.run(library, where, window, batch_size, batches, repeats, error_m=error_m,
                                   on_step=lambda what: p.update(task, description=what))  # fmt: skip
    if as_json:
        typer.echo(json.dumps(result))
        return
    met, targets = result["targets_met"], result["targets"]
    bound = "" if result["error_cm"] is None else f" compressed to {result['error_cm']:g} cm"
    table = Table(title=f"{result['clips']} clips, {result['bones']} bones, {result['frames']:,} frames{bound}; "
                        f"{result['batches']} batches of {result['batch_size']} windows of {result['window']} frames "
                        f"({result['cpu_count']} cores, load {result['load_average_before']:.1f} -> "
                        f"{result['load_average_after']:.1f})")  # fmt: skip
    for col in ("measure", "value", "target"):
        table.add_column(col, justify="left" if col == "measure" else "right")
    rows = [("raw .npz (memory-mapped) poses/s", f"{result['raw_poses_per_s']:,.0f}", "")]
    rows += [(f"PoseDataset {space}, {t} thread{'s' if t > 1 else ''}, poses/s",
              f"{result[f'{space}_poses_per_s_{t}_thread' + ('s' if t > 1 else '')]:,.0f}", "")
             for space in ("local", "object") for t in (1, 2)]  # fmt: skip
    rows += [("local 1 thread / raw", f"{result['speed_vs_raw_1_thread']:.2f}", ""),
             ("local 2 threads / raw", f"{result['speed_vs_raw_2_threads']:.2f}",
              f">= {targets['speed_vs_raw_2_threads']} {'met' if met['speed_vs_raw_2_threads'] else 'NOT met'}"),
             ("raw .npz bytes", f"{result['raw_npz_bytes']:,}", ""), (".lanim bytes", f"{result['lanim_bytes']:,}", ""),
             ("smaller on disk", f"{result['disk_ratio']:.1f}x",
              f">= {targets['disk_ratio']:g}x {'met' if met['disk_ratio'] else 'NOT met'}")]  # fmt: skip
    for row in rows:
        table.add_row(*row)
    wide_console().print(table)


@bench_app.command("library")
def bench_library(
    copies: int = typer.Option(50, min=1, help="Copies of the shared clips in the synthetic library."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the tables."),
) -> None:
    """`loligo library compress` on the shared clips and on a synthetic library (the shared clips copied N times
    into a temporary tree) with 1 and 2 local workers and an external scheduler with 2 workers; per-item costs."""
    from loligo.bench import library_bench

    with Progress(TextColumn("bench library: {task.description}"), TimeElapsedColumn(),
                  console=Console(stderr=True), transient=True) as p:  # fmt: skip
        task = p.add_task("start")
        result = library_bench.run(copies, on_step=lambda what: p.update(task, description=what))
    if as_json:
        typer.echo(json.dumps(result))
        return
    table = Table(title=f"loligo library compress ({result['cpu_count']} cores, load "
                        f"{result['load_average_before']:.1f} -> {result['load_average_after']:.1f})")  # fmt: skip
    for col in ("tree", "workers", "clips", "source MB", "raw MB", "start s", "work s", "wall s", "clips/s",
                "source MB/s", "raw MB/s", "speed-up", "worker peak RSS MB"):  # fmt: skip
        table.add_column(col, justify="left" if col == "tree" else "right")
    base: dict[str, float] = {}
    for r in result["runs"]:
        base.setdefault(r["tree"], r["clips_per_s"])
        table.add_row(r["tree"], f"{r['workers']} {r['scheduler']}", str(r["clips"]), f"{r['source_mb']:.1f}",
                      f"{r['raw_mb']:.1f}", f"{r['start_s']:.1f}", f"{r['work_s']:.1f}", f"{r['wall_s']:.1f}",
                      f"{r['clips_per_s']:.2f}", f"{r['source_mb_per_s']:.2f}", f"{r['raw_mb_per_s']:.2f}",
                      f"{r['clips_per_s'] / base[r['tree']]:.2f}x",
                      " / ".join(f"{m:.0f}" for m in r["worker_peak_rss_mb"]))  # fmt: skip
    console = wide_console()
    console.print(table)
    o = result["overheads"]
    console.print(f"per item: catalogue row {o['catalogue_row_ms']:.3f} ms, empty Dask task {o['empty_task_ms']:.2f} ms "
                  f"({o['tasks_per_s']:.0f} tasks/s), SHA-256 {o['hash_mb_per_s']:.0f} MB/s")  # fmt: skip
