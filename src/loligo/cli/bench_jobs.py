"""``loligo bench jobs``: the job system's 2-thread speed-up on a Numba kernel and its cost per job."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.bench import jobs_bench
from loligo.cli.apps import bench_app


@bench_app.command("jobs")
def bench_jobs(
    elements: int = typer.Option(200_000, min=1, help="Quaternions the kernel processes per pass."),
    steps: int = typer.Option(24, min=1, help="Quaternion products (each renormalised) per element and pass."),
    repeats: int = typer.Option(7, min=1, help="Passes per thread count; the fastest one is kept."),
    threads: list[int] = typer.Option(
        [1, 2],
        "--threads",
        "-t",
        min=1,
        help="Thread counts to compare (repeat the option); the first is the baseline.",
    ),
    empty_jobs: int = typer.Option(20_000, min=1, help="Empty jobs submitted to measure the cost per job."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
) -> None:
    """Run a Numba nogil quaternion kernel through parallel_for on each thread count, and time empty jobs."""
    with Progress(console=Console(stderr=True), transient=True) as progress:
        task = progress.add_task("bench jobs", total=repeats * (2 * len(threads) + 1))
        result = jobs_bench.run(elements, steps, repeats, threads, empty_jobs, on_step=lambda: progress.advance(task))
    if as_json:
        typer.echo(json.dumps(result))
        return
    table = Table(
        title=f"spin_quaternions: {result['elements']} elements x {result['steps']} steps, "
        f"best of {result['repeats']} ({result['cpu_count']} cores)"
    )
    table.add_column("threads", justify="right")
    table.add_column("seconds", justify="right")
    table.add_column("speed-up", justify="right")
    table.add_column("us per empty job", justify="right")
    for row in result["runs"]:
        table.add_row(
            str(row["threads"]), f"{row['seconds']:.4f}", f"{row['speedup']:.2f}x", f"{row['overhead_us_per_job']:.2f}"
        )
    console = Console()
    console.print(table)
    console.print(
        f"direct kernel call, no job system: {result['direct_seconds']:.4f} s; "
        f"outputs identical on every thread count: {result['outputs_match']}"
    )
