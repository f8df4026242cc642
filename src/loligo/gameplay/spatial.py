"""A uniform-grid spatial hash over the crowd: which characters bump, which items they reach, and the nearest
item each one can see (what the steering scripts head for)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(nogil=True, cache=True)
def _cells(points: np.ndarray, origin: float, cell: float, side: int) -> np.ndarray:
    out = np.empty(len(points), dtype=np.int64)
    for i in range(len(points)):
        cx = min(max(int((points[i, 0] - origin) / cell), 0), side - 1)
        cy = min(max(int((points[i, 1] - origin) / cell), 0), side - 1)
        out[i] = cy * side + cx
    return out


@njit(nogil=True, cache=True)
def _starts(keys_sorted: np.ndarray, cells: int) -> np.ndarray:
    starts = np.zeros(cells + 1, dtype=np.int64)
    for k in keys_sorted:
        starts[k + 1] += 1
    for c in range(cells):
        starts[c + 1] += starts[c]
    return starts


@njit(nogil=True, cache=True)
def query(chars: np.ndarray, items: np.ndarray, item_active: np.ndarray, half: float, cell: float,
          bump: float, reach: float):  # fmt: skip
    """Pairs of characters closer than ``bump`` (i < j, with the unit normal from i to j), (character, item)
    pairs closer than ``reach`` for active items, and per character the unit direction to the nearest active
    item in its 3 x 3 cells ((0, 0) if none). All in character order, then neighbour order: deterministic."""
    side = max(1, int(np.ceil(2.0 * half / cell)))
    ckeys = _cells(chars, -half, cell, side)
    corder = np.argsort(ckeys, kind="mergesort")
    cstart = _starts(ckeys[corder], side * side)
    ikeys = _cells(items, -half, cell, side)
    iorder = np.argsort(ikeys, kind="mergesort")
    istart = _starts(ikeys[iorder], side * side)
    bumps = np.empty((16 * len(chars) + 16, 2), dtype=np.int64)
    normals = np.empty((len(bumps), 2), dtype=np.float64)
    picks = np.empty((4 * len(chars) + 4, 2), dtype=np.int64)
    target = np.zeros((len(chars), 2), dtype=np.float64)
    nb = 0
    np_ = 0
    for i in range(len(chars)):
        key = ckeys[i]
        cx, cy = key % side, key // side
        best = np.inf
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                x, y = cx + dx, cy + dy
                if x < 0 or y < 0 or x >= side or y >= side:
                    continue
                c = y * side + x
                for s in range(cstart[c], cstart[c + 1]):
                    j = corder[s]
                    if j <= i or nb == len(bumps):
                        continue
                    ox, oy = chars[j, 0] - chars[i, 0], chars[j, 1] - chars[i, 1]
                    d = np.sqrt(ox * ox + oy * oy)
                    if 0.0 < d < bump:
                        bumps[nb, 0], bumps[nb, 1] = i, j
                        normals[nb, 0], normals[nb, 1] = ox / d, oy / d
                        nb += 1
                for s in range(istart[c], istart[c + 1]):
                    j = iorder[s]
                    if item_active[j] <= 0.0:
                        continue
                    ox, oy = items[j, 0] - chars[i, 0], items[j, 1] - chars[i, 1]
                    d = np.sqrt(ox * ox + oy * oy)
                    if d < reach and np_ < len(picks):
                        picks[np_, 0], picks[np_, 1] = i, j
                        np_ += 1
                    if 0.0 < d < best:
                        best = d
                        target[i, 0], target[i, 1] = ox / d, oy / d
    return bumps[:nb], normals[:nb], picks[:np_], target
