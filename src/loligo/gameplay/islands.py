"""Islands: the connected components of a frame's event graph (entities are nodes, an event joins its entities),
by union-find with union by size and path compression: O(events) per frame, touching only the entities that
occur in events (the per-entity arrays are reset entry by entry, never cleared whole).

Entities that do not join (global ones, commuting slots) are left out, as physics engines leave static bodies
out of islands; an event none of whose entities joins is an island of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@njit(nogil=True, cache=True)
def _find(parent: np.ndarray, x: int) -> int:
    root = x
    while parent[root] != root:
        root = parent[root]
    while parent[x] != root:  # path compression: later finds on this chain take one step
        parent[x], x = root, parent[x]
    return root


@njit(nogil=True, cache=True)
def _label(index: np.ndarray, joins: np.ndarray, parent: np.ndarray, size: np.ndarray, label: np.ndarray):
    """Island label of each event (dense, in order of each island's first event) and the entities that joined
    with their labels. ``parent``, ``size`` and ``label`` are -1 on entry for every entity and are left so."""
    events, slots = index.shape
    touched = np.empty(events * slots, dtype=np.int32)
    count = 0
    for e in range(events):
        first = -1
        for s in range(slots):
            if not joins[e, s]:
                continue
            x = index[e, s]
            if parent[x] < 0:
                parent[x] = x
                size[x] = 1
                touched[count] = x
                count += 1
            if first < 0:
                first = x
                continue
            a = _find(parent, first)
            b = _find(parent, x)
            if a != b:
                if size[a] < size[b]:
                    a, b = b, a
                parent[b] = a  # union by size keeps the trees shallow
                size[a] += size[b]
    event_label = np.empty(events, dtype=np.int32)
    islands = 0
    for e in range(events):
        root = -1
        for s in range(slots):
            if joins[e, s]:
                root = _find(parent, index[e, s])
                break
        if root < 0:
            event_label[e] = islands
            islands += 1
        else:
            if label[root] < 0:
                label[root] = islands
                islands += 1
            event_label[e] = label[root]
    entities = touched[:count].copy()
    entity_label = np.empty(count, dtype=np.int32)
    for i in range(count):
        entity_label[i] = label[_find(parent, entities[i])]
    for i in range(count):
        parent[entities[i]] = -1
        size[entities[i]] = -1
        label[entities[i]] = -1
    return event_label, islands, entities, entity_label


@njit(nogil=True, cache=True)
def _pack(sizes: np.ndarray, bins: int) -> np.ndarray:
    """Longest processing time first: islands (sorted largest first) each go to the least loaded bin."""
    load = np.zeros(bins, dtype=np.int64)
    out = np.empty(len(sizes), dtype=np.int32)
    for i in range(len(sizes)):
        best = 0
        for b in range(1, bins):
            if load[b] < load[best]:
                best = b
        out[i] = best
        load[best] += sizes[i]
    return out


@dataclass
class Islands:
    """A frame's islands, ranked largest first (ties: the one whose first event came first).

    ``event_rank (events,)`` is each event's island rank; ``sizes (islands,)`` the events per island by rank;
    ``entities`` the entities that joined islands and ``entity_rank`` the island of each."""

    event_rank: np.ndarray
    sizes: np.ndarray
    entities: np.ndarray
    entity_rank: np.ndarray

    @property
    def count(self) -> int:
        return len(self.sizes)

    @property
    def largest_share(self) -> float:
        """The largest island's share of the frame's events (0 with no event)."""
        return float(self.sizes[0] / self.sizes.sum()) if len(self.sizes) else 0.0

    def pack(self, bins: int) -> list[np.ndarray]:
        """The events of each of ``bins`` jobs, islands packed largest first onto the least loaded job; each
        job's events in frame order (so each island's events keep their emission order)."""
        if not len(self.event_rank):
            return [np.zeros(0, dtype=np.int64) for _ in range(bins)]
        job_of_rank = _pack(self.sizes.astype(np.int64), bins)
        job = job_of_rank[self.event_rank]
        order = np.argsort(job, kind="stable")
        bounds = np.searchsorted(job[order], np.arange(bins + 1))
        return [order[bounds[j] : bounds[j + 1]] for j in range(bins)]


class IslandBuilder:
    """Builds each frame's islands over entity slots ``0 .. capacity - 1``; keeps its work arrays between frames."""

    def __init__(self, capacity: int) -> None:
        self._parent = np.full(capacity, -1, dtype=np.int32)
        self._size = np.full(capacity, -1, dtype=np.int32)
        self._label = np.full(capacity, -1, dtype=np.int32)

    def build(self, index: np.ndarray, joins: np.ndarray) -> Islands:
        """``index (events, slots)`` entity slots (int32), ``joins (events, slots)`` whether each one joins."""
        label, count, entities, entity_label = _label(
            np.ascontiguousarray(index, dtype=np.int32), np.ascontiguousarray(joins, dtype=np.bool_),
            self._parent, self._size, self._label,
        )  # fmt: skip
        sizes_by_label = np.bincount(label, minlength=count)
        by_size = np.argsort(-sizes_by_label, kind="stable")
        rank_of_label = np.empty(count, dtype=np.int32)
        rank_of_label[by_size] = np.arange(count, dtype=np.int32)
        return Islands(rank_of_label[label], sizes_by_label[by_size], entities, rank_of_label[entity_label])
