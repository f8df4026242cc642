"""The playback job: move a range of instances through their clips and write their local poses.

A job (as in ozz-animation) is its inputs and caller-owned outputs, checked by :meth:`PlaybackJob.validate`: the
read-only :class:`~loligo.anim.runtime.tables.ClipTables`, the frame-to-frame context
(:class:`~loligo.anim.runtime.cursor.CursorState`) and the pose rows it writes. Its entry points move the
instances: :meth:`~PlaybackJob.advance` by a time step, :meth:`~PlaybackJob.seek` (and :meth:`~PlaybackJob.place`,
for a context not yet valid) to given times, :meth:`~PlaybackJob.sample` one instance at many times. Each is one
Numba kernel (``nogil``: threads run disjoint ranges at once) whose body is the steps below, each an inlined
helper: the target time, the jump frame to restart at, reading the stream forward, then per track dequantizing
the window's new keys and evaluating its Hermite segment.

The kernels take the tables' and the context's arrays flat (``*arrays``): Numba types a tuple argument in
Python on every call, but each array on its fast path; and they are compiled without reference counting
(:data:`loligo.numba_options.KERNEL_OPTIONS`: they allocate nothing, their slices are views of arrays the
caller holds).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit

from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.cursor import CursorState, Pose, raise_for
from loligo.anim.runtime.formats import (
    BITSQUID_QUAT_BITS,
    BITSQUID_VECTOR_RANGE,
    BITSQUID_VECTOR_SPAN,
    BITSQUID_VECTOR_TOP,
)
from loligo.anim.runtime.hermite import segment_weights, unit_segment_weights
from loligo.anim.runtime.layout import BITSQUID, GRID, MAX_FIELDS, SEGMENT, SPARSE
from loligo.anim.runtime.stream import decode_blocks
from loligo.anim.runtime.tables import WINDOW, ClipTables
from loligo.math.kernels import dequantize_range, qmul, qnormalize, smallest_three_row, unit_remainder
from loligo.numba_options import KERNEL_OPTIONS

INLINES = (
    "loligo.math.kernels",
    "loligo.anim.runtime.stream",
    "loligo.anim.runtime.bits",
    "loligo.anim.runtime.hermite",
    "loligo.anim.runtime.layout",
    "loligo.anim.runtime.formats",
    "loligo.anim.runtime.tables",
    "loligo.anim.runtime.cursor",
)
INLINES_DIGEST = "c7cb0893719c0f34"  # loligo.numba_options.sources_digest(INLINES): a test asks for the new value

_QUAT_TOP = float((1 << BITSQUID_QUAT_BITS) - 1)
_MASK = WINDOW - 1
_TABLE_FIELDS = len(ClipTables._fields)
_INLINE = {"inline": "always"}


@njit(**_INLINE)
def target_time(tb, st, i, c, t):
    """Where instance ``i`` of clip ``c`` goes for time ``t`` (wrapped when it loops, clamped otherwise): stores
    the time, returns ``(x, f)``, the place in samples and its sample."""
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
    return x, int(math.floor(x))


@njit(**_INLINE)
def latest_jump_frame(tb, c, f):
    """The latest jump frame of clip ``c`` whose windows cover sample ``f``."""
    g = tb.jump_start[c]
    for h in range(g + 1, tb.jump_start[c + 1]):
        if tb.jump_first_sample[h] <= f:
            g = h
    return g


@njit(**_INLINE)
def restart_at_jump(tb, st, i, c, g, s0):
    """Put instance ``i``'s cursor at jump frame ``g``: every track's decoder place and window from its snapshot."""
    t0, t1 = tb.track_start[c], tb.track_start[c + 1]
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
                w = WINDOW * sj + ((first + p) & _MASK)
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


@njit(**_INLINE)
def read_forward(tb, st, i, c, f, s0):
    """Read the stream from instance ``i``'s cursor up to block ``f`` into its window; returns the decoder's
    error code (0: all went well)."""
    t0, t1 = tb.track_start[c], tb.track_start[c + 1]
    s1 = s0 + t1 - t0
    pos, err = decode_blocks(
        tb.stream[tb.stream_start[c] : tb.stream_start[c + 1]], tb.stream_bits[c], st.pos[i], st.block[i],
        f + 1, tb.encoding[t0:t1], tb.n_keys[t0:t1], tb.window_offset, tb.n_fields[t0:t1],
        tb.time_bits[t0:t1], tb.field_bits[t0:t1], tb.len_bits[t0:t1], tb.range_bits[t0:t1],
        tb.qmin[t0:t1], tb.num_samples[c], st.next_key[s0:s1], st.seg_bits[s0:s1], st.seg_base[s0:s1],
        st.cur_seg[s0:s1], st.mask_left[s0:s1], st.key_time[WINDOW * s0 : WINDOW * s1],
        st.key_fields[WINDOW * s0 : WINDOW * s1], st.bits_used[s0:s1], WINDOW,
    )  # fmt: skip
    st.pos[i] = pos
    st.block[i] = -1 if err else f + 1  # -1: the window is not usable, the next move restarts at a jump frame
    return err


@njit(**_INLINE)
def write_rest_pose(tb, c, o0, rot, tr, sc):
    """The default and constant sub-tracks of clip ``c`` into pose rows ``o0 ..``."""
    b0 = tb.bone_start[c]
    for b in range(tb.bone_start[c + 1] - b0):
        for k in range(4):
            rot[o0 + b, k] = tb.rest_rotations[b0 + b, k]
        for k in range(3):
            tr[o0 + b, k] = tb.rest_translations[b0 + b, k]
            sc[o0 + b, k] = tb.rest_scales[b0 + b, k]


@njit(**_INLINE)
def dequantize_window(tb, st, tj, sj, w0, lo, hi):
    """Values of the window keys of track ``tj`` (instance track ``sj``, window rows from ``w0``) read since the
    last evaluation, as :func:`loligo.anim.runtime.decode.key_values` gives them (only the last ``WINDOW``)."""
    rotation = tb.sub_track[tj] == 0
    for k in range(max(st.valued[sj], lo), hi):
        r = w0 + np.uint64(k & _MASK)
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


@njit(**_INLINE)
def hemisphere_weights(kv, rm, r0, r1, rp, wm, wb, wp):
    """The weights of a rotation segment with its neighbours brought into the hemisphere of ``D_i`` (as
    :func:`loligo.anim.runtime.hermite.hermite4` does)."""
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
    return wm, wb, wp


@njit(**_INLINE)
def write_track(tb, tj, row, val, rot, tr, sc):
    """Track ``tj``'s curve value ``val`` into pose row ``row``: rotations normalised (a zero quaternion is the
    identity) and turned by the track's reference."""
    if tb.sub_track[tj] == 0:
        qx, qy, qz, qw = qnormalize(val[0], val[1], val[2], val[3])
        ax, ay, az, aw = tb.reference[tj, 0], tb.reference[tj, 1], tb.reference[tj, 2], tb.reference[tj, 3]
        rot[row, 0], rot[row, 1], rot[row, 2], rot[row, 3] = qmul(ax, ay, az, aw, qx, qy, qz, qw)
    elif tb.sub_track[tj] == 1:
        tr[row, 0], tr[row, 1], tr[row, 2] = val[0], val[1], val[2]
    else:
        sc[row, 0], sc[row, 1], sc[row, 2] = val[0], val[1], val[2]


@njit(**_INLINE)
def evaluate_tracks(tb, st, i, c, x, o0, rot, tr, sc):
    """Every animated track's Hermite segment at ``x`` (samples) from instance ``i``'s window, into rows ``o0 ..``.

    GRID tracks have keys one sample apart, so every GRID track of the instance is on the same segment with the
    same key count: they share one division-free set of weights. Rows are unsigned: Numba then indexes without
    its negative-index fix-up (a compare and a select per access), about 5 % of the kernel."""
    t0, t1 = tb.track_start[c], tb.track_start[c + 1]
    s0 = st.track_start[i]
    val = st.scratch[i]
    kt = st.key_time
    kv = st.key_values
    grid_seg = -1
    gm = ga = gb = gp = 0.0
    for j in range(t1 - t0):
        tj = np.uint64(t0 + j)
        sj = np.uint64(s0 + j)
        w0 = np.uint64(WINDOW) * sj
        hi = st.next_key[sj]
        lo = max(st.first_key[sj], hi - WINDOW)
        dequantize_window(tb, st, tj, sj, w0, lo, hi)
        seg = lo
        for k in range(lo + 1, hi - 1):
            if kt[w0 + np.uint64(k & _MASK)] <= x:
                seg = k
        has_m = seg > 0
        has_p = seg + 2 < tb.n_keys[tj]
        rm = w0 + np.uint64((seg - 1) & _MASK)
        r0 = w0 + np.uint64(seg & _MASK)
        r1 = w0 + np.uint64((seg + 1) & _MASK)
        rp = w0 + np.uint64((seg + 2) & _MASK)
        if tb.encoding[tj] == GRID:
            if seg != grid_seg:
                grid_seg = seg
                gm, ga, gb, gp = unit_segment_weights(x - seg, has_m, has_p)
            wm, wa, wb, wp = gm, ga, gb, gp
        else:
            wm, wa, wb, wp = segment_weights(kt[rm], kt[r0], kt[r1], kt[rp], x, has_m, has_p)
        if tb.sub_track[tj] == 0:
            wm, wb, wp = hemisphere_weights(kv, rm, r0, r1, rp, wm, wb, wp)
        for e in range(4):
            v = wa * kv[r0, e] + wb * kv[r1, e]
            if has_m:
                v += wm * kv[rm, e]
            if has_p:
                v += wp * kv[rp, e]
            val[e] = v
        write_track(tb, tj, np.uint64(o0 + tb.bone[tj]), val, rot, tr, sc)


@njit(**_INLINE)
def move(tb, st, i, t, o0, fresh, rest, rot, tr, sc):
    """Move instance ``i`` to time ``t`` and write its pose into rows ``o0 ..``; returns the decoder's error code.

    ``fresh``: its context is not valid yet (start from the jump frame). ``rest``: write the rest pose on every
    move, not only when the instance restarts at a jump frame."""
    c = st.clip[i]
    x, f = target_time(tb, st, i, c, t)
    g = latest_jump_frame(tb, c, f)
    # Behind the cursor or a jump frame ahead of it: restart at the jump frame (looping wraps through 0).
    restart = fresh or f + 1 < st.block[i] or tb.jump_block[g] > st.block[i]
    if restart:
        restart_at_jump(tb, st, i, c, g, st.track_start[i])
    if f + 1 > st.block[i]:
        err = read_forward(tb, st, i, c, f, st.track_start[i])
        if err:
            return err
    if rest or restart:  # rows that only a restart or another writer can have changed
        write_rest_pose(tb, c, o0, rot, tr, sc)
    evaluate_tracks(tb, st, i, c, x, o0, rot, tr, sc)
    return 0


@njit(**KERNEL_OPTIONS)
def advance_kernel(start, stop, dt, rest, rot, tr, sc, *arrays):
    """Instances ``start .. stop-1`` forward by ``dt`` s times their speeds; returns ``(error code, instance)``,
    ``(0, -1)`` when all went well."""
    tb = ClipTables(*arrays[:_TABLE_FIELDS])
    st = CursorState(*arrays[_TABLE_FIELDS:])
    for i in range(start, stop):
        err = move(tb, st, i, st.time[i] + dt * st.speed[i], st.bone_start[i], False, rest, rot, tr, sc)
        if err:
            return err, i
    return 0, -1


@njit(**KERNEL_OPTIONS)
def seek_kernel(start, stop, times, fresh, rest, rot, tr, sc, *arrays):
    """Instance ``i`` of ``start .. stop-1`` to ``times[i - start]`` s (``fresh``: from its jump frame)."""
    tb = ClipTables(*arrays[:_TABLE_FIELDS])
    st = CursorState(*arrays[_TABLE_FIELDS:])
    for i in range(start, stop):
        err = move(tb, st, i, times[i - start], st.bone_start[i], fresh, rest, rot, tr, sc)
        if err:
            return err, i
    return 0, -1


@njit(**KERNEL_OPTIONS)
def sample_kernel(instance, times, order, rot, tr, sc, *arrays):
    """``instance`` (placed again from its jump frame) at ``times[order[q]]`` for every ``q``, pose
    ``m = order[q]`` into rows ``m * B ..`` (``B`` bones of its clip)."""
    tb = ClipTables(*arrays[:_TABLE_FIELDS])
    st = CursorState(*arrays[_TABLE_FIELDS:])
    c = st.clip[instance]
    bones = tb.bone_start[c + 1] - tb.bone_start[c]
    for q in range(order.shape[0]):
        m = order[q]
        err = move(tb, st, instance, times[m], m * bones, q == 0, True, rot, tr, sc)
        if err:
            return err, instance
    return 0, -1


def sample_times(
    tables: ClipTables, context: CursorState, times: np.ndarray, out: Pose, instance: int = 0
) -> tuple[int, int]:
    """Poses of ``instance`` of ``context`` at ``times (M,)`` float64 s into rows ``out (M * B, 4|3|3)``, pose ``m``
    in rows ``m * B ..``; returns ``(error code, instance)``. The times are visited in increasing order, so the
    cursor mostly reads forward; different instances may be sampled on different threads at once."""
    order = np.argsort(times, kind="stable").astype(np.int64)
    return sample_kernel(instance, times, order, *out, *tables, *context)


@dataclass
class PlaybackJob:
    """Playback of the instances of ``context`` (a :class:`CursorState` over ``tables``), writing their local
    poses into ``output``: rotations ``(R, 4)``, translations and scales ``(R, 3)``, float32 or float64,
    C-contiguous, owned by the caller; instance ``i`` writes rows ``context.bone_start[i] ..``.

    ``rest=False``: the rows of default and constant sub-tracks are written only when an instance is placed or
    restarts at a jump frame (for outputs no one else writes). ``clips`` (the clips of ``tables``, in order)
    name the clip in an error. Call :meth:`validate` once after building or changing the job; the entry points
    do not check again (they run once per frame per range)."""

    tables: ClipTables
    context: CursorState
    output: Pose
    clips: Sequence[CompressedClip]
    rest: bool = True

    def validate(self) -> PlaybackJob:
        """Raise ``ValueError`` unless the tables, the context and the output fit together; returns the job."""
        tb, st = self.tables, self.context
        n = st.clip.shape[0]
        if len(self.clips) != tb.num_samples.shape[0]:
            raise ValueError(
                f"clips: expected the {tb.num_samples.shape[0]} clips of the tables, got {len(self.clips)}"
            )
        if n and not (st.clip.min() >= 0 and st.clip.max() < len(self.clips)):
            raise ValueError("context: a clip index is outside the tables")
        rows = int(st.bone_start[-1]) if n else 0
        for a, width, what in zip(self.output, (4, 3, 3), ("rotations", "translations", "scales"), strict=True):
            if not isinstance(a, np.ndarray) or a.ndim != 2 or a.shape[1] != width or a.shape[0] < rows:
                raise ValueError(f"output {what}: expected an array of shape (at least {rows}, {width})")
            if a.dtype not in (np.float32, np.float64) or not a.flags.c_contiguous or not a.flags.writeable:
                raise ValueError(f"output {what}: expected a writeable C-contiguous float32 or float64 array")
        return self

    def _range(self, start: int, stop: int | None) -> tuple[int, int]:
        n = self.context.clip.shape[0]
        stop = n if stop is None else stop
        if not 0 <= start <= stop <= n:
            raise IndexError(f"instance range {start}..{stop} outside 0..{n}")
        return start, stop

    def _raise(self, err: int, i: int) -> None:
        raise_for(err, self.clips[int(self.context.clip[i])], i)

    def advance(self, dt: float, start: int = 0, stop: int | None = None) -> None:
        """Instances ``start .. stop-1`` forward by ``dt`` seconds times their speeds (a negative move seeks)."""
        start, stop = self._range(start, stop)
        err, i = advance_kernel(start, stop, float(dt), self.rest, *self.output, *self.tables, *self.context)
        if err:
            self._raise(err, i)

    def seek(self, times: np.ndarray, start: int = 0, stop: int | None = None, *, fresh: bool = False) -> None:
        """Instances ``start .. stop-1`` to ``times (stop - start,)`` float64 seconds (wrapped or clamped by their
        loop modes); ``fresh``: their context is not valid yet (newly built: every row is written)."""
        start, stop = self._range(start, stop)
        if times.shape != (stop - start,) or times.dtype != np.float64:
            raise ValueError(f"times: expected float64 of shape ({stop - start},), got {times.dtype} {times.shape}")
        rest = self.rest or fresh
        err, i = seek_kernel(start, stop, times, fresh, rest, *self.output, *self.tables, *self.context)
        if err:
            self._raise(err, i)

    def place(self, start: int = 0, stop: int | None = None) -> None:
        """Instances ``start .. stop-1`` (a context not yet valid) at their context's times."""
        start, stop = self._range(start, stop)
        self.seek(self.context.time[start:stop].copy(), start, stop, fresh=True)

    def sample(self, times: np.ndarray, instance: int = 0) -> None:
        """Poses of ``instance`` at ``times (M,)`` float64 s, pose ``m`` into rows ``m * B ..`` (see
        :func:`sample_times`)."""
        self._range(instance, instance + 1)
        err, i = sample_times(self.tables, self.context, times, self.output, instance)
        if err:
            self._raise(err, i)
