"""The world: units (animated characters placed in the scene), the animation player and the scene graph.

A frame runs the player, then the scene graph, each as a profiler scope named as in the BitSquid profiler
screenshot, and ends the profiler's frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from time import perf_counter

import numpy as np

from loligo import profiler
from loligo.anim.runtime import CompressedClip
from loligo.engine.animation_player import AnimationPlayer
from loligo.engine.scene_graph import SceneGraph, placement_matrices
from loligo.jobs import JobSystem

SYSTEMS = ("AnimationPlayer::update", "SceneGraphManager::update")


@dataclass(frozen=True)
class FrameTimes:
    """Wall seconds of one frame: each system's update and the whole frame (``frame_end`` included)."""

    animation: float
    scene_graph: float
    total: float


class World:
    """Owns the job system (``threads`` threads counting the caller; None: one per core), the units, the
    :class:`AnimationPlayer` and the :class:`SceneGraph`. ``kernel_jobs`` is the number of jobs each system
    fans out per frame. Scopes, counters and frame ends go to ``recorder`` (the process-wide profiler by default).
    Use as a context manager, or call :meth:`close`."""

    def __init__(
        self,
        clips: list[CompressedClip],
        threads: int | None = None,
        kernel_jobs: int = 10,
        recorder: profiler.Recorder = profiler.recorder,
    ) -> None:
        self.jobs = JobSystem(threads)
        self.kernel_jobs = kernel_jobs
        self.recorder = recorder
        try:
            self.player = AnimationPlayer(clips, self.jobs, kernel_jobs, recorder.scope)
        except BaseException:
            self.jobs.close()  # no worker threads left behind by a refused argument
            raise
        self._positions: list[np.ndarray] = []
        self._headings: list[float] = []
        self._graph: SceneGraph | None = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the job system's worker threads."""
        self.jobs.close()

    @property
    def threads(self) -> int:
        return self.jobs.threads

    @property
    def num_units(self) -> int:
        return len(self._headings)

    @property
    def num_bones(self) -> int:
        return int(self.player.bone_offsets[-1])

    def spawn(
        self,
        clip_index: int,
        position: tuple[float, float, float] = (0.0, 0.0, 0.0),
        heading: float = 0.0,
        time: float = 0.0,
        speed: float = 1.0,
        loop: bool = True,
    ) -> int:
        """Add a unit at ``position`` (metres) turned ``heading`` radians about +Y, playing clip ``clip_index``
        from ``time`` seconds at ``speed``; returns the unit index (also its player instance index)."""
        unit = self.player.add(clip_index, time=time, speed=speed, loop=loop)
        self._positions.append(np.asarray(position, dtype=np.float64).reshape(3))
        self._headings.append(float(heading))
        self._graph = None  # the bone rows changed: rebuilt at the next frame
        return unit

    @property
    def scene_graph(self) -> SceneGraph:
        """The scene graph of the current units (built on first use after units were added)."""
        if self._graph is None:
            positions = np.array(self._positions).reshape(-1, 3)
            placements = placement_matrices(positions, np.array(self._headings))
            self._graph = SceneGraph(
                self.player.parents, self.player.bone_offsets, placements, self.jobs, self.kernel_jobs,
                self.recorder.scope,
            )  # fmt: skip
        return self._graph

    def unit_world(self, unit: int) -> np.ndarray:
        """World matrices ``(bones, 3, 4)`` of one unit's bones after the last frame."""
        offsets = self.player.bone_offsets
        return self.scene_graph.world[offsets[unit] : offsets[unit + 1]]

    def frame(self, dt: float) -> FrameTimes:
        """Advance by ``dt`` seconds: the animation player, then the scene graph; then the recorder's ``frame_end()``."""
        graph = self.scene_graph
        player = self.player
        t0 = perf_counter()
        with self.recorder.scope(SYSTEMS[0]):
            player.update(dt)
        t1 = perf_counter()
        with self.recorder.scope(SYSTEMS[1]):
            graph.update(player.rotations, player.translations, player.scales)
        t2 = perf_counter()
        self.recorder.counter("bones", len(graph.parents))
        self.recorder.frame_end()
        return FrameTimes(t1 - t0, t2 - t1, perf_counter() - t0)
