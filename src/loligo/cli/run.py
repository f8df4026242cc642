"""``loligo run GAME.lua|GAME.py``: play a game script on the shipped clips."""

from __future__ import annotations

import json
import re
import signal
import sys
import threading
from contextlib import nullcontext
from pathlib import Path

import typer
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

from loligo import profiler
from loligo.cli.apps import app
from loligo.cli.demo import _shipped_clips
from loligo.cli.output import wide_console
from loligo.errors import LoligoError
from loligo.render import BACKENDS
from loligo.render.video import FrameWriter, check_output, parse_size
from loligo.script.loop import GameLoop, StrictStop

_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*(kb|mb)\s*$", re.IGNORECASE)


def parse_kilobytes(text: str) -> int:
    """``"64KB"`` -> 64, ``"1MB"`` -> 1024, ``"0"`` -> 0: a size with its unit (0 needs none)."""
    if text.strip() == "0":
        return 0
    match = _SIZE.match(text)
    if not match:
        raise LoligoError(f"--gc-step {text!r}: expected a size with its unit, like 64KB or 1MB (or 0)")
    value = float(match.group(1)) * (1024 if match.group(2).lower() == "mb" else 1)
    return max(1, round(value))


def parse_settings(pairs: list[str]) -> dict[str, float]:
    """``["characters=1000"]`` -> ``{"characters": 1000.0}`` (what ``World.setting`` reads)."""
    settings = {}
    for pair in pairs:
        name, _, value = pair.partition("=")
        try:
            settings[name.strip()] = float(value)
        except ValueError:
            raise LoligoError(f"--set {pair!r}: expected NAME=NUMBER, like characters=1000") from None
        if not name.strip().isidentifier():
            raise LoligoError(f"--set {pair!r}: the name must be an identifier, like characters")
    return settings


def _report(frame: int, message: str) -> None:
    Console(stderr=True).print(f"frame {frame}: {message}", highlight=False, markup=False, soft_wrap=True)


@app.command("run")
def run(
    game: Path = typer.Argument(..., help="The game script: a .lua file (sandboxed LuaJIT) or a .py file."),
    frames: int = typer.Option(300, min=0, help="Frames to run (0: until Ctrl-C, which ends after the current frame)."),
    headless: bool = typer.Option(False, "--headless", help="No window (there is no windowed mode yet)."),
    render: str | None = typer.Option(
        None, "--render", help="Draw every frame with the renderer's back-end: null (front end only) or gl."
    ),
    video: Path | None = typer.Option(
        None, "--video", help="Write the frames drawn (with gl) to this .mp4 or .gif, or the last one to a .png."
    ),
    size: str = typer.Option("640x360", "--size", help="Pixels of --render and --video, WIDTHxHEIGHT."),
    dt: float = typer.Option(1.0 / 60.0, min=0.0, help="Seconds of game time per frame."),
    strict: bool = typer.Option(False, "--strict", help="Stop at the first script error (exit 2) instead of going on."),
    gc_step: str = typer.Option(
        "64KB", "--gc-step", help="Lua collector work per frame, done after update (0: LuaJIT's automatic collector)."
    ),
    settings: list[str] = typer.Option([], "--set", help="NAME=NUMBER for the script's World.setting (repeatable)."),
    threads: int | None = typer.Option(1, min=1, help="Threads of the engine's animation and scene graph jobs."),
    seed: int = typer.Option(0, help="Seed of World.random."),
    profile: Path | None = typer.Option(None, "--profile", help="Write the run as a Chrome trace JSON file."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
) -> None:
    """Run a game script: init(), then each frame on_event(event) for last frame's events, update(dt) and the
    engine (animation, scene graph); shutdown() at the end. Script errors are reported once per frame."""
    kb = parse_kilobytes(gc_step)
    if render not in (None, *BACKENDS):
        raise LoligoError(f"--render {render!r}: expected one of {', '.join(BACKENDS)}")
    pixels = parse_size(size)
    if video:
        if render == "null":
            raise LoligoError("--video needs pictures: use --render gl (the default with --video)")
        render = "gl"
        check_output(video, pixels)
    values = parse_settings(settings)
    if profile and not profile.resolve().parent.is_dir():
        raise LoligoError(f"{profile}: cannot write: the folder does not exist")
    if not headless:
        Console(stderr=True).print("no window yet: running headless", highlight=False)
    stop = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        with Progress(console=Console(stderr=True), transient=True) as progress:
            clips = _shipped_clips(progress)
            film_or_none = FrameWriter(video, pixels, 1.0 / dt if dt else 30.0) if video else nullcontext()
            with profiler.session(trace_path=profile), GameLoop(
                game, clips, strict=strict, gc_step_kb=kb if game.suffix == ".lua" else 0, threads=threads,
                seed=seed, settings=values, dt=dt, report=_report, render=(render, pixels) if render else None,
            ) as loop, film_or_none as film:  # fmt: skip
                task = progress.add_task(f"{game.name}", total=frames or None)

                def on_frame() -> None:
                    progress.advance(task)
                    image = loop.engine.renderer.image if film else None
                    if image is not None:
                        film.write(image)

                loop.run(frames, stop=stop.is_set, on_frame=on_frame)
                summary = loop.times.summary() | {"units": loop.engine.units.alive, "error_frames": loop.errors}
    except StrictStop as exc:
        message = str(exc)
        if "\n" in message:  # the traceback first, then the one error line
            print(message, file=sys.stderr)
        raise LoligoError(f"{game.name}: stopped (--strict): {message.splitlines()[0]}") from None
    finally:
        signal.signal(signal.SIGINT, previous)
    if as_json:
        typer.echo(json.dumps(summary))
        return
    _print_summary(game, summary)
    for written in (profile, video):
        if written:
            typer.echo(f"wrote {written}")


def _print_summary(game: Path, summary: dict) -> None:
    table = Table(title=f"{game.name}: {summary['frames']} frames, {summary['units']} units at the end")
    table.add_column("per frame")
    table.add_column("median ms", justify="right")
    table.add_column("p99 ms", justify="right")
    for label, key in (("script callbacks", "script"), ("engine", "engine"), ("Lua collector step", "gc"),
                       ("whole frame", "frame")):  # fmt: skip
        med, p99 = summary[f"{key}_ms_median"], summary[f"{key}_ms_p99"]
        table.add_row(label, "-" if med is None else f"{med:.3f}", "-" if p99 is None else f"{p99:.3f}")
    wide_console().print(table)
    if summary["error_frames"]:
        typer.echo(f"{summary['error_frames']} frames had script errors (see above)")
