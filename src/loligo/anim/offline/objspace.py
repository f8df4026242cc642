"""Fast object-space error of the metric (3 vertices at the shell distance per bone, full affine hierarchy),
for the compressor's search loop. ``loligo.anim.error.measure_error`` is the independent check."""

from __future__ import annotations

import numpy as np
from numba import njit

from loligo.math.kernels import rotation_scale

INLINES = ("loligo.math.kernels",)  # modules compiled into this module's cached Numba code
INLINES_DIGEST = "02c8c876fe320cae"  # loligo.numba_options.sources_digest(INLINES): a test asks for the new value


@njit(nogil=True, cache=True)
def _world_affine(rot, tr, sc, parents, s, world, needed):
    """Object-space 3x4 affine matrices at sample ``s`` of the ``needed (B,)`` bones (with their ancestors)
    into ``world (B, 3, 4)``."""
    local = np.empty((3, 4))
    for b in range(rot.shape[1]):
        if not needed[b]:
            continue
        x, y, z, w = rot[s, b, 0], rot[s, b, 1], rot[s, b, 2], rot[s, b, 3]
        m = rotation_scale(x, y, z, w, sc[s, b, 0], sc[s, b, 1], sc[s, b, 2], 1.0, 2.0)
        for k in range(9):
            local[k // 3, k % 3] = m[k]
        for r in range(3):
            local[r, 3] = tr[s, b, r]
        p = parents[b]
        if p < 0:
            world[b] = local
        else:
            for r in range(3):
                for c in range(4):
                    v = world[p, r, 0] * local[0, c] + world[p, r, 1] * local[1, c] + world[p, r, 2] * local[2, c]
                    world[b, r, c] = v + (world[p, r, 3] if c == 3 else 0.0)


@njit(nogil=True, cache=True)
def shell_vertices(
    rot: np.ndarray, tr: np.ndarray, sc: np.ndarray, parents: np.ndarray, shell: np.ndarray
) -> np.ndarray:
    """Object-space positions ``(S, B, 4, 3)`` of every bone's origin and its 3 shell vertices (local x, y, z)."""
    n_s, n_b = rot.shape[0], rot.shape[1]
    out = np.empty((n_s, n_b, 4, 3))
    world = np.empty((n_b, 3, 4))
    needed = np.ones(n_b, dtype=np.bool_)
    for s in range(n_s):
        _world_affine(rot, tr, sc, parents, s, world, needed)
        for b in range(n_b):
            for r in range(3):
                out[s, b, 0, r] = world[b, r, 3]
                for k in range(3):
                    out[s, b, k + 1, r] = world[b, r, 3] + shell[b] * world[b, r, k]
    return out


@njit(nogil=True, cache=True)
def max_vertex_error(rot, tr, sc, parents, shell, reference, bound, limit, check):
    """Largest vertex error of the ``check (B,)`` bones of a local pose against ``reference`` vertices
    (``shell_vertices``) as a share of each bone's ``bound (B,)`` (metres); stops early, returning a value above
    ``limit``, once one is over it."""
    n_s, n_b = rot.shape[0], rot.shape[1]
    world = np.empty((n_b, 3, 4))
    needed = check.copy()
    for b in range(n_b - 1, -1, -1):
        if needed[b] and parents[b] >= 0:
            needed[parents[b]] = True
    worst = 0.0
    for s in range(n_s):
        _world_affine(rot, tr, sc, parents, s, world, needed)
        for b in range(n_b):
            if not check[b]:
                continue
            for k in range(3):
                d2 = 0.0
                for r in range(3):
                    d = world[b, r, 3] + shell[b] * world[b, r, k] - reference[s, b, k + 1, r]
                    d2 += d * d
                share = np.sqrt(d2) / bound[b]
                if share > worst:
                    worst = share
                    if worst > limit:
                        return worst
    return worst


def vertex_errors(reference: np.ndarray, candidate: np.ndarray) -> np.ndarray:
    """Error ``(S, B)`` in metres: the largest distance between matching shell vertices."""
    d = reference[:, :, 1:] - candidate[:, :, 1:]
    return np.sqrt(np.einsum("sbkr,sbkr->sbk", d, d)).max(axis=-1)
