"""The default profile: every sample a key on a per-track grid, fitted closed loop, with a shared budget.

Each animated track is quantized to a grid of step ``step_j`` (its values are ``q * step_j``). Rotations are
stored relative to a per-track reference quaternion, with ``w`` dropped when the track stays within 120
degrees of it. Closed loop: when no bone has scale, each child rotation is fitted to
``conj(decoded parent object rotation) * raw object rotation``, so a parent's error acts only over the child's
bone length. The steps start from each track's lever arm (how far its error can move a shell vertex), are
scaled together by bisection on the real clip error, then loosened track by track while the clip verifies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loligo.anim.clip import Clip, TrackKind
from loligo.anim.offline.bitpack import bit_length
from loligo.anim.offline.objspace import shell_vertices, vertex_errors
from loligo.anim.offline.packing import range_bits
from loligo.anim.offline.quantize import grid_indices, smallest_three_encode, step_code
from loligo.anim.offline.tracks import EncodedTrack
from loligo.anim.runtime.formats import (
    REFERENCE_BITS,
    finish_rotations,
    grid_values,
    restore_w,
    smallest_three_decode,
    step_from_code,
)
from loligo.anim.runtime.layout import GRID, MAX_RANGE_BITS, SEGMENT
from loligo.math.quat import make_continuous, quat_conj, quat_mul, quat_normalize

DROP_W_MIN = 0.5  # w of the relative rotation above this everywhere (within 120 degrees): store x, y, z only
LOOSEN_FACTORS = (1.5, 1.2, 1.08)
BISECTION_STEPS = 14


@dataclass
class GridProblem:
    """The clip prepared for the search: raw values, kinds, constants, levers and the reference vertices."""

    clip: Clip
    rotations: np.ndarray  # (S, B, 4) continuous raw rotations
    kinds: np.ndarray
    constants: dict[tuple[int, int], np.ndarray]
    shell: np.ndarray
    closed_loop: bool
    tracks: list[tuple[int, int]]  # (bone, sub_track) of every animated track, table order
    base_steps: np.ndarray  # (T,) grid step per unit of the common scale
    raw_vertices: np.ndarray  # (S, B, 4, 3)
    raw_object_rotations: np.ndarray | None


def _object_rotations(local: np.ndarray, parents: np.ndarray) -> np.ndarray:
    out = np.empty_like(local)
    for b, p in enumerate(parents):
        out[:, b] = local[:, b] if p < 0 else quat_mul(out[:, p], local[:, b])
    return out


def prepare(
    clip: Clip, kinds: np.ndarray, constants: dict, shell: np.ndarray, rotations: np.ndarray,
    raw_vertices: np.ndarray, threshold: float, closed_loop: bool, rot_lever: np.ndarray, scale_lever: np.ndarray,
) -> GridProblem:  # fmt: skip
    """Set up the search for ``clip`` whose sub-tracks are classified as ``kinds``; ``constants`` are the decoded
    constant values, ``rotations`` the continuous raw rotations, ``raw_vertices`` the reference shell vertices
    (``objspace.shell_vertices``), the levers those of ``tracks.levers``."""
    parents = clip.skeleton.parents
    tracks = [(int(b), int(s)) for b, s in np.argwhere(kinds == TrackKind.ANIMATED)]
    # Grid error per component is step/2; a rotation error of angle ~ sqrt(3) * step moves a vertex by that times
    # the lever, a translation error of sqrt(3)/2 * step moves it by that: the common scale absorbs the constants.
    base = np.array(
        [threshold / rot_lever[b] if s == 0 else 2.0 * threshold if s == 1 else 2.0 * threshold / scale_lever[b]
         for b, s in tracks]
    )  # fmt: skip
    return GridProblem(
        clip, rotations, kinds, constants, shell, closed_loop, tracks, base, raw_vertices,
        _object_rotations(rotations, parents) if closed_loop else None,
    )  # fmt: skip


def _encode_rotation(target: np.ndarray, step: float, code: int) -> tuple[EncodedTrack, np.ndarray]:
    target = make_continuous(quat_normalize(target), axis=0)
    mean = quat_normalize(target.mean(axis=0))
    ref_fields = smallest_three_encode(mean[None], REFERENCE_BITS)
    ref = smallest_three_decode(ref_fields, REFERENCE_BITS)[0]
    rel = quat_mul(quat_conj(ref), target)
    if rel[:, 3].mean() < 0.0:
        rel = -rel
    drop_w = bool(rel[:, 3].min() > DROP_W_MIN)
    width = 3 if drop_w else 4
    q = grid_indices(rel[:, :width], step)
    v = grid_values(q, step)
    decoded = finish_rotations(restore_w(v) if drop_w else v, ref)
    enc = EncodedTrack(-1, 0, GRID, q, step_code=code, drop_w=drop_w, reference_fields=ref_fields[0])
    return enc, decoded


def decode_with_steps(problem: GridProblem, steps: np.ndarray) -> tuple[list[EncodedTrack], tuple[np.ndarray, ...]]:
    """Encode every animated track at grid ``steps (T,)`` and return the encodings and the decoded local pose."""
    clip = problem.clip
    n_s, n_b = clip.num_samples, clip.num_bones
    rot = np.zeros((n_s, n_b, 4))
    rot[..., 3] = 1.0
    pose = (rot, np.zeros((n_s, n_b, 3)), np.ones((n_s, n_b, 3)))
    for (b, s), v in problem.constants.items():
        pose[s][:, b] = v
    raw = (problem.rotations, clip.translations, clip.scales)
    obj = np.empty_like(rot) if problem.closed_loop else None
    parents = clip.skeleton.parents
    encoded: list[EncodedTrack] = []
    j = 0
    for b in range(n_b):
        p = parents[b]
        while j < len(problem.tracks) and problem.tracks[j][0] == b:
            s = problem.tracks[j][1]
            code = step_code(float(steps[j]))
            step = float(step_from_code(code))
            if s == 0:
                target = raw[0][:, b]
                if obj is not None and p >= 0:
                    target = quat_mul(quat_conj(obj[:, p]), problem.raw_object_rotations[:, b])
                enc, decoded = _encode_rotation(target, step, code)
            else:
                q = grid_indices(raw[s][:, b], step)
                enc, decoded = EncodedTrack(-1, s, GRID, q, step_code=code), grid_values(q, step)
            enc.bone = b
            pose[s][:, b] = decoded
            encoded.append(enc)
            j += 1
        if obj is not None:
            obj[:, b] = rot[:, b] if p < 0 else quat_mul(obj[:, p], rot[:, b])
    return encoded, pose


def clip_error(problem: GridProblem, pose: tuple[np.ndarray, ...]) -> float:
    """Largest object-space error (metres) of a decoded local pose against the raw clip."""
    verts = shell_vertices(pose[0], pose[1], pose[2], problem.clip.skeleton.parents, problem.shell)
    return float(vertex_errors(problem.raw_vertices, verts).max())


def track_bits(enc: EncodedTrack) -> int:
    """Bits a GRID track costs in the header and the stream."""
    q = enc.fields
    n, c = q.shape
    qmin = q.min(axis=0)
    rbits = range_bits(q)
    lbits = bit_length(rbits)
    pad = -n % SEGMENT
    segs = np.concatenate((q, np.repeat(q[-1:], pad, axis=0))).reshape(-1, SEGMENT, c)
    bits = bit_length(segs.max(axis=1) - segs.min(axis=1))  # (n_seg, C)
    per_seg = (lbits + rbits).sum() * segs.shape[0]
    keys = (bits * SEGMENT).sum() - (bits[-1] * pad).sum()
    header = 18 + (48 if enc.sub_track == 0 else 0) + c * 6 + sum(6 + 2 * bit_length(abs(int(v)) + 1) for v in qmin)
    return int(per_seg + keys + header)


def search(problem: GridProblem, target: float) -> np.ndarray:
    """Grid steps ``(T,)`` that keep the clip's error under ``target`` metres with as few bits as found."""
    base = problem.base_steps.copy()
    if base.size == 0:
        return base
    # A step so fine that a range needs more than MAX_RANGE_BITS is never useful.
    lo_scale, hi_scale = 1e-6, 1.0

    def ok(steps: np.ndarray) -> tuple[bool, list[EncodedTrack]]:
        encoded, pose = decode_with_steps(problem, steps)
        fits = all(
            int(bit_length(e.fields.max(axis=0) - e.fields.min(axis=0)).max()) <= MAX_RANGE_BITS for e in encoded
        )
        return fits and clip_error(problem, pose) <= target, encoded

    while ok(base * hi_scale)[0] and hi_scale < 1e6:
        lo_scale, hi_scale = hi_scale, hi_scale * 4.0
    for _ in range(BISECTION_STEPS):
        mid = np.sqrt(lo_scale * hi_scale)
        if ok(base * mid)[0]:
            lo_scale = mid
        else:
            hi_scale = mid
    steps = base * lo_scale
    _, encoded = ok(steps)
    order = np.argsort([-track_bits(e) for e in encoded], kind="stable")
    for factor in LOOSEN_FACTORS:
        for j in order:
            trial = steps.copy()
            trial[j] *= factor
            if ok(trial)[0]:
                steps = trial
    return steps
