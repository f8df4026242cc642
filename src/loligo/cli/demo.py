"""``loligo demo`` (the crowd scene) and ``loligo bench crowd`` (its frame time at 90 000 bones)."""

from __future__ import annotations

import json
import signal
import threading
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo import profiler
from loligo.anim.runtime import CompressedClip
from loligo.bench import crowd_bench
from loligo.cli.apps import app, bench_app
from loligo.cli.output import wide_console
from loligo.data import cache_dir, compiled_clips
from loligo.engine.crowd import run_crowd
from loligo.errors import LoligoError
from loligo.gameplay.crowd_demo import GameplayDemo, GameplayHandlers
from loligo.gameplay.crowd_demo import table_rows as gameplay_rows
from loligo.render import crowd_video


def _shipped_clips(progress: Progress, compressed_now: set[str] | None = None) -> list[CompressedClip]:
    """The shipped clips, compressing the ones not cached yet under a progress bar (their names are added to
    ``compressed_now``)."""
    task = None

    def on_compress(name: str, done: int, to_do: int) -> None:
        nonlocal task
        if task is None:
            task = progress.add_task(f"first run: compressing the shipped clips into {cache_dir()}", total=to_do)
        progress.update(task, completed=done, description=f"compressing {name}" if name else "compressed")
        if name and compressed_now is not None:
            compressed_now.add(name)

    return compiled_clips(on_compress=on_compress)


def _clips_table(clips: list[CompressedClip], compressed_now: set[str]) -> Table:
    """What the crowd plays: each shipped clip's size raw (ACL's count) and compiled, and where it came from."""
    table = Table(title=f"shipped clips (default profile, {clips[0].threshold * 100:g} cm bound)")
    for name in ("clip", "source", "bones", "samples", "raw bytes", ".lanim bytes", "ratio", "loaded"):
        table.add_column(name, justify="left" if name in ("clip", "source", "loaded") else "right")
    for c in clips:
        raw = 40 * len(c.bone_names) * c.num_samples
        packed = c.sizes()["compressed"]
        table.add_row(
            c.name, c.source, str(len(c.bone_names)), f"{c.num_samples} at {c.sample_rate:g} Hz", f"{raw:,}",
            f"{packed:,}", f"{raw / packed:.1f} : 1", "compressed now" if c.name in compressed_now else "from cache",
        )  # fmt: skip
    return table


def _print_crowd(
    summary: dict, clips_table: Table, with_gameplay: bool, profile: Path | None, written: list[Path]
) -> None:
    """The run's tables (shipped clips, then the frame times) and the files written."""
    console = wide_console()
    console.print(clips_table)
    table = Table(
        title=f"crowd: {summary['characters']} characters, {summary['bones']} bones, "
        f"{summary['frames']} frames, {summary['threads']} threads"
    )
    table.add_column("measure")
    table.add_column("value", justify="right")
    for label, key, fmt in (
        ("frame time, median", "frame_ms_median", "{:.3f} ms"),
        ("frame time, p95", "frame_ms_p95", "{:.3f} ms"),
        ("AnimationPlayer::update, median", "animation_player_ms_median", "{:.3f} ms"),
        ("SceneGraphManager::update, median", "scene_graph_ms_median", "{:.3f} ms"),
        ("bones per second", "bones_per_second", "{:,.0f}"),
    ):
        table.add_row(label, "no frames" if summary[key] is None else fmt.format(summary[key]))
    table.add_row("threads used", str(summary["threads"]))
    for row in gameplay_rows(summary) if with_gameplay else ():
        table.add_row(*row)
    console.print(table)
    if profile:
        typer.echo(f"wrote {profile}")
    for path in written:
        typer.echo(f"wrote {path}")


@app.command("demo")
def demo(
    characters: int = typer.Option(1000, min=1, help="Characters in the crowd, each on a random shipped clip."),
    frames: int = typer.Option(
        300, min=0, help="Frames to run (0: until Ctrl-C; Ctrl-C always ends the run after the current frame)."
    ),
    threads: int | None = typer.Option(
        None, min=1, help="Threads that run the kernel jobs, the main thread included (default: one per core)."
    ),
    dt: float = typer.Option(
        1.0 / 60.0, min=0.0, show_default=False, help="Seconds of animation each frame advances. \\[default: 1/60 s]"
    ),
    fps: float = typer.Option(0.0, min=0.0, help="Frame-rate cap (0: as fast as possible)."),
    seed: int = typer.Option(0, help="Seed of the random clips, times, speeds and headings."),
    profile: Path | None = typer.Option(None, "--profile", help="Write the run as a Chrome trace JSON file."),
    profile_port: int | None = typer.Option(
        None, "--profile-port", min=0, max=65535, help="Stream frames to profiler viewers on 127.0.0.1:PORT (0: free)."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
    gameplay: bool = typer.Option(
        False, "--gameplay", help="Also run gameplay: the crowd steers, picks up items and bumps (docs/gameplay.md)."
    ),
    gameplay_handlers: GameplayHandlers = typer.Option(
        "numba", "--gameplay-handlers", help="Language of the gameplay event handlers."
    ),
    render: Path | None = typer.Option(None, "--render", help="Also draw the last frame (OpenGL) into this .png."),
    video: Path | None = typer.Option(None, "--video", help="Also draw every frame into this .mp4 or .gif (30 fps)."),
    size: str = typer.Option("640x360", "--size", help="Pixels of --render and --video, WIDTHxHEIGHT."),
) -> None:
    """Animate a crowd (animation player, then scene graph, in parallel jobs) and print its frame times;
    --render/--video then draw the same crowd (render jobs: gather, merge-n-sort, display lists, submit)."""
    if profile and not profile.resolve().parent.is_dir():
        raise LoligoError(f"{profile}: cannot write: the folder does not exist")  # before the run, not after
    pictures = [p for p in (render, video) if p]
    pixels = crowd_video.check_outputs(pictures, size)
    written: list[Path] = []
    # Ctrl-C ends the run after the current frame: the table and the trace still cover every frame run.
    stop = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *_: stop.set())
    compressed_now: set[str] = set()
    game = GameplayDemo(characters, gameplay_handlers.value, seed) if gameplay else None
    try:
        with Progress(console=Console(stderr=True), transient=True) as progress:
            clips = _shipped_clips(progress, compressed_now)
            with profiler.session(port=profile_port, trace_path=profile) as run:
                if run.port is not None:
                    print(f"profiler stream on 127.0.0.1:{run.port}", flush=True)  # scripts and tests read this
                task = progress.add_task(f"crowd of {characters}", total=frames or None)
                result = run_crowd(
                    clips, characters, frames or None, threads, dt, seed, fps or None, stop=stop,
                    on_frame=lambda _times: progress.advance(task), systems=game and game.attach,
                )  # fmt: skip
                if pictures:
                    # The film reruns the same frames; its own gameplay scene (same seed) places the items drawn.
                    filmed = GameplayDemo(characters, gameplay_handlers.value, seed) if gameplay else None
                    written = crowd_video.record_with_progress(progress, clips, pictures, characters, result.frames,
                                                               threads, dt, seed, pixels, filmed and filmed.attach,
                                                               filmed and filmed.item_centres)  # fmt: skip
    finally:
        signal.signal(signal.SIGINT, previous)
    summary = {**result.summary(), **(game.summary() if game else {})}
    if as_json:
        for path in written:
            typer.echo(f"wrote {path}", err=True)  # stdout stays one JSON object
        typer.echo(json.dumps(summary))
        return
    _print_crowd(summary, _clips_table(clips, compressed_now), game is not None, profile, written)


@bench_app.command("crowd")
def bench_crowd(
    bones: int = typer.Option(90_000, min=1, help="Bones per frame (characters = bones / mean clip bone count)."),
    frames: int = typer.Option(200, min=1, help="Timed frames per thread count."),
    block: int = typer.Option(20, min=1, help="Frames run on one thread count before switching to the next."),
    threads: list[int] = typer.Option(
        [1, 2], "--threads", "-t", min=1, help="Thread counts to compare (repeat the option); the first is the base."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
) -> None:
    """Frame time of the animation player plus scene graph for a crowd, on each thread count."""
    with Progress(console=Console(stderr=True), transient=True) as progress:
        clips = _shipped_clips(progress)
        task = progress.add_task("bench crowd", total=-(-frames // block) * len(threads))
        result = crowd_bench.run(clips, bones, frames, block, threads, on_step=lambda: progress.advance(task))
    if as_json:
        typer.echo(json.dumps(result))
        return
    table = Table(
        title=f"crowd: {result['characters']} characters, {result['bones']} bones, "
        f"{result['frames']} frames per thread count (medians, {result['cpu_count']} cores)"
    )
    for name in ("threads", "animation ms", "scene graph ms", "both ms", "speed-up", "frame ms", "frame p95 ms"):
        table.add_column(name, justify="right")
    for row in result["runs"]:
        table.add_row(
            str(row["threads"]), f"{row['animation_player_ms_median']:.3f}", f"{row['scene_graph_ms_median']:.3f}",
            f"{row['systems_ms_median']:.3f}", f"{row['speedup']:.2f}x", f"{row['frame_ms_median']:.3f}",
            f"{row['frame_ms_p95']:.3f}",
        )  # fmt: skip
    console = Console()
    console.print(table)
    verdict = "under" if result["meets_target"] else "NOT under"
    console.print(f"animation + scene graph with 2 threads: {verdict} the {result['target_ms']} ms target")
