"""The animation player: every playing instance's local pose, advanced each frame in parallel kernel jobs."""

from __future__ import annotations

from loligo import profiler
from loligo.anim.runtime import CompressedClip
from loligo.anim.runtime.batch import BatchPlayer
from loligo.jobs import JobSystem
from loligo.jobs.scheduler import Scope


class AnimationPlayer(BatchPlayer):
    """A :class:`BatchPlayer` of ``clips`` that the engine advances each frame on its job system. After
    :meth:`update`, ``rotations (bones, 4)`` x, y, z, w, ``translations`` and ``scales (bones, 3)`` hold every
    instance's local pose, instance ``i`` in rows ``bone_offsets[i] .. bone_offsets[i + 1]``. ``scope(name)``
    gives the context manager each kernel job runs in (a profiler's scope).
    """

    def __init__(
        self, clips: list[CompressedClip], jobs: JobSystem, kernel_jobs: int = 10, scope: Scope = profiler.scope
    ) -> None:
        if kernel_jobs < 1:
            raise ValueError(f"kernel_jobs must be at least 1, got {kernel_jobs}")
        super().__init__(clips)
        self.jobs = jobs
        self.kernel_jobs = kernel_jobs
        self.scope = scope

    @property
    def batch(self) -> BatchPlayer:
        """The player itself (an ``AnimationPlayer`` is a :class:`BatchPlayer`; kept for code that reads
        ``player.batch``)."""
        return self

    def update(self, dt: float) -> None:
        """Advance every instance by ``dt`` seconds and evaluate its pose, in ``kernel_jobs``
        ``animation_player_kernel`` jobs over instance ranges (each a profiler scope)."""

        def run(start: int, stop: int) -> None:
            with self.scope("animation_player_kernel"):
                self.advance(dt, start, stop)

        n = self.num_instances
        self.jobs.parallel_for(n, run, grain=max(1, -(-n // self.kernel_jobs)), name="animation_player_kernel")
