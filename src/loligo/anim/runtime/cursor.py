"""Playback cursors as Numba kernels: clips as flat tables, cursor state as struct-of-arrays, and the moves.

A cursor is the place of one playing instance in its clip's key stream plus its *active window*: for every
animated track the last ``WINDOW`` keys read (a 4-point Hermite segment reads ``D_{i-1} .. D_{i+2}``), kept in
rows ``4 j .. 4 j + 3`` of the instance's key arrays at ``k % 4``. Moving forward reads the stream from the cursor
with :func:`loligo.anim.runtime.stream.decode_blocks`; moving back, or further than a jump frame, restarts at the
nearest earlier jump frame and reads forward from there. The kernels are ``nogil``: threads may run disjoint
ranges of instances at once (each instance's state and output rows belong to it alone).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from loligo.anim.runtime.bits import padded
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.decode import rest_pose
from loligo.anim.runtime.formats import (
    BITSQUID_QUAT_BITS,
    BITSQUID_VECTOR_RANGE,
    BITSQUID_VECTOR_SPAN,
    BITSQUID_VECTOR_TOP,
)
from loligo.anim.runtime.hermite import segment_weights, unit_segment_weights
from loligo.anim.runtime.jumps import SNAPSHOT_KEYS
from loligo.anim.runtime.layout import BITSQUID, GRID, MAX_FIELDS, SEGMENT, SPARSE
from loligo.anim.runtime.stream import _MESSAGES, decode_blocks
from loligo.errors import FormatError
from loligo.math.kernels import dequantize_range, qmul, qnormalize, smallest_three_row, unit_remainder

WINDOW = 4  # keys kept per track: a power of two (the stream decoder indexes rows with k & (WINDOW - 1))


class ClipTables(NamedTuple):
    """Every clip a player plays, as flat arrays. Clip ``c`` owns bytes ``stream_start[c]:stream_start[c+1]``
    of ``stream``, tracks ``track_start[c]:track_start[c+1]``, bones ``bone_start[c]:..`` and jump frames
    ``jump_start[c]:..``; jump frame ``g`` owns snapshot rows ``jump_row[g]`` + local track index."""

    stream: np.ndarray  # uint8, each clip's stream padded for read_bits
    stream_start: np.ndarray
    stream_bits: np.ndarray
    num_samples: np.ndarray
    sample_rate: np.ndarray
    track_start: np.ndarray
    bone_start: np.ndarray
    jump_start: np.ndarray
    encoding: np.ndarray  # per track ...
    n_keys: np.ndarray
    n_fields: np.ndarray
    time_bits: np.ndarray
    field_bits: np.ndarray
    len_bits: np.ndarray
    range_bits: np.ndarray
    qmin: np.ndarray
    step: np.ndarray
    drop_w: np.ndarray
    reference: np.ndarray  # (T, 4), the identity where a track has none
    bone: np.ndarray
    sub_track: np.ndarray
    rest_rotations: np.ndarray  # per bone (float64): default and constant sub-tracks
    rest_translations: np.ndarray
    rest_scales: np.ndarray
    jump_block: np.ndarray  # per jump frame ...
    jump_bit: np.ndarray
    jump_first_sample: np.ndarray
    jump_row: np.ndarray
    snap_first: np.ndarray  # per (jump frame, track) row ...
    snap_count: np.ndarray
    snap_time: np.ndarray
    snap_fields: np.ndarray
    snap_mask: np.ndarray
    snap_seg_bits: np.ndarray
    snap_seg_base: np.ndarray
    window_offset: np.ndarray  # WINDOW * j: where track j's window starts in an instance's key rows


def _offsets(sizes: list[int]) -> np.ndarray:
    return np.concatenate(([0], np.cumsum(sizes, dtype=np.int64))).astype(np.int64)


def build_tables(clips: list[CompressedClip]) -> ClipTables:
    """The flat tables of ``clips`` (their order gives the clip indices)."""
    if not clips:
        raise ValueError("a player needs at least one clip")
    lays = [c.layout for c in clips]
    streams = [padded(c.stream) for c in clips]
    per_track: dict[str, list[np.ndarray]] = {k: [] for k in ("encoding", "n_keys", "n_fields", "time_bits",
                                                              "field_bits", "len_bits", "range_bits", "qmin", "step",
                                                              "drop_w", "bone", "sub_track")}  # fmt: skip
    references, rests, jump_rows, jumps, snaps = [], [], [], [], []
    row = 0
    for clip, lay in zip(clips, lays, strict=True):
        for k in per_track:
            per_track[k].append(getattr(lay, k))
        references.append(np.array([[0.0, 0.0, 0.0, 1.0] if r is None else r for r in lay.reference]).reshape(-1, 4))
        rests.append(tuple(a[0] for a in rest_pose(lay, 1)))
        t = lay.num_tracks
        for fr in clip.jump_frames:
            jumps.append((fr.block, fr.bit_offset, fr.first_sample))
            jump_rows.append(row)
            row += t
            first, count = np.zeros(t, np.int64), np.zeros(t, np.int64)
            times, fields = np.zeros((t, SNAPSHOT_KEYS)), np.zeros((t, SNAPSHOT_KEYS, MAX_FIELDS), np.int64)
            mask, bits, base = np.zeros(t, np.int64), np.zeros((t, MAX_FIELDS), np.int64), np.zeros((t, 4), np.int64)
            for j, f0 in fr.first.items():
                n = fr.times[j].shape[0]
                first[j], count[j] = f0, n
                times[j, :n], fields[j, :n] = fr.times[j], fr.fields[j]
                if j in fr.segment:
                    mask[j], bits[j], base[j] = fr.segment[j]
            snaps.append((first, count, times, fields, mask, bits, base))
    max_tracks = max(lay.num_tracks for lay in lays)
    snap = [np.concatenate(parts) for parts in zip(*snaps, strict=True)]
    cat = {k: np.concatenate(v) for k, v in per_track.items()}
    return ClipTables(
        stream=np.concatenate(streams),
        stream_start=_offsets([len(s) for s in streams]),
        stream_bits=np.array([c.stream_bits for c in clips], np.int64),
        num_samples=np.array([c.num_samples for c in clips], np.int64),
        sample_rate=np.array([c.sample_rate for c in clips], np.float64),
        track_start=_offsets([lay.num_tracks for lay in lays]),
        bone_start=_offsets([lay.parents.shape[0] for lay in lays]),
        jump_start=_offsets([len(c.jump_frames) for c in clips]),
        encoding=cat["encoding"].astype(np.int64),
        n_keys=cat["n_keys"].astype(np.int64),
        n_fields=cat["n_fields"].astype(np.int64),
        time_bits=cat["time_bits"].astype(np.int64),
        field_bits=cat["field_bits"].astype(np.int64).reshape(-1, MAX_FIELDS),
        len_bits=cat["len_bits"].astype(np.int64).reshape(-1, MAX_FIELDS),
        range_bits=cat["range_bits"].astype(np.int64).reshape(-1, MAX_FIELDS),
        qmin=cat["qmin"].astype(np.int64).reshape(-1, MAX_FIELDS),
        step=cat["step"].astype(np.float64),
        drop_w=cat["drop_w"].astype(np.bool_),
        reference=np.concatenate(references).astype(np.float64),
        bone=cat["bone"].astype(np.int64),
        sub_track=cat["sub_track"].astype(np.int64),
        rest_rotations=np.concatenate([r[0] for r in rests]),
        rest_translations=np.concatenate([r[1] for r in rests]),
        rest_scales=np.concatenate([r[2] for r in rests]),
        jump_block=np.array([j[0] for j in jumps], np.int64),
        jump_bit=np.array([j[1] for j in jumps], np.int64),
        jump_first_sample=np.array([j[2] for j in jumps], np.int64),
        jump_row=np.array(jump_rows, np.int64),
        snap_first=snap[0],
        snap_count=snap[1],
        snap_time=snap[2],
        snap_fields=snap[3],
        snap_mask=snap[4],
        snap_seg_bits=snap[5],
        snap_seg_base=snap[6],
        window_offset=np.arange(max_tracks + 1, dtype=np.int64) * WINDOW,
    )


class CursorState(NamedTuple):
    """Struct-of-arrays state of ``N`` instances. Per instance: ``clip``, ``time`` (s), ``speed``, ``loop``,
    ``block`` (the next stream block to read), ``pos`` (its bit), ``track_start (N+1,)`` and ``bone_start
    (N+1,)`` (the instance's rows below and in the output). Per instance track: the stream decoder's place
    (``next_key``, ``first_key``, ``seg_bits``, ``seg_base``, ``cur_seg``, ``mask_left``, ``bits_used``) and
    ``valued`` (keys dequantized so far); per window row (``WINDOW`` per track): ``key_time``, ``key_fields``
    and the dequantized ``key_values``. ``scratch (N, 4)`` holds one instance's curve value while it is
    finished."""

    clip: np.ndarray
    time: np.ndarray
    speed: np.ndarray
    loop: np.ndarray
    block: np.ndarray
    pos: np.ndarray
    track_start: np.ndarray
    bone_start: np.ndarray
    next_key: np.ndarray
    first_key: np.ndarray
    seg_bits: np.ndarray
    seg_base: np.ndarray
    cur_seg: np.ndarray
    mask_left: np.ndarray
    bits_used: np.ndarray
    valued: np.ndarray
    key_time: np.ndarray
    key_fields: np.ndarray
    key_values: np.ndarray
    scratch: np.ndarray


def new_state(tables: ClipTables, clip: np.ndarray, time: np.ndarray, speed: np.ndarray, loop: np.ndarray
              ) -> CursorState:  # fmt: skip
    """State for instances of clips ``clip (N,)``, not yet placed (call :func:`place` on each)."""
    clip = np.asarray(clip, np.int64)
    n = clip.shape[0]
    tracks = tables.track_start[clip + 1] - tables.track_start[clip]
    bones = tables.bone_start[clip + 1] - tables.bone_start[clip]
    total = int(tracks.sum())
    return CursorState(
        clip=clip,
        time=np.asarray(time, np.float64).copy(),
        speed=np.asarray(speed, np.float64).copy(),
        loop=np.asarray(loop, np.bool_).copy(),
        block=np.zeros(n, np.int64),
        pos=np.zeros(n, np.int64),
        track_start=_offsets(list(tracks)),
        bone_start=_offsets(list(bones)),
        next_key=np.zeros(total, np.int64),
        first_key=np.zeros(total, np.int64),
        seg_bits=np.zeros((total, MAX_FIELDS), np.int64),
        seg_base=np.zeros((total, MAX_FIELDS), np.int64),
        cur_seg=np.full(total, -1, np.int64),
        mask_left=np.zeros(total, np.int64),
        bits_used=np.zeros((total, 2), np.int64),
        valued=np.zeros(total, np.int64),
        key_time=np.zeros(WINDOW * total),
        key_fields=np.zeros((WINDOW * total, MAX_FIELDS), np.int64),
        key_values=np.zeros((WINDOW * total, 4)),
        scratch=np.zeros((n, 4)),
    )


def state_bytes(state: CursorState) -> int:
    """Bytes of ``state`` (every array)."""
    return int(sum(a.nbytes for a in state))


_QUAT_TOP = float((1 << BITSQUID_QUAT_BITS) - 1)
Pose = tuple[np.ndarray, np.ndarray, np.ndarray]


_NO_TIMES = np.zeros(0)
_NO_ORDER = np.zeros(0, np.int64)
_TABLE_FIELDS = len(ClipTables._fields)


@njit(nogil=True, cache=True, error_model="numpy", _nrt=False)
def _run(
    start: int,
    stop: int,
    dt: float,
    times: np.ndarray,
    order: np.ndarray,
    fresh: bool,
    rest: bool,
    rot,
    tr,
    sc,
    *arrays,
):
    """Move instances and write their local poses into rows of ``rot (R, 4)``, ``tr (R, 3)``, ``sc (R, 3)``.

    - ``order`` empty, ``times`` empty: instances ``start .. stop-1`` advance by ``dt`` s times their speed;
    - ``order`` empty: instance ``i`` goes to ``times[i - start]`` s;
    - else: instance ``start`` visits ``times[order[q]]`` for every ``q``, pose ``m = order[q]`` going to rows
      ``m * B .. m * B + B - 1`` (``B`` bones of its clip), for many poses of one clip at once.

    ``fresh``: the instance's state is not valid yet (place it from its jump frame). ``rest``: write the rest pose
    (default and constant sub-tracks) on every move, not only when the instance restarts at a jump frame. Returns ``(error code of the
    stream decoder, instance)``, ``(0, -1)`` when all went well. One flat function on purpose: a Numba call that
    passes arrays costs two reference count updates per array, more than the work per track; and no reference
    counting at all (``_nrt=False``: the kernel allocates nothing, its slices are views of arrays the caller holds),
    which takes the cost of calling the stream decoder from about 500 to about 300 ns per block. ``arrays``: the
    fields of a :class:`ClipTables`, then of a :class:`CursorState` (flat: Numba types a tuple argument in
    Python on every call, but each array on its fast path).
    """
    tb = ClipTables(*arrays[:_TABLE_FIELDS])
    st = CursorState(*arrays[_TABLE_FIELDS:])
    mask = WINDOW - 1
    sampling = order.shape[0] > 0
    for q in range(order.shape[0] if sampling else stop - start):
        if sampling:
            i = start
            m = order[q]
            t = times[m]
            c = st.clip[i]
            o0 = m * (tb.bone_start[c + 1] - tb.bone_start[c])
        else:
            i = start + q
            t = times[q] if times.shape[0] else st.time[i] + dt * st.speed[i]
            c = st.clip[i]
            o0 = st.bone_start[i]
        # Where the instance goes: wrapped when it loops, clamped otherwise.
        last = tb.num_samples[c] - 1
        rate = tb.sample_rate[c]
        duration = last / rate
        if duration <= 0.0:
            t = 0.0
        elif st.loop[i]:
            t = t % duration
        else:
            t = min(max(t, 0.0), duration)
        st.time[i] = t
        x = min(max(t * rate, 0.0), float(last))
        f = int(math.floor(x))
        t0, t1 = tb.track_start[c], tb.track_start[c + 1]
        s0 = st.track_start[i]
        s1 = s0 + t1 - t0
        g = tb.jump_start[c]  # the latest jump frame whose windows cover sample f
        for h in range(g + 1, tb.jump_start[c + 1]):
            if tb.jump_first_sample[h] <= f:
                g = h
        # Behind the cursor or a jump frame ahead of it: restart at the jump frame (looping wraps through 0).
        restart = (fresh and (q == 0 or not sampling)) or f + 1 < st.block[i] or tb.jump_block[g] > st.block[i]
        if restart:
            block = tb.jump_block[g]
            row = tb.jump_row[g]
            for j in range(t1 - t0):
                tj = t0 + j
                sj = s0 + j
                st.cur_seg[sj] = -1
                st.mask_left[sj] = 0
                for k in range(MAX_FIELDS):
                    st.seg_bits[sj, k] = 0
                    st.seg_base[sj, k] = 0
                if tb.encoding[tj] == GRID:
                    st.first_key[sj] = 0 if block == 0 else block + 2
                    st.next_key[sj] = st.first_key[sj]
                else:
                    r = row + j
                    first = tb.snap_first[r]
                    n = tb.snap_count[r]
                    for p in range(n):
                        w = WINDOW * sj + ((first + p) & mask)
                        st.key_time[w] = tb.snap_time[r, p]
                        for k in range(MAX_FIELDS):
                            st.key_fields[w, k] = tb.snap_fields[r, p, k]
                    st.first_key[sj] = first
                    st.next_key[sj] = first + n
                    if tb.encoding[tj] == SPARSE and n:
                        st.mask_left[sj] = tb.snap_mask[r]
                        for k in range(MAX_FIELDS):
                            st.seg_bits[sj, k] = tb.snap_seg_bits[r, k]
                            st.seg_base[sj, k] = tb.snap_seg_base[r, k]
                        st.cur_seg[sj] = int(tb.snap_time[r, n - 1]) // SEGMENT
                st.valued[sj] = st.first_key[sj]
            st.block[i] = block
            st.pos[i] = tb.jump_bit[g]
        # Forward: read the stream from the cursor up to block f into the window.
        if f + 1 > st.block[i]:
            pos, err = decode_blocks(
                tb.stream[tb.stream_start[c] : tb.stream_start[c + 1]], tb.stream_bits[c], st.pos[i], st.block[i],
                f + 1, tb.encoding[t0:t1], tb.n_keys[t0:t1], tb.window_offset, tb.n_fields[t0:t1],
                tb.time_bits[t0:t1], tb.field_bits[t0:t1], tb.len_bits[t0:t1], tb.range_bits[t0:t1],
                tb.qmin[t0:t1], tb.num_samples[c], st.next_key[s0:s1], st.seg_bits[s0:s1], st.seg_base[s0:s1],
                st.cur_seg[s0:s1], st.mask_left[s0:s1], st.key_time[WINDOW * s0 : WINDOW * s1],
                st.key_fields[WINDOW * s0 : WINDOW * s1], st.bits_used[s0:s1], WINDOW,
            )  # fmt: skip
            st.pos[i] = pos
            st.block[i] = f + 1
            if err:
                st.block[i] = -1  # the window is not usable: the next move restarts at a jump frame
                return err, i
        # Evaluate: the rest pose (rows that only a restart or another writer can have changed), then every
        # animated track's segment from its window.
        b0 = tb.bone_start[c]
        for b in range(tb.bone_start[c + 1] - b0 if rest or restart or sampling else 0):
            for k in range(4):
                rot[o0 + b, k] = tb.rest_rotations[b0 + b, k]
            for k in range(3):
                tr[o0 + b, k] = tb.rest_translations[b0 + b, k]
                sc[o0 + b, k] = tb.rest_scales[b0 + b, k]
        val = st.scratch[i]
        grid_seg = -1
        gm = ga = gb = gp = 0.0
        for j in range(t1 - t0):
            tj = np.uint64(t0 + j)  # unsigned rows: Numba indexes without its negative-index fix-up (a compare
            sj = np.uint64(s0 + j)  # and a select per access), about 5 % of the kernel
            w0 = np.uint64(WINDOW) * sj
            hi = st.next_key[sj]
            lo = max(st.first_key[sj], hi - WINDOW)
            rotation = tb.sub_track[tj] == 0
            # Values of the keys read since the last evaluation (as decode.key_values; only the last WINDOW).
            for k in range(max(st.valued[sj], lo), hi):
                r = w0 + np.uint64(k & mask)
                if tb.encoding[tj] != BITSQUID:
                    step = tb.step[tj]
                    if rotation and tb.drop_w[tj]:  # three fields, w restored (in registers, not through memory)
                        qx, qy, qz = st.key_fields[r, 0] * step, st.key_fields[r, 1] * step, st.key_fields[r, 2] * step
                        st.key_values[r, 0], st.key_values[r, 1], st.key_values[r, 2] = qx, qy, qz
                        st.key_values[r, 3] = unit_remainder(qx * qx + qy * qy + qz * qz)
                    else:
                        for e in range(tb.n_fields[tj]):
                            st.key_values[r, e] = st.key_fields[r, e] * step
                elif rotation:
                    smallest_three_row(st.key_fields, r, _QUAT_TOP, st.key_values, r)
                else:
                    for e in range(3):
                        st.key_values[r, e] = dequantize_range(
                            st.key_fields[r, e], BITSQUID_VECTOR_TOP, BITSQUID_VECTOR_SPAN, BITSQUID_VECTOR_RANGE
                        )
            st.valued[sj] = hi
            seg = lo
            for k in range(lo + 1, hi - 1):
                if st.key_time[w0 + np.uint64(k & mask)] <= x:
                    seg = k
            has_m = seg > 0
            has_p = seg + 2 < tb.n_keys[tj]
            rm = w0 + np.uint64((seg - 1) & mask)
            r0 = w0 + np.uint64(seg & mask)
            r1 = w0 + np.uint64((seg + 1) & mask)
            rp = w0 + np.uint64((seg + 2) & mask)
            kt = st.key_time
            if tb.encoding[tj] == GRID:  # keys one sample apart, and the same segment and key count on every
                if seg != grid_seg:  # GRID track of the instance: one division-free set of weights for all
                    grid_seg = seg
                    gm, ga, gb, gp = unit_segment_weights(x - seg, has_m, has_p)
                wm, wa, wb, wp = gm, ga, gb, gp
            else:
                wm, wa, wb, wp = segment_weights(kt[rm], kt[r0], kt[r1], kt[rp], x, has_m, has_p)
            kv = st.key_values
            if rotation:  # neighbours into the hemisphere of D_i, as hermite4 does
                d1 = dm = dp = 0.0
                for e in range(4):
                    d1 += kv[r0, e] * kv[r1, e]
                    dm += kv[r0, e] * kv[rm, e]
                    dp += kv[r1, e] * kv[rp, e]
                s1 = -1.0 if d1 < 0.0 else 1.0
                wb *= s1
                if dm < 0.0:
                    wm = -wm
                if s1 * dp < 0.0:
                    wp = -wp
                wp *= s1
            for e in range(4):
                v = wa * kv[r0, e] + wb * kv[r1, e]
                if has_m:
                    v += wm * kv[rm, e]
                if has_p:
                    v += wp * kv[rp, e]
                val[e] = v
            bone = np.uint64(o0 + tb.bone[tj])
            if rotation:  # normalise (a zero quaternion is the identity), then apply the track's reference
                qx, qy, qz, qw = qnormalize(val[0], val[1], val[2], val[3])
                ax, ay, az, aw = tb.reference[tj, 0], tb.reference[tj, 1], tb.reference[tj, 2], tb.reference[tj, 3]
                rot[bone, 0], rot[bone, 1], rot[bone, 2], rot[bone, 3] = qmul(ax, ay, az, aw, qx, qy, qz, qw)
            elif tb.sub_track[tj] == 1:
                tr[bone, 0], tr[bone, 1], tr[bone, 2] = val[0], val[1], val[2]
            else:
                sc[bone, 0], sc[bone, 1], sc[bone, 2] = val[0], val[1], val[2]
    return 0, -1


def place(
    tables: ClipTables, state: CursorState, start: int, stop: int, times: np.ndarray, out: Pose
) -> tuple[int, int]:
    """Put new instances ``start .. stop-1`` at ``times (stop - start,)`` s, from their jump frames, and write
    their poses into ``out``; returns ``(error code, instance)``."""
    return _run(start, stop, 0.0, times, _NO_ORDER, True, True, *out, *tables, *state)


def advance_range(tables: ClipTables, state: CursorState, dt: float, start: int, stop: int, out: Pose,
                  rest: bool = True) -> tuple[int, int]:  # fmt: skip
    """Advance instances ``start .. stop-1`` by ``dt`` s times their speeds and write their poses into ``out``
    (``rest=False``: the default and constant rows only when an instance restarts, for outputs no one else
    writes)."""
    return _run(start, stop, dt, _NO_TIMES, _NO_ORDER, False, rest, *out, *tables, *state)


def seek_range(tables: ClipTables, state: CursorState, times: np.ndarray, start: int, stop: int, out: Pose,
               rest: bool = True) -> tuple[int, int]:  # fmt: skip
    """Put instances ``start .. stop-1`` at ``times (stop - start,)`` s and write their poses into ``out`` (``rest``
    as in :func:`advance_range`)."""
    return _run(start, stop, 0.0, times, _NO_ORDER, False, rest, *out, *tables, *state)


def sample_times(tables: ClipTables, state: CursorState, times: np.ndarray, out: Pose, instance: int = 0
                 ) -> tuple[int, int]:  # fmt: skip
    """Poses of ``instance`` (placed again from its jump frame) at ``times (M,)`` s into ``out`` ``(M * B, 4|3|3)``,
    pose ``m`` in rows ``m * B ..``; the times are visited in increasing order, so the cursor mostly reads forward.
    Different instances may be sampled on different threads at once."""
    order = np.argsort(times, kind="stable").astype(np.int64)
    return _run(instance, instance + 1, 0.0, times, order, True, True, *out, *tables, *state)


def raise_for(err: int, clip: CompressedClip, instance: int) -> None:
    """Raise the stream decoder's error ``err`` for ``instance`` of ``clip`` (nothing when ``err`` is 0)."""
    if err:
        where = f"key stream, playing instance {instance}"
        raise FormatError(_MESSAGES[err], source=clip.source or clip.name or "<compressed clip>", where=where)
