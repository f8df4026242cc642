"""The crowd scene of the BitSquid profiler screenshot: many individually animated characters, timed per frame."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from loligo import profiler
from loligo.anim.runtime import CompressedClip
from loligo.engine.world import FrameTimes, World

SPACING = 1.5  # metres between neighbours on the crowd's grid
SPEEDS = (0.8, 1.25)  # playback speeds are drawn from this range
_STATS = ("frame_ms_median", "frame_ms_p95", "animation_player_ms_median", "scene_graph_ms_median", "bones_per_second")


def populate(world: World, characters: int, seed: int = 0) -> None:
    """Add ``characters`` units on a square grid ``SPACING`` metres apart, each facing a random way and
    playing a random clip from a random time at a random speed (looping)."""
    rng = np.random.default_rng(seed)
    clips = world.player.clips
    side = max(1, int(np.ceil(np.sqrt(characters))))
    for i in range(characters):
        clip_index = int(rng.integers(len(clips)))
        row, col = divmod(i, side)
        world.spawn(
            clip_index,
            position=((col - side / 2) * SPACING, 0.0, (row - side / 2) * SPACING),
            heading=float(rng.uniform(-np.pi, np.pi)),
            time=float(rng.uniform(0.0, clips[clip_index].duration)),
            speed=float(rng.uniform(*SPEEDS)),
        )


@dataclass
class CrowdRun:
    """What a crowd run measured: per frame the wall milliseconds of the whole frame and of each system."""

    characters: int
    bones: int
    threads: int
    frame_ms: np.ndarray
    animation_ms: np.ndarray
    scene_graph_ms: np.ndarray

    @property
    def frames(self) -> int:
        return len(self.frame_ms)

    def summary(self) -> dict:
        """One JSON-ready object: counts, frame time median and p95, each system's median ms, bones per
        second (bones animated and transformed per second of frame time, at the median); the times are None
        when no frame ran."""
        if not self.frames:
            stats = dict.fromkeys(_STATS)
        else:
            median = float(np.median(self.frame_ms))
            stats = {
                "frame_ms_median": median,
                "frame_ms_p95": float(np.percentile(self.frame_ms, 95)),
                "animation_player_ms_median": float(np.median(self.animation_ms)),
                "scene_graph_ms_median": float(np.median(self.scene_graph_ms)),
                "bones_per_second": self.bones / (median / 1000.0),
            }
        return {"characters": self.characters, "bones": self.bones, "frames": self.frames, "threads": self.threads,
                **stats}  # fmt: skip


def run_crowd(
    clips: list[CompressedClip],
    characters: int = 1000,
    frames: int | None = 300,
    threads: int | None = None,
    dt: float = 1.0 / 60.0,
    seed: int = 0,
    fps: float | None = None,
    stop: threading.Event | None = None,
    on_frame: Callable[[FrameTimes], None] | None = None,
    recorder: profiler.Recorder = profiler.recorder,
    systems: Callable[[World], Callable[[float], object]] | None = None,
) -> CrowdRun:
    """Build a crowd of ``characters`` on ``clips`` and run ``frames`` frames of ``dt`` seconds (None: until
    ``stop`` is set) on ``threads`` threads (None: one per core).

    ``fps`` caps the frame rate (None: as fast as possible); ``on_frame`` is called after each frame;
    ``recorder`` is the profiler the world reports to. ``systems``, given the world once populated, returns an
    update that every frame runs with ``dt`` before the world's frame, inside the same profiler frame (the
    gameplay demo's scene); its time is not in the returned figures.
    """
    with World(clips, threads, recorder=recorder) as world:
        populate(world, characters, seed)
        update = systems(world) if systems else None
        times: list[FrameTimes] = []
        while (frames is None or len(times) < frames) and not (stop and stop.is_set()):
            began = time.perf_counter()
            if update:
                update(dt)
            times.append(world.frame(dt))
            if on_frame:
                on_frame(times[-1])
            if fps:
                time.sleep(max(0.0, 1.0 / fps - (time.perf_counter() - began)))
        ms = np.array([(t.total, t.animation, t.scene_graph) for t in times]).reshape(-1, 3) * 1000.0
        return CrowdRun(characters, world.num_bones, world.threads, ms[:, 0], ms[:, 1], ms[:, 2])
