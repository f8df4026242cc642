"""``loligo bench sjson``: SJSON reading speed against the stdlib json and the PyPI sjson package."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.bench import sjson_bench
from loligo.cli.apps import bench_app


@bench_app.command("sjson")
def bench_sjson(
    files: list[Path] = typer.Argument(
        None,
        help="SJSON files to read (default: 104_30 and 49_15 from ../shared/data/acl beside the current folder).",
        show_default=False,
    ),
    repeats: int = typer.Option(5, min=1, help="Runs of loligo.sjson and of json per file; the fastest is kept."),
    peer_repeats: int = typer.Option(3, min=1, help="Runs of the (slow) PyPI sjson package per file."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
) -> None:
    """Time loligo.sjson.loads, json.loads (on the same data as JSON) and the PyPI sjson.loads on each file."""
    paths = files or sjson_bench.default_paths()
    for path in paths:
        if not path.is_file():
            raise typer.BadParameter(f"no such file: {path}", param_hint="FILES")
    with Progress(console=Console(stderr=True), transient=True) as progress:
        task = progress.add_task("bench sjson", total=sjson_bench.steps(paths, repeats, peer_repeats))
        result = sjson_bench.run(paths, repeats, peer_repeats, on_step=lambda: progress.advance(task))
    if as_json:
        typer.echo(json.dumps(result))
        return
    table = Table(
        title=f"SJSON reading: best of {repeats} (PyPI sjson {result['peer_version']}: best of {peer_repeats})",
        caption=f"targets: {result['target_mb_s']:g} MB/s and {result['target_speedup']:g}x the PyPI package",
    )
    table.add_column("file", no_wrap=True)
    for name in ("MB", "loligo MB/s", "json MB/s", "sjson (PyPI) MB/s", "speed-up vs sjson"):
        table.add_column(name, justify="right")
    for row in result["rows"]:
        peer = "-" if row["peer_mb_s"] is None else f"{row['peer_mb_s']:.1f}"
        speedup = "-" if row["speedup_vs_peer"] is None else f"{row['speedup_vs_peer']:.1f}x"
        table.add_row(
            row["file"], f"{row['mb']:.2f}", f"{row['loligo_mb_s']:.1f}", f"{row['json_mb_s']:.1f}", peer, speedup
        )
    Console().print(table)
