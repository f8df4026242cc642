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
from loligo.anim.runtime.formats import BITSQUID_QUAT_BITS, BITSQUID_VECTOR_BITS, BITSQUID_VECTOR_RANGE
from loligo.anim.runtime.hermite import hermite4
from loligo.anim.runtime.jumps import SNAPSHOT_KEYS
from loligo.anim.runtime.layout import BITSQUID, GRID, MAX_FIELDS, SEGMENT, SPARSE
from loligo.anim.runtime.stream import _MESSAGES, decode_blocks
from loligo.errors import FormatError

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


_INV_SQRT2 = 1.0 / math.sqrt(2.0)


@njit(nogil=True, cache=True, inline="always")
def _dequantize(tb: ClipTables, tj: int, fields: np.ndarray, out: np.ndarray) -> None:
    """Curve point of global track ``tj`` from its quantized ``fields (4,)`` into ``out (4,)`` (as
    ``loligo.anim.runtime.decode.key_values``: rotations not yet normalised nor referenced)."""
    rotation = tb.sub_track[tj] == 0
    if tb.encoding[tj] != BITSQUID:
        s = tb.step[tj]
        for c in range(tb.n_fields[tj]):
            out[c] = fields[c] * s
        if rotation and tb.drop_w[tj]:
            out[3] = math.sqrt(max(0.0, 1.0 - (out[0] * out[0] + out[1] * out[1] + out[2] * out[2])))
    elif rotation:
        top = float((1 << BITSQUID_QUAT_BITS) - 1)
        largest = int(fields[0])
        norm = 0.0
        slot = 0
        for c in range(4):
            if c == largest:
                continue
            v = (fields[1 + slot] / top * 2.0 - 1.0) * _INV_SQRT2
            out[c] = v
            norm += v * v
            slot += 1
        out[largest] = math.sqrt(max(0.0, 1.0 - norm))
    else:
        top = float((1 << BITSQUID_VECTOR_BITS) - 1)
        for c in range(3):
            out[c] = fields[c] / top * (2.0 * BITSQUID_VECTOR_RANGE) - BITSQUID_VECTOR_RANGE


@njit(nogil=True, cache=True)
def _reset(tb: ClipTables, st: CursorState, i: int, g: int) -> None:
    """Put instance ``i`` at global jump frame ``g``: restore its snapshot, cursor at the frame's block."""
    c = st.clip[i]
    t0 = tb.track_start[c]
    s0 = st.track_start[i]
    block = tb.jump_block[g]
    row = tb.jump_row[g]
    for j in range(tb.track_start[c + 1] - t0):
        tj = t0 + j
        sj = s0 + j
        st.cur_seg[sj] = -1
        st.mask_left[sj] = 0
        st.seg_bits[sj, :] = 0
        st.seg_base[sj, :] = 0
        if tb.encoding[tj] == GRID:
            k = 0 if block == 0 else block + 2
            st.first_key[sj] = k
            st.next_key[sj] = k
        else:
            r = row + j
            first = tb.snap_first[r]
            n = tb.snap_count[r]
            for q in range(n):
                w = WINDOW * sj + ((first + q) & (WINDOW - 1))
                st.key_time[w] = tb.snap_time[r, q]
                st.key_fields[w, :] = tb.snap_fields[r, q, :]
            st.first_key[sj] = first
            st.next_key[sj] = first + n
            if tb.encoding[tj] == SPARSE and n:
                st.mask_left[sj] = tb.snap_mask[r]
                st.seg_bits[sj, :] = tb.snap_seg_bits[r, :]
                st.seg_base[sj, :] = tb.snap_seg_base[r, :]
                st.cur_seg[sj] = int(tb.snap_time[r, n - 1]) // SEGMENT
        st.valued[sj] = st.first_key[sj]
    st.block[i] = block
    st.pos[i] = tb.jump_bit[g]


@njit(nogil=True, cache=True)
def _forward(tb: ClipTables, st: CursorState, i: int, end_block: int) -> int:
    """Read instance ``i``'s stream blocks up to ``end_block - 1`` into its window; returns an error code."""
    c = st.clip[i]
    t0, t1 = tb.track_start[c], tb.track_start[c + 1]
    s0, s1 = st.track_start[i], st.track_start[i] + t1 - t0
    pos, err = decode_blocks(
        tb.stream[tb.stream_start[c] : tb.stream_start[c + 1]], tb.stream_bits[c], st.pos[i], st.block[i], end_block,
        tb.encoding[t0:t1], tb.n_keys[t0:t1], tb.window_offset, tb.n_fields[t0:t1], tb.time_bits[t0:t1],
        tb.field_bits[t0:t1], tb.len_bits[t0:t1], tb.range_bits[t0:t1], tb.qmin[t0:t1], tb.num_samples[c],
        st.next_key[s0:s1], st.seg_bits[s0:s1], st.seg_base[s0:s1], st.cur_seg[s0:s1], st.mask_left[s0:s1],
        st.key_time[WINDOW * s0 : WINDOW * s1], st.key_fields[WINDOW * s0 : WINDOW * s1], st.bits_used[s0:s1],
        WINDOW,
    )  # fmt: skip
    st.pos[i] = pos
    st.block[i] = end_block
    return err


@njit(nogil=True, cache=True)
def _evaluate(tb: ClipTables, st: CursorState, i: int, x: float, rot, tr, sc) -> None:
    """Write instance ``i``'s local pose at ``x`` (samples) into its rows of ``rot``, ``tr``, ``sc``."""
    c = st.clip[i]
    b0 = tb.bone_start[c]
    o0 = st.bone_start[i]
    for b in range(tb.bone_start[c + 1] - b0):
        rot[o0 + b, :] = tb.rest_rotations[b0 + b, :]
        tr[o0 + b, :] = tb.rest_translations[b0 + b, :]
        sc[o0 + b, :] = tb.rest_scales[b0 + b, :]
    t0 = tb.track_start[c]
    s0 = st.track_start[i]
    val = st.scratch[i]
    mask = WINDOW - 1
    for j in range(tb.track_start[c + 1] - t0):
        tj = t0 + j
        sj = s0 + j
        hi = st.next_key[sj]
        lo = max(st.first_key[sj], hi - WINDOW)
        w0 = WINDOW * sj
        # Keys read since the last evaluation get their values (only the window's last WINDOW matter).
        for k in range(max(st.valued[sj], lo), hi):
            _dequantize(tb, tj, st.key_fields[w0 + (k & mask)], st.key_values[w0 + (k & mask)])
        st.valued[sj] = hi
        times = st.key_time[w0 : w0 + WINDOW]
        seg = lo
        for k in range(lo + 1, hi - 1):
            if times[k & mask] <= x:
                seg = k
        n = tb.n_keys[tj]
        rotation = tb.sub_track[tj] == 0
        width = 4 if rotation else 3
        im = ((seg - 1) & mask) if seg > 0 else -1
        ip = ((seg + 2) & mask) if seg + 2 < n else -1
        hermite4(times, st.key_values[w0 : w0 + WINDOW, :width], im, seg & mask, (seg + 1) & mask, ip, x, rotation,
                 val)  # fmt: skip
        bone = o0 + tb.bone[tj]
        if rotation:
            norm = math.sqrt(val[0] * val[0] + val[1] * val[1] + val[2] * val[2] + val[3] * val[3])
            if norm > 0.0:
                x0, y0, z0, w0_ = val[0] / norm, val[1] / norm, val[2] / norm, val[3] / norm
            else:
                x0, y0, z0, w0_ = 0.0, 0.0, 0.0, 1.0
            ref = tb.reference[tj]
            ax, ay, az, aw = ref[0], ref[1], ref[2], ref[3]
            rot[bone, 0] = aw * x0 + ax * w0_ + ay * z0 - az * y0
            rot[bone, 1] = aw * y0 - ax * z0 + ay * w0_ + az * x0
            rot[bone, 2] = aw * z0 + ax * y0 - ay * x0 + az * w0_
            rot[bone, 3] = aw * w0_ - ax * x0 - ay * y0 - az * z0
        elif tb.sub_track[tj] == 1:
            tr[bone, 0], tr[bone, 1], tr[bone, 2] = val[0], val[1], val[2]
        else:
            sc[bone, 0], sc[bone, 1], sc[bone, 2] = val[0], val[1], val[2]


@njit(nogil=True, cache=True)
def _jump_for(tb: ClipTables, c: int, sample: int) -> int:
    """Global index of clip ``c``'s latest jump frame whose window covers ``sample``."""
    g = tb.jump_start[c]
    for h in range(tb.jump_start[c] + 1, tb.jump_start[c + 1]):
        if tb.jump_first_sample[h] <= sample:
            g = h
    return g


@njit(nogil=True, cache=True)
def goto(tb: ClipTables, st: CursorState, i: int, t: float, rot, tr, sc) -> int:
    """Put instance ``i`` at time ``t`` (s; wrapped when it loops, clamped otherwise), moving its cursor
    forward when it can and through a jump frame when it must, and write its pose; returns an error code."""
    c = st.clip[i]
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
    g = _jump_for(tb, c, f)
    # Behind the cursor, or a jump frame ahead of it: restart there (looping wraps through jump frame 0).
    if f + 1 < st.block[i] or tb.jump_block[g] > st.block[i]:
        _reset(tb, st, i, g)
    if f + 1 > st.block[i]:
        err = _forward(tb, st, i, f + 1)
        if err:
            return err
    _evaluate(tb, st, i, x, rot, tr, sc)
    return 0


@njit(nogil=True, cache=True)
def place(tb: ClipTables, st: CursorState, i: int, t: float, rot, tr, sc) -> int:
    """Put a new (or lost) instance ``i`` at jump frame 0, then at time ``t``; returns an error code."""
    _reset(tb, st, i, tb.jump_start[st.clip[i]])
    return goto(tb, st, i, t, rot, tr, sc)


@njit(nogil=True, cache=True)
def advance_range(tb: ClipTables, st: CursorState, dt: float, start: int, stop: int, rot, tr, sc):
    """Advance instances ``start .. stop-1`` by ``dt`` seconds times their speed and write their poses;
    returns ``(error code, instance)``, ``(0, -1)`` when all went well."""
    for i in range(start, stop):
        err = goto(tb, st, i, st.time[i] + dt * st.speed[i], rot, tr, sc)
        if err:
            return err, i
    return 0, -1


@njit(nogil=True, cache=True)
def seek_range(tb: ClipTables, st: CursorState, times: np.ndarray, start: int, stop: int, rot, tr, sc):
    """Put instances ``start .. stop-1`` at ``times[i - start]`` (s) and write their poses; as
    :func:`advance_range`."""
    for i in range(start, stop):
        err = goto(tb, st, i, times[i - start], rot, tr, sc)
        if err:
            return err, i
    return 0, -1


@njit(nogil=True, cache=True)
def sample_sorted(tb: ClipTables, st: CursorState, times: np.ndarray, order: np.ndarray, rot, tr, sc):
    """Pose ``m`` of ``rot (M, B, 4)`` etc. at ``times[m]`` for instance 0, visiting ``order`` (times sorted,
    so the cursor mostly moves forward); returns ``(error code, index)``."""
    for q in range(order.shape[0]):
        m = order[q]
        err = goto(tb, st, 0, times[m], rot[m], tr[m], sc[m])
        if err:
            return err, m
    return 0, -1


def raise_for(err: int, clip: CompressedClip, instance: int) -> None:
    """Raise the stream decoder's error ``err`` for ``instance`` of ``clip`` (nothing when ``err`` is 0)."""
    if err:
        where = f"key stream, playing instance {instance}"
        raise FormatError(_MESSAGES[err], source=clip.source or clip.name or "<compressed clip>", where=where)
