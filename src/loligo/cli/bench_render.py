"""``loligo bench render``: the renderer's passes on the crowd against a plain baseline, and the GL demo's fps."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo.bench import render_bench
from loligo.cli.apps import bench_app
from loligo.cli.demo import _shipped_clips
from loligo.cli.output import wide_console
from loligo.render.video import parse_size


@bench_app.command("render")
def bench_render(
    characters: int = typer.Option(1000, min=1, help="Characters of the first crowd."),
    bones: int = typer.Option(90_000, min=1, help="Bones of the second crowd (characters = bones / mean clip bones)."),
    frames: int = typer.Option(100, min=1, help="Timed frames per thread count and for the baseline."),
    block: int = typer.Option(10, min=1, help="Frames run on one configuration before switching to the next."),
    threads: list[int] = typer.Option([1, 2], "--threads", "-t", min=1, help="Thread counts (repeat the option)."),
    gl_frames: int = typer.Option(5, "--gl-frames", min=0, help="Frames of the GL demo timing (0: skip it)."),
    size: str = typer.Option("640x360", "--size", help="Pixels of the GL demo timing, WIDTHxHEIGHT."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the tables."),
) -> None:
    """Gather, merge-n-sort, display-list build and submit per frame (null back-end) on each thread count and
    for the baseline (one context, a Python list of draws, sorted()), then the whole demo's fps on GL."""
    pixels = parse_size(size)
    with Progress(console=Console(stderr=True), transient=True) as progress:
        clips = _shipped_clips(progress)
        task = progress.add_task("bench render", total=render_bench.steps(frames, block))
        result = render_bench.run(clips, characters, bones, frames, block, threads, gl_frames, pixels,
                                  on_step=lambda: progress.advance(task))  # fmt: skip
    if as_json:
        typer.echo(json.dumps(result))
        return
    console = wide_console()
    for case in result["crowds"]:
        table = Table(title=f"render front end: {case['characters']} characters, {case['bones']} bones, "
                      f"{case['instances']} instances, {case['draws']} draws (medians of {result['frames']} frames, "
                      f"{result['cpu_count']} cores)")  # fmt: skip
        for name in ("threads", "gather ms", "merge-n-sort ms", "build ms", "submit ms", "front end ms", "speed-up"):
            table.add_column(name, justify="right")
        for r in case["runs"]:
            table.add_row(str(r["threads"]), f"{r['gather_ms']:.3f}", f"{r['merge_sort_ms']:.3f}", f"{r['build_ms']:.3f}",
                          f"{r['submit_ms']:.3f}", f"{r['front_end_ms']:.3f}", f"{r['speedup']:.1f}x")  # fmt: skip
        console.print(table)
        console.print(f"display list equal to the baseline's: {case['outputs_match']}")
    gl = result["gl"]
    if gl:
        console.print(f"GL demo ({gl['characters']} characters, {gl['size'][0]}x{gl['size'][1]}, llvmpipe, "
                      f"{gl['threads']} threads): {gl['frame_ms']:.1f} ms per frame = {gl['fps']:.2f} fps; "
                      f"submit {gl['submit_ms']:.1f} ms, finish + readback {gl['gpu_ms']:.1f} ms")  # fmt: skip
    verdict = "meets" if result["meets_target"] else "does NOT meet"
    console.print(f"2 threads, {characters} characters: {verdict} the target (front end under "
                  f"{result['target_ms']} ms and {result['target_speedup']:.0f}x the baseline); "
                  f"load average {result['load_average'][0]:.1f}")  # fmt: skip
