"""The scene graph: local poses of every unit's bones -> world matrices, parents first, in parallel jobs.

Each unit (a character) is a node hierarchy stored as a contiguous run of global bone rows
(``unit_offsets[u] .. unit_offsets[u + 1]``), parents first; a unit's roots hang under its placement in the
world. World matrices are affine 3x4 float32 rows ``[R S | t]`` (the bottom row ``0 0 0 1`` is implied).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from loligo import profiler
from loligo.errors import LoligoError
from loligo.jobs import JobSystem
from loligo.jobs.scheduler import Scope
from loligo.math.kernels import rotation_scale

INLINES = ("loligo.math.kernels",)  # modules compiled into this module's cached Numba code
INLINES_DIGEST = "02c8c876fe320cae"  # loligo.numba_options.sources_digest(INLINES): a test asks for the new value


@njit(nogil=True, cache=True, fastmath=True)
def scene_graph_kernel(
    parents: np.ndarray,
    unit_offsets: np.ndarray,
    placements: np.ndarray,
    rotations: np.ndarray,
    translations: np.ndarray,
    scales: np.ndarray,
    world: np.ndarray,
    start: int,
    stop: int,
) -> None:
    """World matrices ``world (bones, 3, 4)`` of the bones of units ``start .. stop``.

    ``parents (bones,)`` global rows (-1: root of its unit), ``unit_offsets (units + 1,)``, ``placements
    (units, 3, 4)``; local ``rotations (bones, 4)`` unit quaternions x, y, z, w, ``translations`` and
    ``scales (bones, 3)``, all float32. Float32 arithmetic throughout: twice as fast as float64 here, and
    within a few float32 steps of forward kinematics in float64 (tests).
    """
    one, two = np.float32(1.0), np.float32(2.0)  # float64 literals would promote every product
    for u in range(start, stop):
        for b in range(unit_offsets[u], unit_offsets[u + 1]):
            x, y, z, w = rotations[b, 0], rotations[b, 1], rotations[b, 2], rotations[b, 3]
            sx, sy, sz = scales[b, 0], scales[b, 1], scales[b, 2]
            # Local [R S | t], column j of R scaled by s_j.
            l00, l01, l02, l10, l11, l12, l20, l21, l22 = rotation_scale(x, y, z, w, sx, sy, sz, one, two)
            tx, ty, tz = translations[b, 0], translations[b, 1], translations[b, 2]
            p = parents[b]
            # Scalar reads: a row view per bone costs more than the arithmetic.
            for r in range(3):
                if p < 0:
                    a0, a1, a2, a3 = placements[u, r, 0], placements[u, r, 1], placements[u, r, 2], placements[u, r, 3]
                else:
                    a0, a1, a2, a3 = world[p, r, 0], world[p, r, 1], world[p, r, 2], world[p, r, 3]
                world[b, r, 0] = a0 * l00 + a1 * l10 + a2 * l20
                world[b, r, 1] = a0 * l01 + a1 * l11 + a2 * l21
                world[b, r, 2] = a0 * l02 + a1 * l12 + a2 * l22
                world[b, r, 3] = a0 * tx + a1 * ty + a2 * tz + a3


def placement_matrices(positions: np.ndarray, headings: np.ndarray) -> np.ndarray:
    """Placements ``(units, 3, 4)`` float32: a turn of ``headings (units,)`` radians about +Y (the clips' up
    axis), then a move to ``positions (units, 3)`` metres."""
    c, s = np.cos(headings), np.sin(headings)
    m = np.zeros((len(headings), 3, 4), dtype=np.float32)
    m[:, 0, 0], m[:, 0, 2], m[:, 1, 1], m[:, 2, 0], m[:, 2, 2] = c, s, 1.0, -s, c
    m[:, :, 3] = positions
    return m


def to_4x4(world: np.ndarray) -> np.ndarray:
    """4x4 matrices ``(..., 4, 4)`` of affine 3x4 ones ``(..., 3, 4)``."""
    out = np.zeros(world.shape[:-2] + (4, 4), dtype=world.dtype)
    out[..., :3, :] = world
    out[..., 3, 3] = 1.0
    return out


class SceneGraph:
    """World matrices of every unit's bones.

    ``parents (bones,)`` int32 global rows, parents first within each unit, -1 for a unit's roots;
    ``unit_offsets (units + 1,)`` int64 bone rows of each unit; ``placements (units, 3, 4)`` each unit's
    transform in the world. ``world (bones, 3, 4)`` float32 holds the result of the last :meth:`update`.
    Each of the ``kernel_jobs`` jobs of an update runs inside ``scope("scene_graph_kernel")`` (a profiler's scope).
    """

    def __init__(
        self,
        parents: np.ndarray,
        unit_offsets: np.ndarray,
        placements: np.ndarray,
        jobs: JobSystem,
        kernel_jobs: int = 10,
        scope: Scope = profiler.scope,
    ) -> None:
        self.parents = np.ascontiguousarray(parents, dtype=np.int32)
        self.unit_offsets = np.ascontiguousarray(unit_offsets, dtype=np.int64)
        self.placements = np.ascontiguousarray(placements, dtype=np.float32)
        self.jobs = jobs
        if kernel_jobs < 1:
            raise ValueError(f"kernel_jobs must be at least 1, got {kernel_jobs}")
        self.kernel_jobs = kernel_jobs
        self.scope = scope
        self.validate()
        self.world = np.zeros((len(self.parents), 3, 4), dtype=np.float32)

    @property
    def num_units(self) -> int:
        return len(self.unit_offsets) - 1

    def validate(self) -> None:
        """Raise :class:`LoligoError` unless every unit's bones are its own rows, parents first."""
        units, bones = self.num_units, len(self.parents)
        if units < 0 or self.unit_offsets[0] != 0 or self.unit_offsets[-1] != bones:
            raise LoligoError(f"unit offsets must run from 0 to the bone count {bones}")
        if np.any(np.diff(self.unit_offsets) < 0):
            raise LoligoError("unit offsets must not decrease")
        if self.placements.shape != (units, 3, 4):
            raise LoligoError(f"placements have shape {self.placements.shape}, expected ({units}, 3, 4)")
        unit_of = np.repeat(np.arange(units), np.diff(self.unit_offsets))
        rows = np.arange(bones)
        inside = (self.parents >= self.unit_offsets[unit_of]) & (self.parents < rows)
        bad = np.flatnonzero(~(inside | (self.parents == -1)))
        if bad.size:
            b = int(bad[0])
            raise LoligoError(
                f"bone row {b} has parent {self.parents[b]}: a parent must be an earlier row of the same unit or -1"
            )

    def update(self, rotations: np.ndarray, translations: np.ndarray, scales: np.ndarray) -> None:
        """Compute :attr:`world` from float32 local poses ``(bones, 4)``, ``(bones, 3)``, ``(bones, 3)`` in
        ``kernel_jobs`` ``scene_graph_kernel`` jobs over unit ranges."""
        bones = len(self.parents)
        for arr, width in ((rotations, 4), (translations, 3), (scales, 3)):
            if arr.shape != (bones, width) or arr.dtype != np.float32:
                raise LoligoError(f"local pose array is {arr.dtype} {arr.shape}, expected float32 ({bones}, {width})")

        def run(start: int, stop: int) -> None:
            with self.scope("scene_graph_kernel"):
                scene_graph_kernel(
                    self.parents, self.unit_offsets, self.placements, rotations, translations, scales,
                    self.world, start, stop,
                )  # fmt: skip

        units = self.num_units
        grain = max(1, -(-units // self.kernel_jobs))
        self.jobs.parallel_for(units, run, grain=grain, name="scene_graph_kernel")
