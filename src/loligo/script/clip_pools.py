"""Units that switch clips: pools of animation instances, one pool per clip, over the engine's player.

The runtime's :class:`~loligo.engine.AnimationPlayer` plays each instance on one clip for its whole life, and
building it costs about 0.1 ms per instance. A unit therefore borrows an instance from the pool of its clip and
gives it back when it switches clip (or dies): a switch is a seek of a free instance, not a rebuild. The player
and the scene graph are rebuilt only when a pool is full (it grows by half, so rarely), keeping every instance's
time and speed. Pool ``c`` holds instances ``start[c] .. start[c] + capacity[c] - 1`` of the player; a free
instance stands still (speed 0) and is placed at scale zero.
"""

from __future__ import annotations

import numpy as np

from loligo.anim.runtime import CompressedClip
from loligo.engine import AnimationPlayer, SceneGraph
from loligo.engine.scene_graph import placement_matrices
from loligo.jobs import JobSystem
from loligo.jobs.scheduler import Scope


class ClipPools:
    """Instances of ``clips`` lent to units; ``frame`` advances them and computes their world matrices."""

    def __init__(self, clips: list[CompressedClip], jobs: JobSystem, kernel_jobs: int, scope: Scope) -> None:
        self.clips = clips
        self.jobs, self.kernel_jobs, self.scope = jobs, kernel_jobs, scope
        n = len(clips)
        self.capacity = [0] * n
        self._free: list[list[int]] = [[] for _ in range(n)]  # free local indices, reused last-freed-first
        self._owner: list[dict[int, int]] = [{} for _ in range(n)]  # local index -> unit slot
        # Each instance's time and speed while the player is not built for it (a pool grew).
        self._staged: list[dict[int, tuple[float, float]]] = [{} for _ in range(n)]
        self._start = [0] * (n + 1)
        self.player: AnimationPlayer | None = None
        self.graph: SceneGraph | None = None
        self._owner_rows = np.zeros(0, np.int64)  # per instance: its unit slot or -1

    @property
    def built(self) -> bool:
        return self.player is not None

    def instance(self, clip: int, local: int) -> int:
        return self._start[clip] + local

    def acquire(self, clip: int, slot: int, time: float, speed: float) -> int:
        """Lend unit ``slot`` an instance of ``clip`` placed at ``time`` seconds; returns its local index."""
        if not self._free[clip]:
            self._grow(clip)
        local = self._free[clip].pop()
        self._owner[clip][local] = slot
        if self.built:
            i = self.instance(clip, local)
            self.player.batch.seek(i, time)
            self.player.batch.speeds[i] = speed
            self._owner_rows[i] = slot
        else:
            self._staged[clip][local] = (time, speed)
        return local

    def release(self, clip: int, local: int) -> None:
        del self._owner[clip][local]
        self._free[clip].append(local)
        if self.built:
            i = self.instance(clip, local)
            self.player.batch.speeds[i] = 0.0
            self._owner_rows[i] = -1
        else:
            self._staged[clip][local] = (self.time(clip, local), 0.0)

    def time(self, clip: int, local: int) -> float:
        if local in self._staged[clip]:
            return self._staged[clip][local][0]
        return float(self.player.batch.times[self.instance(clip, local)])

    def speed(self, clip: int, local: int) -> float:
        if local in self._staged[clip]:
            return self._staged[clip][local][1]
        return float(self.player.batch.speeds[self.instance(clip, local)])

    def set_speed(self, clip: int, local: int, speed: float) -> None:
        if local in self._staged[clip]:
            self._staged[clip][local] = (self._staged[clip][local][0], speed)
        else:
            self.player.batch.speeds[self.instance(clip, local)] = speed

    def bone_rows(self, clip: int, local: int) -> tuple[int, int] | None:
        """The unit's rows in the scene graph's world matrices, None before the frame that builds them."""
        if local in self._staged[clip] or self.graph is None:
            return None
        offsets = self.player.bone_offsets
        i = self.instance(clip, local)
        return int(offsets[i]), int(offsets[i + 1])

    def _grow(self, clip: int) -> None:
        """Make room in ``clip``'s pool: stage every built instance's time and speed for the next build."""
        if self.built:
            for c in range(len(self.clips)):
                for local in range(self.capacity[c]):
                    if local not in self._staged[c]:
                        i = self.instance(c, local)
                        self._staged[c][local] = (float(self.player.batch.times[i]), float(self.player.batch.speeds[i]))
        self.player = self.graph = None
        old = self.capacity[clip]
        self.capacity[clip] = old + max(16, old // 2)
        for local in range(self.capacity[clip] - 1, old - 1, -1):
            self._free[clip].append(local)
            self._staged[clip][local] = (0.0, 0.0)

    def _build(self) -> None:
        player = AnimationPlayer(self.clips, self.jobs, self.kernel_jobs, self.scope)
        owners = []
        for c, cap in enumerate(self.capacity):
            self._start[c + 1] = self._start[c] + cap
            for local in range(cap):
                t, s = self._staged[c][local]
                player.add(c, time=t, speed=s, loop=True)
                owners.append(self._owner[c].get(local, -1))
            self._staged[c].clear()
        self._owner_rows = np.array(owners, np.int64)
        placements = np.zeros((len(owners), 3, 4), np.float32)
        self.player = player
        self.graph = SceneGraph(
            player.parents, player.bone_offsets, placements, self.jobs, self.kernel_jobs, self.scope
        )

    def frame(self, dt: float, positions: np.ndarray, headings: np.ndarray, systems: tuple[str, str]) -> None:
        """Advance every instance by ``dt`` and compute world matrices under each unit's placement
        (``positions (slots, 3)``, ``headings (slots,)``); ``systems`` name the two profiler scopes."""
        if not self.built:
            if not sum(self.capacity):
                return
            self._build()
        rows = self._owner_rows
        bound = rows >= 0
        placements = self.graph.placements
        placements[:] = 0.0
        placements[bound] = placement_matrices(positions[rows[bound]], headings[rows[bound]])
        with self.scope(systems[0]):
            self.player.update(dt)
        with self.scope(systems[1]):
            self.graph.update(self.player.rotations, self.player.translations, self.player.scales)
