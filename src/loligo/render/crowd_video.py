"""The crowd on film: run the crowd scene and render its frames (a video) or its last frame (a picture)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from time import perf_counter

import numpy as np
from rich.progress import Progress

from loligo import profiler
from loligo.anim.runtime import CompressedClip
from loligo.engine.crowd import populate
from loligo.engine.world import World
from loligo.render.renderer import Renderer
from loligo.render.video import FrameWriter, check_output, parse_size


@dataclass
class Recording:
    """What a recording wrote and how fast it went: ``files``; per rendered frame the wall seconds of the
    world's frame plus rendering (``frame_seconds``) and of the render front end alone (``front_end_seconds``)."""

    files: list[Path]
    frame_seconds: np.ndarray
    front_end_seconds: np.ndarray

    @property
    def fps(self) -> float:
        return float(1.0 / np.median(self.frame_seconds)) if len(self.frame_seconds) else 0.0


def record_crowd(
    clips: list[CompressedClip],
    outputs: Sequence[Path],
    characters: int = 1000,
    frames: int = 300,
    threads: int | None = None,
    dt: float = 1.0 / 60.0,
    seed: int = 0,
    size: tuple[int, int] = (640, 360),
    fps: float = 30.0,
    backend: str = "gl",
    on_frame: Callable[[], None] | None = None,
    recorder: profiler.Recorder = profiler.recorder,
    systems: Callable[[World], Callable[[float], object]] | None = None,
    props: Callable[[], np.ndarray] | None = None,
) -> Recording:
    """Run ``frames`` frames of the crowd of :func:`loligo.engine.crowd.populate` and write ``outputs``: a
    ``.png`` gets the last frame, a ``.gif``/``.mp4`` every frame at ``fps``. Frames that no video needs are
    not rendered. ``on_frame`` is called after each frame. ``systems`` is as in
    :func:`loligo.engine.crowd.run_crowd` (run before each world frame); ``props`` gives the centres of the
    cubes drawn with each rendered frame (:meth:`Renderer.set_props`: the gameplay demo's items)."""
    with World(clips, threads, recorder=recorder) as world:
        populate(world, characters, seed)
        update = systems(world) if systems else None
        with Renderer(world, backend, size, recorder=recorder) as renderer:
            return _record(world, renderer, outputs, max(1, frames), dt, size, fps, on_frame, update, props)


def _record(world: World, renderer: Renderer, outputs: Sequence[Path], frames: int, dt: float,
            size: tuple[int, int], fps: float, on_frame: Callable[[], None] | None,
            update: Callable[[float], object] | None, props: Callable[[], np.ndarray] | None) -> Recording:  # fmt: skip
    writers = [FrameWriter(path, size, fps) for path in outputs]
    try:
        every = any(w.kind != ".png" for w in writers)
        took, front = [], []
        for i in range(frames):
            began = perf_counter()
            if update:
                update(dt)
            world.frame(dt)
            if every or i == frames - 1:
                if props:
                    renderer.set_props(props())
                image = renderer.render_frame()
                took.append(perf_counter() - began)
                front.append(renderer.times.front_end)
                for w in writers:
                    if w.kind != ".png" or i == frames - 1:
                        w.write(image)
            if on_frame:
                on_frame()
        # World.frame ends each profiler frame before the render that follows it: the last render closes one.
        renderer.recorder.frame_end()
        files = [w.close() for w in writers]
    except BaseException:
        for w in writers:
            w.discard()
        raise
    return Recording(files, np.array(took), np.array(front))


def check_outputs(paths: Sequence[Path], size: str) -> tuple[int, int]:
    """The pixel size ``WIDTHxHEIGHT`` of ``size``, once every output path is known to be writable (before
    any work)."""
    pixels = parse_size(size)
    for path in paths:
        check_output(path, pixels)
    return pixels


def record_with_progress(
    progress: Progress, clips: list[CompressedClip], outputs: Sequence[Path], characters: int, frames: int,
    threads: int | None, dt: float, seed: int, size: tuple[int, int],
    systems: Callable[[World], Callable[[float], object]] | None = None,
    props: Callable[[], np.ndarray] | None = None,
) -> list[Path]:  # fmt: skip
    """:func:`record_crowd` on the GL back-end under a progress bar; returns the files written."""
    task = progress.add_task(f"rendering {characters} characters at {size[0]}x{size[1]}", total=max(1, frames))
    recording = record_crowd(clips, outputs, characters, frames, threads, dt, seed, size,
                             on_frame=lambda: progress.advance(task), systems=systems, props=props)  # fmt: skip
    return recording.files
