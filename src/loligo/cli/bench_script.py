"""``loligo bench script``: engine calls from Lua and Python, the crowd game per language, the GC budget."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.bench import script_bench
from loligo.cli.apps import bench_app
from loligo.cli.demo import _shipped_clips
from loligo.cli.output import wide_console


@bench_app.command("script")
def bench_script(
    characters: int = typer.Option(1000, min=1, help="Characters of the crowd game."),
    frames: int = typer.Option(300, min=1, help="Timed frames per game run."),
    calls: int = typer.Option(200_000, min=1000, help="Calls per timing of a single-call case (bulk: calls / 1000)."),
    repeats: int = typer.Option(5, min=1, help="Timings per call case; the fastest is kept."),
    budgets_kb: list[int] = typer.Option(
        [32, 64, 256], "--budget-kb", min=1, help="Lua collector budgets per frame in KB to compare (repeatable)."
    ),
    game_dir: Path | None = typer.Option(None, help="Folder of the crowd game (default: examples/crowd_game)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the tables."),
) -> None:
    """Time calls into the engine from Lua and Python, the crowd game in Lua, Python and NumPy, and the
    Lua collector with and without a per-frame budget."""
    with Progress(console=Console(stderr=True), transient=True) as progress:
        clips = _shipped_clips(progress)
        progress.add_task("bench script", total=None)
        result = script_bench.run(clips, game_dir, characters, frames, calls, repeats, budgets_kb)
    if as_json:
        typer.echo(json.dumps(result))
        return
    console = wide_console()
    calls_table = Table(title=f"a call into the engine (target: Lua under {result['targets']['lua_call_us']} us)")
    for name in ("language", "case", "us per call", "vs baseline"):
        calls_table.add_column(name, justify="left" if name in ("language", "case") else "right")
    for r in result["calls"]:
        calls_table.add_row(r["language"], r["case"], f"{r['us']:.3f}", f"{r['vs_baseline']:.1f}x")
    console.print(calls_table)
    crowd = Table(
        title=f"crowd game, {result['characters']} characters, {result['frames']} frames "
        f"(target: script layer under {result['targets']['script_layer_ms']} ms)"
    )
    for name in ("script", "script ms median", "script ms p99", "vs NumPy", "frame ms median", "frame ms p99"):
        crowd.add_column(name, justify="left" if name == "script" else "right")
    for r in result["crowd"]:
        crowd.add_row(r["language"], f"{r['script_ms_median']:.3f}", f"{r['script_ms_p99']:.3f}",
                      f"{r['vs_numpy']:.2f}x", f"{r['frame_ms_median']:.3f}", f"{r['frame_ms_p99']:.3f}")  # fmt: skip
    console.print(crowd)
    gc = Table(title="Lua collector: script + collector ms per frame, 1000 tables of garbage a frame")
    for name in ("collector", "median", "p99", "max", "CPU median", "CPU p99", "CPU max", "memory KB at the end"):
        gc.add_column(name, justify="left" if name == "collector" else "right")
    for r in result["gc"]:
        gc.add_row(r["collector"], *(f"{r[k]:.3f}" for k in ("ms_median", "ms_p99", "ms_max", "cpu_ms_median",
                   "cpu_ms_p99", "cpu_ms_max")), f"{r['memory_kb']:,.0f}")  # fmt: skip
    console.print(gc)
    met = result["meets_targets"]
    typer.echo(f"targets: Lua call {'met' if met['lua_call'] else 'missed'}, "
               f"script layer {'met' if met['script_layer'] else 'missed'}")  # fmt: skip
