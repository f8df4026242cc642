"""Merge-n-sort: the frame's render contexts become one command stream in key order.

Each context is sorted on its own (stably, in parallel jobs), then the sorted runs are merged pairwise,
neighbours first, by a Numba kernel; a tie takes the left run first. So equal keys keep the order of their
contexts and, within a context, their submission order: the result is exactly a stable sort of the
concatenated contexts (tests check this against ``np.argsort(kind="stable")``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from loligo.jobs import JobSystem
from loligo.render.context import COMMAND, RenderContext


@njit(nogil=True, cache=True)
def merge_runs(keys: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """The stable order of ``keys (n,)`` uint64 made of sorted runs ``bounds[i] .. bounds[i + 1]``: a
    permutation ``(n,)`` int64 such that ``keys[perm]`` is sorted and ties keep their index order."""
    n = len(keys)
    order = np.arange(n)
    scratch = np.empty(n, np.int64)
    runs = bounds.copy()
    while len(runs) > 2:
        merged = np.empty((len(runs) + 1) // 2 + 1, np.int64)
        m = 0
        for r in range(0, len(runs) - 1, 2):
            lo = runs[r]
            if r + 2 >= len(runs):  # an odd run out: copied as it is
                hi = runs[r + 1]
                scratch[lo:hi] = order[lo:hi]
            else:
                mid, hi = runs[r + 1], runs[r + 2]
                i, j, k = lo, mid, lo
                while i < mid and j < hi:
                    if keys[order[j]] < keys[order[i]]:
                        scratch[k] = order[j]
                        j += 1
                    else:
                        scratch[k] = order[i]
                        i += 1
                    k += 1
                scratch[k : k + mid - i] = order[i:mid]
                k += mid - i
                scratch[k : k + hi - j] = order[j:hi]
            merged[m] = lo
            m += 1
        merged[m] = runs[-1]
        runs = merged[: m + 1]
        order, scratch = scratch, order
    return order


def sort_context(context: RenderContext) -> np.ndarray:
    """A context's commands in stable key order (a new array)."""
    commands = context.commands
    return commands[np.argsort(commands["key"], kind="stable")]


def merge_sort(contexts: Sequence[RenderContext], jobs: JobSystem | None = None) -> np.ndarray:
    """One ``COMMAND`` array of every context's commands, in stable key order (contexts in the given order);
    the contexts are sorted in parallel jobs of ``jobs`` (None: on this thread)."""
    if jobs is None or len(contexts) < 2:
        runs = [sort_context(c) for c in contexts]
    else:
        runs = jobs.wait([jobs.submit(sort_context, c, name=f"sort_context[{c.index}]") for c in contexts])
    if not runs:
        return np.zeros(0, COMMAND)
    stream = np.concatenate(runs)
    bounds = np.cumsum([0] + [len(r) for r in runs]).astype(np.int64)
    return stream[merge_runs(stream["key"], bounds)]
