"""``loligo bench memory``: peak memory of inspect and compress per bone sample (01_01, real subprocesses)."""

from __future__ import annotations

import typer
from rich.progress import Progress
from rich.table import Table

from loligo.bench import memory_bench
from loligo.cli.apps import bench_app
from loligo.cli.output import json_text, plain_console, wide_console


@bench_app.command("memory")
def bench_memory(
    repeats: int = typer.Option(1, min=1, help="Runs of each command; the smallest peak is kept."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
) -> None:
    """Peak resident memory of `loligo inspect` and `loligo compress` on 01_01, and per bone sample (the peak
    minus that of the same clip cut to 2 samples, over the bone samples added)."""
    with Progress(console=plain_console(stderr=True), transient=True) as progress:
        task = progress.add_task("bench memory", total=2 * len(memory_bench.COMMANDS) * repeats)
        result = memory_bench.run(repeats, on_step=lambda: progress.advance(task, repeats))
    if as_json:
        typer.echo(json_text(result))
        return
    table = Table(title=f"peak memory on {result['clip']} ({result['samples']} samples x {result['bones']} bones)")
    for col in ("command", "peak MiB", "2-sample cut MiB", "bytes per bone sample", "vs the clip's 80 B"):
        table.add_column(col, justify="right")
    for row in result["commands"]:
        per = row["bytes_per_bone_sample"]
        table.add_row(row["command"], f"{row['peak_bytes'] / 2**20:.1f}", f"{row['baseline_bytes'] / 2**20:.1f}",
                      f"{per:.0f}", f"{per / result['clip_bytes_per_bone_sample']:.1f}x")  # fmt: skip
    wide_console().print(table)
