"""Display-list building: the sorted command stream cut into chunks, each translated by a job into a back-end
command buffer: its instance rows packed in drawing order, and draw ranges (consecutive draws of the same
mesh and material become one instanced draw).

Every chunk knows where its instances go (a prefix sum over the whole stream, computed first), so the chunks
write disjoint parts of one packed buffer; their op lists are joined in order, fusing a draw range cut by a
chunk boundary, so the parallel build equals the serial one exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from loligo import profiler
from loligo.jobs import JobSystem
from loligo.jobs.scheduler import Scope
from loligo.render.context import DRAW, INSTANCE_FLOATS, STATE, STATE_RECORD, RenderContext

OP = np.dtype(
    [("kind", "u1"), ("state", "<i4"), ("mesh", "<i2"), ("material", "<i2"), ("first", "<i4"), ("count", "<i4")]
)


@dataclass
class DisplayList:
    """What a back-end submits: ``ops`` (``OP``: a state change, or an instanced draw of instance rows
    ``first .. first + count`` of ``instances``), the ``states`` they name, and the frame's matrices, all
    ``(n, 3, 4)`` float32: ``bones`` (the scene graph's world matrices), ``skin`` (the skin palette) and
    ``shapes`` (the object matrices the instances name)."""

    ops: np.ndarray
    instances: np.ndarray
    states: np.ndarray
    bones: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 4), np.float32))
    skin: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 4), np.float32))
    shapes: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 4), np.float32))

    @property
    def draws(self) -> int:
        return int(np.count_nonzero(self.ops["kind"] == DRAW))


@njit(nogil=True, cache=True)
def pack_instances(
    source: np.ndarray,
    context: int,
    cmd_context: np.ndarray,
    cmd_first: np.ndarray,
    cmd_count: np.ndarray,
    offsets: np.ndarray,
    lo: int,
    hi: int,
    packed: np.ndarray,
) -> None:
    """Copy the instance rows of commands ``lo .. hi`` recorded by ``context`` from its ``source`` rows to
    ``packed`` at ``offsets``."""
    for c in range(lo, hi):
        if cmd_context[c] == context:
            first, out = cmd_first[c], offsets[c]
            for i in range(cmd_count[c]):
                for k in range(INSTANCE_FLOATS):  # scalar copies: a row slice per instance costs more
                    packed[out + i, k] = source[first + i, k]


@njit(nogil=True, cache=True)
def draw_ranges(
    kind: np.ndarray,
    state: np.ndarray,
    mesh: np.ndarray,
    material: np.ndarray,
    count: np.ndarray,
    offsets: np.ndarray,
    lo: int,
    hi: int,
    ops: np.ndarray,
) -> int:
    """Ops of commands ``lo .. hi`` into ``ops`` (at most ``hi - lo`` rows: kind, state, mesh, material, first,
    count as int64 columns); returns how many. Empty draws are dropped."""
    n = 0
    for c in range(lo, hi):
        if kind[c] == STATE:
            ops[n, 0], ops[n, 1], ops[n, 2], ops[n, 3], ops[n, 4], ops[n, 5] = STATE, state[c], -1, -1, 0, 0
            n += 1
        elif count[c] > 0:
            if n > 0 and ops[n - 1, 0] == DRAW and ops[n - 1, 2] == mesh[c] and ops[n - 1, 3] == material[c]:
                ops[n - 1, 5] += count[c]
            else:
                ops[n, 0], ops[n, 1], ops[n, 2], ops[n, 3] = DRAW, -1, mesh[c], material[c]
                ops[n, 4], ops[n, 5] = offsets[c], count[c]
                n += 1
    return n


def build_display_list(
    stream: np.ndarray,
    contexts: Sequence[RenderContext],
    jobs: JobSystem | None = None,
    chunks: int = 1,
    scope: Scope = profiler.scope,
) -> DisplayList:
    """The display list of a sorted command ``stream`` whose instance rows and states live in ``contexts``
    (indexed by each command's ``context``), built in ``chunks`` jobs of ``jobs`` (None: on this thread).
    Each chunk job runs inside ``scope("build_display_list")``."""
    n = len(stream)
    counts = np.where(stream["kind"] == DRAW, stream["count"], 0).astype(np.int64)
    offsets = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=offsets[1:])
    packed = np.empty((int(offsets[-1]), INSTANCE_FLOATS), np.float32)
    state_base = np.cumsum([0] + [c.num_states for c in contexts]).astype(np.int64)
    global_state = np.where(stream["kind"] == STATE, state_base[stream["context"]] + stream["state"], -1)
    columns = (stream["kind"], global_state, stream["mesh"], stream["material"], stream["count"], offsets)
    cmd_context, cmd_first, cmd_count = stream["context"], stream["first"], stream["count"]

    def build(lo: int, hi: int) -> np.ndarray:
        with scope("build_display_list"):
            for ctx in contexts:
                pack_instances(ctx.instances, ctx.index, cmd_context, cmd_first, cmd_count, offsets, lo, hi, packed)
            ops = np.empty((hi - lo, 6), np.int64)
            return ops[: draw_ranges(*columns, lo, hi, ops)]

    bounds = np.linspace(0, n, max(1, min(chunks, n)) + 1).astype(np.int64)
    spans = list(zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True))
    if jobs is None or len(spans) < 2:
        parts = [build(lo, hi) for lo, hi in spans]
    else:
        parts = jobs.wait(
            [jobs.submit(build, lo, hi, name=f"build_display_list[{i}]") for i, (lo, hi) in enumerate(spans)]
        )
    states = np.concatenate([c.states for c in contexts]) if contexts else np.zeros(0, STATE_RECORD)
    return DisplayList(_join(parts), packed, states)


def _join(parts: list[np.ndarray]) -> np.ndarray:
    """The chunks' ops in one ``OP`` array, a draw range cut by a chunk boundary fused again."""
    rows: list[np.ndarray] = []
    for part in parts:
        if not len(part):
            continue
        if rows and _fusable(rows[-1][-1], part[0]):
            last = rows[-1].copy()
            last[-1, 5] += part[0, 5]
            rows[-1] = last
            part = part[1:]
        if len(part):
            rows.append(part)
    table = np.concatenate(rows) if rows else np.zeros((0, 6), np.int64)
    ops = np.zeros(len(table), OP)
    for i, name in enumerate(OP.names):
        ops[name] = table[:, i]
    return ops


def _fusable(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(a[0] == DRAW and b[0] == DRAW and a[2] == b[2] and a[3] == b[3] and a[4] + a[5] == b[4])
