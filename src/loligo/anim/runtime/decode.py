"""From decoded key fields to poses: dequantization, Hermite evaluation and assembly of the local pose."""

from __future__ import annotations

import numpy as np

from loligo.anim.runtime.formats import (
    BITSQUID_QUAT_BITS,
    bitsquid_vector_decode,
    finish_rotations,
    grid_values,
    restore_w,
    smallest_three_decode,
)
from loligo.anim.runtime.hermite import eval_curve, eval_segment, segment_of
from loligo.anim.runtime.layout import BITSQUID, TrackLayout


def key_values(layout: TrackLayout, j: int, fields: np.ndarray) -> np.ndarray:
    """Curve point values of track ``j`` from its quantized ``fields (n, 4)``: ``(n, 4)`` for rotations (not yet
    normalised, before the reference), ``(n, 3)`` for translations (metres) and scales."""
    rotation = layout.sub_track[j] == 0
    if layout.encoding[j] != BITSQUID:
        v = grid_values(fields[:, : layout.n_fields[j]], layout.step[j])
        return restore_w(v) if rotation and layout.drop_w[j] else v
    if rotation:
        return smallest_three_decode(fields, BITSQUID_QUAT_BITS)
    return bitsquid_vector_decode(fields)


def finish_track(layout: TrackLayout, j: int, values: np.ndarray) -> np.ndarray:
    """Sampled curve values of track ``j`` as the sub-track's values (rotations normalised and referenced)."""
    return finish_rotations(values, layout.reference[j]) if layout.sub_track[j] == 0 else values


def rest_pose(layout: TrackLayout, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``m`` poses ``(m, B, 4|3|3)`` with the default and constant sub-tracks filled in."""
    b = layout.parents.shape[0]
    rot = np.zeros((m, b, 4))
    rot[..., 3] = 1.0
    out = (rot, np.zeros((m, b, 3)), np.ones((m, b, 3)))
    for (bone, s), value in layout.constants.items():
        out[s][:, bone] = value
    return out


def evaluate(
    layout: TrackLayout, key_time: np.ndarray, key_fields: np.ndarray, xs: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local poses at ``xs (m,)`` (in samples) from every key of every track: ``(m, B, 4)``, ``(m, B, 3)`` x 2."""
    pose = rest_pose(layout, xs.shape[0])
    off = layout.key_offset
    for j in range(layout.num_tracks):
        keys = slice(off[j], off[j + 1])
        values = key_values(layout, j, key_fields[keys])
        out = np.empty((xs.shape[0], values.shape[1]))
        eval_curve(key_time[keys], values, xs, layout.sub_track[j] == 0, out)
        pose[layout.sub_track[j]][:, layout.bone[j]] = finish_track(layout, j, out)
    return pose


def evaluate_window(
    layout: TrackLayout, key_time: np.ndarray, key_fields: np.ndarray, first_key: np.ndarray, next_key: np.ndarray,
    x: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The local pose at ``x`` (samples) reading, for each track, only its keys ``first_key .. next_key-1``."""
    pose = rest_pose(layout, 1)
    off = layout.key_offset
    for j in range(layout.num_tracks):
        keys = slice(off[j], off[j + 1])
        times = key_time[keys]
        lo, hi = int(first_key[j]), int(next_key[j])
        values = np.zeros((int(layout.n_keys[j]), 4 if layout.sub_track[j] == 0 else 3))
        values[lo:hi] = key_values(layout, j, key_fields[keys][lo:hi])
        xc = min(max(x, 0.0), float(layout.num_samples - 1))
        i = segment_of(times, lo, hi, xc)
        out = np.empty(values.shape[1])
        eval_segment(times, values, i, xc, layout.sub_track[j] == 0, out)
        pose[layout.sub_track[j]][0, layout.bone[j]] = finish_track(layout, j, out[None])[0]
    return pose
