"""``loligo bench gameplay``: island build time, and the pickup scene serial vs parallel (Numba, Lua handlers),
with and without the player island."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.bench import gameplay_bench
from loligo.cli.apps import bench_app
from loligo.cli.output import wide_console


@bench_app.command("gameplay")
def bench_gameplay(
    characters: int = typer.Option(1000, min=1, help="Characters in each scene (items: half as many)."),
    frames: int = typer.Option(120, min=1, help="Timed frames per scene and thread count."),
    block: int = typer.Option(20, min=1, help="Frames run on one thread count before switching to the next."),
    threads: list[int] = typer.Option(
        [1, 2], "--threads", "-t", min=1, help="Thread counts to compare (repeat the option); the first is the base."
    ),
    handlers: list[str] = typer.Option(["numba", "lua"], "--handlers", help="Handler languages: numba, lua."),
    think_interval: float = typer.Option(
        0.0, min=0.0, help="Mean seconds between steering decisions (0: every character steers every frame)."
    ),
    heavy: int = typer.Option(
        gameplay_bench.HEAVY, min=1, help="Headings a heavy steering script scores (the demo's scene: 16)."
    ),
    repeats: int = typer.Option(50, min=1, help="Island builds timed per size (the median is kept)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the tables."),
) -> None:
    """Island build for 10 000 / 100 000 events, and gameplay frame time serial vs parallel for the pickup
    scene (the demo's steering, then heavier steering scripts) and the player-island scene (joined, player
    global, aura commuting)."""
    unknown = sorted(set(handlers) - {"numba", "lua"})
    if unknown:
        raise typer.BadParameter(f"unknown handlers {unknown}: expected numba or lua", param_hint="--handlers")
    steps = -(-frames // block) * len(gameplay_bench.SCENARIOS) * len(handlers)
    with Progress(console=Console(stderr=True), transient=True) as progress:
        task = progress.add_task("bench gameplay", total=steps)
        result = gameplay_bench.run(characters, frames, block, threads, handlers, think_interval=think_interval,
                                    heavy=heavy, repeats=repeats, on_step=lambda: progress.advance(task))  # fmt: skip
    if as_json:
        typer.echo(json.dumps(result))
        return
    console = wide_console()
    build = Table(title=f"island build (crowd-like pairs, median of {repeats}; load {result['load_average']:.1f})")
    for name in ("events", "wall ms", "cpu ms", "islands", "largest share"):
        build.add_column(name, justify="right")
    for row in result["build"]:
        build.add_row(f"{row['events']:,}", f"{row['wall_ms']:.3f}", f"{row['cpu_ms']:.3f}", f"{row['islands']:,}",
                      f"{row['largest_share']:.3f}")  # fmt: skip
    console.print(build)
    verdict = "under" if result["meets_target"] else "NOT under"
    console.print(f"10 000 events: {verdict} the {result['target_build_ms']} ms target (CPU time)")
    scenes = Table(
        title=f"gameplay frame, {characters} characters, medians of {frames} frames ({result['cpu_count']} cores)"
    )
    for name in ("scene", "handlers", "threads", "frame ms", "events ms", "speed-up", "events", "islands",
                 "largest share", "largest job ms", "serial ms", "efficiency", "bound"):  # fmt: skip
        scenes.add_column(name, justify="left" if name in ("scene", "handlers") else "right")
    for row in result["scenes"]:
        scenes.add_row(row["scene"], row["handlers"], str(row["threads"]), f"{row['frame_ms']:.3f}",
                       f"{row['events_ms']:.3f}", f"{row['speedup']:.2f}x", f"{row['events']:.0f}",
                       f"{row['islands']:.0f}", f"{row['largest_share']:.3f}", f"{row['largest_job_ms']:.3f}",
                       f"{row['serial_ms']:.3f}", f"{row['efficiency']:.2f}",
                       f"{row['bound']:.2f}x")  # fmt: skip
    console.print(scenes)
