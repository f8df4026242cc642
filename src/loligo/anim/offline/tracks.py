"""What the compressor works on: the sub-tracks of a clip sorted into default, constant and animated, and the
encoded form of every animated track that ``packing`` writes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from loligo.anim.clip import SUB_TRACKS, Clip, TrackKind
from loligo.anim.offline.quantize import grid_indices, smallest_three_encode, step_code
from loligo.anim.runtime.formats import grid_values, smallest_three_decode, step_from_code
from loligo.math.quat import make_continuous, quat_normalize

# A sub-track counts as constant when no sample moves a shell vertex more than this share of the error bound.
CONSTANT_SHARE = 0.05  # measured best of 0.01-0.2 on the shared clips
MAX_CONSTANT_BITS = 30
EXACT_LEVER_LEVELS = 64


@dataclass
class EncodedTrack:
    """One animated track ready to pack. ``encoding`` is ``GRID`` or ``BITSQUID`` (runtime.layout).

    GRID: ``step_code``, grid indices ``fields (S, C)``, and for rotations ``drop_w`` and ``reference_fields (4,)``
    (smallest three). BITSQUID: key ``times (n,)`` (samples) and ``fields (n, 4)`` in the post's formats.
    """

    bone: int
    sub_track: int
    encoding: int
    fields: np.ndarray
    times: np.ndarray | None = None
    step_code: int = 0
    drop_w: bool = False
    reference_fields: np.ndarray | None = None


def sub_track_name(clip: Clip, bone: int, sub_track: int) -> str:
    return f"bone {clip.skeleton.names[bone]!r} {SUB_TRACKS[sub_track]}"


def classify(clip: Clip, threshold: float, extent: float) -> np.ndarray:
    """Kinds ``(B, 3)`` of every sub-track, with tolerances a small share of ``threshold`` (metres) over a
    lever of ``extent`` metres (the skeleton's size)."""
    tol = CONSTANT_SHARE * threshold
    return clip.classify_tracks(rotation_tol=tol / extent, translation_tol=tol, scale_tol=tol / extent).kinds


@dataclass
class Constants:
    """The constant sub-tracks, quantized finely enough to take only ``CONSTANT_SHARE`` of the error bound.

    Rotations: smallest three with ``rotation_bits`` per component; translations and scales: grid indices of
    steps ``step_from_code(translation_code)`` / ``(scale_code)``. ``fields[(bone, sub_track)]`` are the stored
    integers, ``values[(bone, sub_track)]`` what the decoder makes of them.
    """

    rotation_bits: int
    translation_code: int
    scale_code: int
    fields: dict[tuple[int, int], np.ndarray]
    values: dict[tuple[int, int], np.ndarray]


def levers(parents: np.ndarray, positions: np.ndarray, shell: np.ndarray, compensated: np.ndarray) -> tuple[
        np.ndarray, np.ndarray]:  # fmt: skip
    """Per bone, how far (metres) a rotation error of one radian and a scale error of one move a shell vertex.

    ``positions (S, B, 3)`` are the raw object-space bone positions; a ``compensated`` bone is fitted closed loop,
    so a rotation error above it moves it (and its subtree) only by its own offset.

    Exact over the descendants up to EXACT_LEVER_LEVELS below a bone (every real skeleton); deeper ones are
    bounded through the bone on that level (distance to it plus its own lever, by the triangle inequality), so
    the cost stays linear in the number of bones however deep the hierarchy.
    """
    n = parents.shape[0]
    first_child = np.full(n, -1, dtype=np.int64)
    next_sibling = np.full(n, -1, dtype=np.int64)
    for c in range(n - 1, -1, -1):  # siblings linked in index order
        p = parents[c]
        if p >= 0:
            next_sibling[c] = first_child[p]
            first_child[p] = c
    rot_lever = np.array(shell, dtype=np.float64)
    scale_lever = rot_lever.copy()
    _levers(first_child, next_sibling, np.ascontiguousarray(positions, dtype=np.float64), rot_lever.copy(),
            np.asarray(compensated, dtype=np.bool_), EXACT_LEVER_LEVELS, rot_lever, scale_lever)  # fmt: skip
    return rot_lever, scale_lever


@njit(nogil=True, cache=True)
def _levers(first_child, next_sibling, positions, shell, compensated, levels, rot_lever, scale_lever):
    n = shell.shape[0]
    stack = np.empty((n, 3), dtype=np.int64)  # (bone, level below b, 1 when beyond a compensated bone)
    for b in range(n - 1, -1, -1):  # children come after their parents: their levers are known first
        top = 0
        c = first_child[b]
        while c >= 0:
            stack[top] = (c, 1, 0)
            top += 1
            c = next_sibling[c]
        while top > 0:
            top -= 1
            d, level, closed = stack[top, 0], stack[top, 1], stack[top, 2]
            dist = 0.0
            for s in range(positions.shape[0]):
                dx = positions[s, d, 0] - positions[s, b, 0]
                dy = positions[s, d, 1] - positions[s, b, 1]
                dz = positions[s, d, 2] - positions[s, b, 2]
                dist = max(dist, np.sqrt(dx * dx + dy * dy + dz * dz))
            if level > levels:
                scale_lever[b] = max(scale_lever[b], dist + scale_lever[d])
                if not closed:
                    rot_lever[b] = max(rot_lever[b], dist if compensated[d] else dist + rot_lever[d])
                continue
            scale_lever[b] = max(scale_lever[b], dist + shell[d])
            if not closed:
                rot_lever[b] = max(rot_lever[b], dist if compensated[d] else dist + shell[d])
            c = first_child[d]
            while c >= 0:
                stack[top] = (c, level + 1, 1 if closed or compensated[d] else 0)
                top += 1
                c = next_sibling[c]


def encode_constants(
    clip: Clip, kinds: np.ndarray, threshold: float, rot_lever: np.ndarray, scale_lever: np.ndarray
) -> Constants:
    """Quantize every constant sub-track (its first sample) within ``CONSTANT_SHARE * threshold`` metres."""
    budget = CONSTANT_SHARE * threshold
    const = kinds == TrackKind.CONSTANT
    # Smallest three: a component error e turns the rotation by at most about 4 e radians.
    lever = max([float(rot_lever[b]) for b in np.flatnonzero(const[:, 0])], default=1.0)
    eps = budget / (4.0 * lever)
    rotation_bits = int(min(MAX_CONSTANT_BITS, np.ceil(np.log2(np.sqrt(2.0) / (2.0 * eps) + 1.0))))
    # A grid component error of step/2 moves a vertex by at most sqrt(3)/2 step times the lever.
    translation_code = step_code(2.0 * budget / np.sqrt(3.0))
    scale_lever_max = max([float(scale_lever[b]) for b in np.flatnonzero(const[:, 2])], default=1.0)
    scale_code = step_code(2.0 * budget / (np.sqrt(3.0) * scale_lever_max))
    fields, values = {}, {}
    for b, s in np.argwhere(const):
        key = (int(b), int(s))
        v = (clip.rotations, clip.translations, clip.scales)[s][0, b]
        if s == 0:
            f = smallest_three_encode(quat_normalize(v)[None], rotation_bits)
            values[key] = smallest_three_decode(f, rotation_bits)[0]
        else:
            step = float(step_from_code(translation_code if s == 1 else scale_code))
            f = grid_indices(v[None], step)
            values[key] = grid_values(f, step)[0]
        fields[key] = f[0]
    return Constants(rotation_bits, translation_code, scale_code, fields, values)


def continuous_rotations(clip: Clip) -> np.ndarray:
    """The clip's rotations normalised, consecutive samples in one hemisphere, ``(S, B, 4)``."""
    return make_continuous(quat_normalize(clip.rotations), axis=0)
