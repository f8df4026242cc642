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
from numba import njit

from loligo.anim.clip import Clip, TrackKind
from loligo.anim.offline.bitpack import bit_length
from loligo.anim.offline.fitting import COMPONENTS, midpoint_fit
from loligo.anim.offline.objspace import max_vertex_error
from loligo.anim.offline.packing import jump_blocks, range_bits, sparse_bits
from loligo.anim.offline.quantize import grid_indices, smallest_three_encode, step_code, step_codes
from loligo.anim.offline.tracks import EncodedTrack
from loligo.anim.runtime.formats import (
    REFERENCE_BITS,
    finish_rotations,
    grid_values,
    restore_w,
    smallest_three_decode,
    step_from_code,
)
from loligo.anim.runtime.hermite import eval_curve
from loligo.anim.runtime.jumps import SNAPSHOT_KEYS
from loligo.anim.runtime.layout import GRID, MAX_RANGE_BITS, SEGMENT, SPARSE
from loligo.math.kernels import (
    dequantize_unit,
    largest_component,
    qmul,
    qnormalize,
    quantize_unit,
    unit_remainder,
)
from loligo.math.quat import make_continuous, quat_conj, quat_mul, quat_normalize

INLINES = (
    "loligo.math.kernels",
    "loligo.anim.runtime.formats",
    "loligo.anim.runtime.layout",
)  # modules compiled into this module's cached Numba code
INLINES_DIGEST = "23e87ade92e28208"  # loligo.numba_options.sources_digest(INLINES): a test asks for the new value

DROP_W_MIN = 0.5  # w of the relative rotation above this everywhere (within 120 degrees): store x, y, z only
LOOSEN_FACTORS = (1.5, 1.2, 1.08, 1.04) * 2  # a second round still finds room
BISECTION_STEPS = 14
# SPARSE tracks: how far (in grid steps) the curve between keys may stray from the target, and the range of
# the factor that makes their steps finer to pay for it.
SPARSE_TOLERANCE = 0.5
SPARSE_MIN_FACTOR = 0.3
SPARSE_BISECTION_STEPS = 6


@dataclass
class GridProblem:
    """The clip prepared for the search: raw values, kinds, constants, levers and the reference vertices."""

    clip: Clip
    rotations: np.ndarray  # (S, B, 4) continuous raw rotations
    kinds: np.ndarray
    constants: dict[tuple[int, int], np.ndarray]
    shell: np.ndarray
    bounds: np.ndarray  # (B,) error bound of every bone, metres
    closed_loop: bool
    tracks: list[tuple[int, int]]  # (bone, sub_track) of every animated track, table order
    base_steps: np.ndarray  # (T,) grid step per unit of the common scale
    raw_vertices: np.ndarray  # (S, B, 4, 3)
    raw_object_rotations: np.ndarray | None
    jump_count: int

    def rest_pose(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Local poses ``(S, B, 4|3|3)`` holding the defaults and the decoded constants."""
        n_s, n_b = self.clip.num_samples, self.clip.num_bones
        rot = np.zeros((n_s, n_b, 4))
        rot[..., 3] = 1.0
        pose = (rot, np.zeros((n_s, n_b, 3)), np.ones((n_s, n_b, 3)))
        for (b, s), v in self.constants.items():
            pose[s][:, b] = v
        return pose


def _object_rotations(local: np.ndarray, parents: np.ndarray) -> np.ndarray:
    out = np.empty_like(local)
    for b, p in enumerate(parents):
        out[:, b] = local[:, b] if p < 0 else quat_mul(out[:, p], local[:, b])
    return out


def prepare(
    clip: Clip, kinds: np.ndarray, constants: dict, shell: np.ndarray, rotations: np.ndarray,
    raw_vertices: np.ndarray, bounds: np.ndarray, closed_loop: bool, rot_lever: np.ndarray, scale_lever: np.ndarray,
    jump_interval: float,
) -> GridProblem:  # fmt: skip
    """Set up the search for ``clip`` whose sub-tracks are classified as ``kinds``; ``constants`` are the decoded
    constant values, ``rotations`` the continuous raw rotations, ``raw_vertices`` the reference shell vertices
    (``objspace.shell_vertices``), the levers those of ``tracks.levers``."""
    parents = clip.skeleton.parents
    tracks = [(int(b), int(s)) for b, s in np.argwhere(kinds == TrackKind.ANIMATED)]
    # A track's error reaches its bone and the bones below: the tightest of their bounds limits it.
    reach = bounds.copy()
    for b in range(len(parents) - 1, 0, -1):
        if parents[b] >= 0:
            reach[parents[b]] = min(reach[parents[b]], reach[b])
    # Grid error per component is step/2; a rotation error of angle ~ sqrt(3) * step moves a vertex by that times
    # the lever, a translation error of sqrt(3)/2 * step moves it by that: the common scale absorbs the constants.
    base = np.array(
        [reach[b] / rot_lever[b] if s == 0 else 2.0 * reach[b] if s == 1 else 2.0 * reach[b] / scale_lever[b]
         for b, s in tracks]
    )  # fmt: skip
    return GridProblem(
        clip, rotations, kinds, constants, shell, bounds, closed_loop, tracks, base, raw_vertices,
        _object_rotations(rotations, parents) if closed_loop else None,
        len(jump_blocks(clip.num_samples, clip.sample_rate, jump_interval)),
    )  # fmt: skip


def _sparse_or_grid(
    enc: EncodedTrack, target: np.ndarray, values: np.ndarray, step: float, tolerance: float | None
) -> np.ndarray:
    """Keep ``enc`` as a GRID track (``tolerance`` None) or turn it SPARSE: Hermite keys on the samples that
    ``midpoint_fit`` needs so that no component is further than ``tolerance`` from ``target``. Returns the
    curve values at every sample (rotations not yet normalised)."""
    if tolerance is None:
        return values
    rotation = enc.sub_track == 0
    keys = midpoint_fit(np.ascontiguousarray(target), values, COMPONENTS, rotation, 1.0, tolerance)
    enc.encoding, enc.times, enc.fields = SPARSE, keys, enc.fields[keys]
    out = np.empty_like(values)
    eval_curve(keys.astype(np.float64), values[keys], np.arange(values.shape[0], dtype=np.float64), rotation, out)
    return out


def _encode_rotation(
    target: np.ndarray, step: float, code: int, tolerance: float | None
) -> tuple[EncodedTrack, np.ndarray]:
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
    enc = EncodedTrack(-1, 0, GRID, q, step_code=code, drop_w=drop_w, reference_fields=ref_fields[0])
    curve = _sparse_or_grid(enc, rel, restore_w(v) if drop_w else v, step, tolerance)
    return enc, finish_rotations(curve, ref)


def decode_with_steps(
    problem: GridProblem, steps: np.ndarray, sparse: np.ndarray | None = None
) -> tuple[list[EncodedTrack], tuple[np.ndarray, ...]]:
    """Encode every animated track at grid ``steps (T,)`` (as SPARSE where ``sparse (T,)`` says so) and return the
    encodings and the decoded local pose."""
    clip = problem.clip
    pose = problem.rest_pose()
    rot = pose[0]
    raw = (problem.rotations, clip.translations, clip.scales)
    obj = np.empty_like(rot) if problem.closed_loop else None
    parents = clip.skeleton.parents
    encoded: list[EncodedTrack] = []
    j = 0
    for b in range(clip.num_bones):
        p = parents[b]
        while j < len(problem.tracks) and problem.tracks[j][0] == b:
            s = problem.tracks[j][1]
            code = step_code(float(steps[j]))
            step = float(step_from_code(code))
            tolerance = SPARSE_TOLERANCE * step if sparse is not None and sparse[j] else None
            if s == 0:
                target = raw[0][:, b]
                if obj is not None and p >= 0:
                    target = quat_mul(quat_conj(obj[:, p]), problem.raw_object_rotations[:, b])
                enc, decoded = _encode_rotation(target, step, code, tolerance)
            else:
                q = grid_indices(raw[s][:, b], step)
                enc = EncodedTrack(-1, s, GRID, q, step_code=code)
                decoded = _sparse_or_grid(enc, raw[s][:, b], grid_values(q, step), step, tolerance)
            enc.bone = b
            pose[s][:, b] = decoded
            encoded.append(enc)
            j += 1
        if obj is not None:
            obj[:, b] = rot[:, b] if p < 0 else quat_mul(obj[:, p], rot[:, b])
    return encoded, pose


@njit(inline="always")
def _qmul(a, b, out):
    out[0], out[1], out[2], out[3] = qmul(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3])


@njit(inline="always")
def _normalize(q):
    q[0], q[1], q[2], q[3] = qnormalize(q[0], q[1], q[2], q[3])


@njit(nogil=True, cache=True)
def _reference(mean, bits, out):
    """``smallest_three_decode(smallest_three_encode(mean))`` for one quaternion."""
    idx = largest_component(mean[0], mean[1], mean[2], mean[3])
    sign = -1.0 if mean[idx] < 0.0 else 1.0
    top = float((1 << bits) - 1)
    total = 0.0
    for k in range(4):
        if k != idx:
            out[k] = dequantize_unit(quantize_unit(mean[k] * sign, top), top)
            total += out[k] * out[k]
    out[idx] = unit_remainder(total)


@njit(nogil=True, cache=True)
def _fast_pose(steps, tbone, tsub, rot, tr, sc, obj, raw_rot, raw_tr, raw_sc, raw_obj, parents, closed, active):
    """What ``decode_with_steps`` decodes for the ``active (B,)`` bones, written into ``rot, tr, sc`` (which hold
    the constants) and ``obj`` (object rotations, closed loop; the other bones' are read from it); False when
    a track's index range would need more than ``MAX_RANGE_BITS``. Same arithmetic, for the search loop only:
    the final clip is always verified through the runtime decoder."""
    n_s, n_b = rot.shape[0], rot.shape[1]
    target = np.empty((n_s, 4))
    conj = np.empty(4)
    mean = np.empty(4)
    ref = np.empty(4)
    ref_conj = np.empty(4)
    v = np.empty(4)
    limit = float(1 << MAX_RANGE_BITS)
    j = 0
    for b in range(n_b):
        p = parents[b]
        if not active[b]:
            while j < steps.shape[0] and tbone[j] == b:
                j += 1
            continue
        while j < steps.shape[0] and tbone[j] == b:
            s, step = tsub[j], steps[j]
            j += 1
            if s > 0:
                dst = tr if s == 1 else sc
                src = raw_tr if s == 1 else raw_sc
                for c in range(3):
                    lo, hi = np.inf, -np.inf
                    for i in range(n_s):
                        q = np.rint(src[i, b, c] / step)
                        lo, hi = min(lo, q), max(hi, q)
                        dst[i, b, c] = q * step
                    if hi - lo >= limit:
                        return False
                continue
            mean[:] = 0.0
            for i in range(n_s):
                if closed and p >= 0:
                    conj[0], conj[1], conj[2], conj[3] = -obj[i, p, 0], -obj[i, p, 1], -obj[i, p, 2], obj[i, p, 3]
                    _qmul(conj, raw_obj[i, b], target[i])
                else:
                    target[i] = raw_rot[i, b]
                _normalize(target[i])
                if i > 0 and np.sum(target[i] * target[i - 1]) < 0.0:
                    target[i] = -target[i]
                mean += target[i]
            mean /= n_s
            _normalize(mean)
            _reference(mean, REFERENCE_BITS, ref)
            ref_conj[0], ref_conj[1], ref_conj[2], ref_conj[3] = -ref[0], -ref[1], -ref[2], ref[3]
            w_sum, w_min = 0.0, np.inf
            for i in range(n_s):
                _qmul(ref_conj, target[i], target[i])
                w_sum += target[i, 3]
            flip = -1.0 if w_sum / n_s < 0.0 else 1.0
            for i in range(n_s):
                target[i] *= flip
                w_min = min(w_min, target[i, 3])
            width = 3 if w_min > DROP_W_MIN else 4
            for c in range(width):
                lo, hi = np.inf, -np.inf
                for i in range(n_s):
                    q = np.rint(target[i, c] / step)
                    lo, hi = min(lo, q), max(hi, q)
                    target[i, c] = q * step
                if hi - lo >= limit:
                    return False
            for i in range(n_s):
                v[:] = target[i]
                if width == 3:
                    v[3] = np.sqrt(max(0.0, 1.0 - (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])))
                _normalize(v)
                _qmul(ref, v, rot[i, b])
        if closed:
            for i in range(n_s):
                if p < 0:
                    obj[i, b] = rot[i, b]
                else:
                    _qmul(obj[i, p], rot[i, b], obj[i, b])
    return True


def track_bits(enc: EncodedTrack, stream: bool = True) -> int:
    """Bits a GRID track costs in the header and (``stream``) the stream."""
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
    return int(per_seg + keys + header) if stream else int(header)


def _subtree(parents: np.ndarray, bone: int) -> np.ndarray:
    """Mask ``(B,)`` of ``bone`` and every bone below it."""
    mask = np.zeros(parents.shape[0], dtype=bool)
    mask[bone] = True
    for c in range(bone + 1, parents.shape[0]):
        mask[c] = parents[c] >= 0 and mask[parents[c]]
    return mask


def search(problem: GridProblem, target: float) -> tuple[np.ndarray, np.ndarray]:
    """Grid steps ``(T,)`` and SPARSE flags ``(T,)`` that keep every bone's error under ``target`` times its bound,
    in as few bits as found."""
    base = problem.base_steps.copy()
    if base.size == 0:
        return base, np.zeros(0, dtype=bool)
    # A step so fine that a range needs more than MAX_RANGE_BITS is never useful.
    lo_scale, hi_scale = 1e-6, 1.0

    clip = problem.clip
    parents = clip.skeleton.parents
    tbone = np.array([b for b, _ in problem.tracks], dtype=np.int64)
    tsub = np.array([s for _, s in problem.tracks], dtype=np.int64)
    raw_obj = problem.raw_object_rotations if problem.closed_loop else problem.rotations
    everything = np.ones(clip.num_bones, dtype=bool)

    def run(steps: np.ndarray, pose: tuple[np.ndarray, ...], active: np.ndarray) -> bool:
        """Decode the ``active`` bones into ``pose`` (rot, tr, sc, obj) and check them."""
        decoded = step_from_code(step_codes(steps))
        if not _fast_pose(decoded, tbone, tsub, *pose, problem.rotations, clip.translations, clip.scales, raw_obj,
                          parents, problem.closed_loop, active):  # fmt: skip
            return False
        err = max_vertex_error(*pose[:3], parents, problem.shell, problem.raw_vertices, problem.bounds, target, active)
        return err <= target

    def fresh_pose() -> tuple[np.ndarray, ...]:
        rot, tr, sc = problem.rest_pose()
        return rot, tr, sc, np.empty_like(rot)

    def ok(steps: np.ndarray) -> bool:
        return run(steps, fresh_pose(), everything)

    while ok(base * hi_scale) and hi_scale < 1e6:
        lo_scale, hi_scale = hi_scale, hi_scale * 4.0
    for _ in range(BISECTION_STEPS):
        mid = np.sqrt(lo_scale * hi_scale)
        if ok(base * mid):
            lo_scale = mid
        else:
            hi_scale = mid
    steps = base * lo_scale
    encoded, _ = decode_with_steps(problem, steps)
    order = np.argsort([-track_bits(e) for e in encoded], kind="stable")
    # Loosening one track changes only its bone's subtree (closed loop reads the parents): decode and check that.
    pose = fresh_pose()
    run(steps, pose, everything)
    for factor in LOOSEN_FACTORS:
        for j in order:
            subtree = _subtree(parents, int(tbone[j]))
            saved = [a[:, subtree].copy() for a in pose]
            trial = steps.copy()
            trial[j] *= factor
            if run(trial, pose, subtree):
                steps = trial
            else:
                for a, v in zip(pose, saved, strict=True):
                    a[:, subtree] = v
    return _try_sparse(problem, steps, target)


def _sparse_cost(problem: GridProblem, enc: EncodedTrack) -> int:
    """Bits of a SPARSE track: header, stream and its snapshot in every jump frame."""
    index_bits = problem.clip.num_samples.bit_length()
    rbits = range_bits(enc.fields)
    snapshot = 3 + index_bits + SNAPSHOT_KEYS * (index_bits + int(rbits.sum())) + SEGMENT
    snapshot += int((bit_length(rbits) + rbits).sum())
    header = track_bits(enc, stream=False) + index_bits
    return header + sparse_bits(enc) + problem.jump_count * snapshot


def _try_sparse(problem: GridProblem, steps: np.ndarray, target: float) -> tuple[np.ndarray, np.ndarray]:
    """Turn the tracks whose Hermite keys cost less than every sample SPARSE, with their steps made finer (by one
    factor, bisected) until the clip verifies again; keep that only if the whole clip is smaller."""
    none = np.zeros(len(steps), dtype=bool)
    if problem.clip.num_samples < 2 * SEGMENT:
        return steps, none
    grid_bits = [track_bits(e) for e in decode_with_steps(problem, steps)[0]]
    every = np.ones(len(steps), dtype=bool)
    flags = np.array([_sparse_cost(problem, e) < g for e, g in zip(decode_with_steps(problem, steps, every)[0],
                                                                      grid_bits, strict=True)])  # fmt: skip
    if not flags.any():
        return steps, none

    def trial(factor: float) -> tuple[bool, np.ndarray, int]:
        trial_steps = np.where(flags, steps * factor, steps)
        encoded, pose = decode_with_steps(problem, trial_steps, flags)
        err = max_vertex_error(
            *pose, problem.clip.skeleton.parents, problem.shell, problem.raw_vertices, problem.bounds, target,
            np.ones(problem.clip.num_bones, dtype=bool),
        )  # fmt: skip
        bits = sum(_sparse_cost(problem, e) if e.encoding == SPARSE else track_bits(e) for e in encoded)
        return err <= target, trial_steps, bits

    lo, hi = SPARSE_MIN_FACTOR, 1.0
    good, best_steps, best_bits = trial(hi)
    if not good:
        good, best_steps, best_bits = trial(lo)
        if not good:
            return steps, none
        for _ in range(SPARSE_BISECTION_STEPS):
            mid = np.sqrt(lo * hi)
            fits, mid_steps, mid_bits = trial(mid)
            if fits:
                lo, best_steps, best_bits = mid, mid_steps, mid_bits
            else:
                hi = mid
    if best_bits < sum(grid_bits):
        return best_steps, flags
    return steps, none
