"""The animation player: every playing instance's local pose, advanced each frame in parallel kernel jobs."""

from __future__ import annotations

import numpy as np

from loligo import profiler
from loligo.anim.runtime import CompressedClip
from loligo.anim.runtime.batch import BatchPlayer
from loligo.jobs import JobSystem
from loligo.jobs.scheduler import Scope


class AnimationPlayer:
    """Plays instances of ``clips`` (one cursor per instance over the clip's key stream, see
    :class:`BatchPlayer`). After :meth:`update`, ``rotations (bones, 4)`` x, y, z, w, ``translations`` and
    ``scales (bones, 3)`` hold every instance's local pose, instance ``i`` in rows
    ``bone_offsets[i] .. bone_offsets[i + 1]``. ``scope(name)`` gives the context manager each kernel job
    runs in (a profiler's scope).
    """

    def __init__(
        self, clips: list[CompressedClip], jobs: JobSystem, kernel_jobs: int = 10, scope: Scope = profiler.scope
    ) -> None:
        if kernel_jobs < 1:
            raise ValueError(f"kernel_jobs must be at least 1, got {kernel_jobs}")
        self.clips = list(clips)
        self.jobs = jobs
        self.kernel_jobs = kernel_jobs
        self.scope = scope
        self.batch = BatchPlayer(self.clips)

    def add(self, clip_index: int, time: float = 0.0, speed: float = 1.0, loop: bool = True) -> int:
        """Start playing clip ``clip_index`` at ``time`` seconds, ``speed`` times real time; returns the
        instance index."""
        return self.batch.add(clip_index, time=time, speed=speed, loop=loop)

    @property
    def num_instances(self) -> int:
        return self.batch.num_instances

    @property
    def bone_offsets(self) -> np.ndarray:
        return self.batch.bone_offsets

    @property
    def parents(self) -> np.ndarray:
        return self.batch.parents

    @property
    def rotations(self) -> np.ndarray:
        return self.batch.rotations

    @property
    def translations(self) -> np.ndarray:
        return self.batch.translations

    @property
    def scales(self) -> np.ndarray:
        return self.batch.scales

    def update(self, dt: float) -> None:
        """Advance every instance by ``dt`` seconds and evaluate its pose, in ``kernel_jobs``
        ``animation_player_kernel`` jobs over instance ranges (each a profiler scope)."""

        def run(start: int, stop: int) -> None:
            with self.scope("animation_player_kernel"):
                self.batch.advance(dt, start, stop)

        n = self.num_instances
        self.jobs.parallel_for(n, run, grain=max(1, -(-n // self.kernel_jobs)), name="animation_player_kernel")
