"""Writing the compiled clip: the track-table header, the key stream in need order, and the jump frames
(the layouts are documented in ``loligo.anim.runtime.layout``, ``.stream`` and ``.jumps``)."""

from __future__ import annotations

import math

import numpy as np

from loligo.anim.clip import TrackKind
from loligo.anim.offline.bitpack import BitWriter, bit_length
from loligo.anim.offline.tracks import Constants, EncodedTrack
from loligo.anim.runtime.formats import BITSQUID_QUAT_BITS, BITSQUID_TIME_BITS, BITSQUID_VECTOR_BITS, REFERENCE_BITS
from loligo.anim.runtime.jumps import LEAD, SNAPSHOT_KEYS
from loligo.anim.runtime.layout import BITSQUID, CONSTANT_LENGTH_BITS, GRID, SEGMENT, SPARSE


def write_header(parents: np.ndarray, kinds: np.ndarray, constants: Constants, tracks: list[EncodedTrack]) -> bytes:
    """The bit-packed track table."""
    w = BitWriter()
    n = parents.shape[0]
    w.add(n, 16)
    w.add(parents + 1, [i.bit_length() for i in range(n)])
    w.add(kinds.ravel(), 2)
    w.add(constants.rotation_bits, 5)
    w.add(constants.translation_code, 16)
    w.add(constants.scale_code, 16)
    for b, s in np.argwhere(kinds == TrackKind.CONSTANT):
        f = constants.fields[(int(b), int(s))]
        if s == 0:
            w.add(f, [2] + [constants.rotation_bits] * 3)
        else:
            for v in f:
                w.signed(int(v), CONSTANT_LENGTH_BITS)
    for t in tracks:
        w.add(t.encoding, 2)
        if t.encoding in (GRID, SPARSE):
            if t.sub_track == 0:
                w.add(int(t.drop_w), 1)
                w.add(t.reference_fields, [2] + [REFERENCE_BITS] * 3)
            w.add(t.step_code, 16)
            qmin = t.fields.min(axis=0)
            for c, rb in enumerate(range_bits(t.fields)):
                w.signed(int(qmin[c]))
                w.add(int(rb), 6)
            if t.encoding == SPARSE:
                w.add(len(t.times), _index_bits(t))
        else:
            w.add(t.fields.shape[0] - 1, 16)
    return w.to_bytes()


def _index_bits(t: EncodedTrack) -> int:
    """Bits of a key index or time: ``bit_length`` of the clip's sample count (the last key is the last sample)."""
    return int(t.times[-1] + 1).bit_length()


def range_bits(q: np.ndarray) -> np.ndarray:
    """Bits of each component's index range over a GRID track ``q (S, C)``; at least 1 for the first, so
    that every segment record takes bits and a file's sample count is bounded by its stream's size."""
    rbits = bit_length(q.max(axis=0) - q.min(axis=0))
    rbits[0] = max(rbits[0], 1)
    return rbits


def _key_widths(t: EncodedTrack) -> list[int]:
    if t.sub_track == 0:
        return [BITSQUID_TIME_BITS, 2] + [BITSQUID_QUAT_BITS] * 3
    return [BITSQUID_TIME_BITS] + [BITSQUID_VECTOR_BITS] * 3


def _need_blocks(times: np.ndarray) -> np.ndarray:
    """Block of every key: key k is needed when time reaches t_{k-2} (keys 0, 1, 2 at the start)."""
    need = np.zeros(times.shape[0], dtype=np.int64)
    need[3:] = times[1:-2]
    return need


def _keyed_records(t: EncodedTrack) -> tuple[np.ndarray, np.ndarray]:
    """Values and widths ``(n, F)`` of a keyed track's key records."""
    values = np.concatenate((t.times[:, None], t.fields[:, : len(_key_widths(t)) - 1]), axis=1)
    return values, np.broadcast_to(np.array(_key_widths(t)), values.shape)


def _grid_records(t: EncodedTrack) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fields of a GRID track in stream order: values, widths and the block of each."""
    q = t.fields
    n, c = q.shape
    qmin = q.min(axis=0)
    rbits = range_bits(q)
    lbits = bit_length(rbits)
    seg = np.arange(n) // SEGMENT
    n_seg = int(seg[-1]) + 1
    lo = np.array([q[s * SEGMENT : (s + 1) * SEGMENT].min(axis=0) for s in range(n_seg)])
    bits = bit_length(np.array([q[s * SEGMENT : (s + 1) * SEGMENT].max(axis=0) for s in range(n_seg)]) - lo)
    range_vals = np.stack((bits, lo - qmin), axis=2).reshape(n_seg, 2 * c)
    range_wids = np.broadcast_to(np.stack((lbits, rbits), axis=1).reshape(1, 2 * c), range_vals.shape)
    key_vals = q - lo[seg]
    key_wids = bits[seg]
    need = _need_blocks(np.arange(n))
    vals, wids, blocks = [], [], []
    for s in range(n_seg):
        keys = slice(s * SEGMENT, min((s + 1) * SEGMENT, n))
        vals += [range_vals[s], key_vals[keys].ravel()]
        wids += [range_wids[s], key_wids[keys].ravel()]
        blocks += [np.full(2 * c, need[s * SEGMENT]), np.repeat(need[keys], c)]
    return np.concatenate(vals), np.concatenate(wids), np.concatenate(blocks)


def _sparse_segments(t: EncodedTrack) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per segment of a SPARSE track: key mask, smallest index ``(n_seg, C)``, bits per key ``(n_seg, C)``, and
    the segment of every key."""
    q, times = t.fields, t.times
    seg = times // SEGMENT
    n_seg = int(seg[-1]) + 1
    mask = np.zeros(n_seg, dtype=np.int64)
    np.add.at(mask, seg, 1 << (times % SEGMENT))
    lo = np.zeros((n_seg, q.shape[1]), dtype=np.int64)
    hi = np.zeros_like(lo)
    for s in np.unique(seg):
        lo[s], hi[s] = q[seg == s].min(axis=0), q[seg == s].max(axis=0)
    return mask, lo, bit_length(hi - lo), seg


def sparse_bits(t: EncodedTrack) -> int:
    """Stream bits of a SPARSE track: segment masks, ranges of the non-empty segments, keys."""
    mask, _lo, bits, seg = _sparse_segments(t)
    rbits = range_bits(t.fields)
    ranges = int(np.count_nonzero(mask)) * int((bit_length(rbits) + rbits).sum())
    return SEGMENT * len(mask) + ranges + int(bits[seg].sum())


def _sparse_records(t: EncodedTrack) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fields of a SPARSE track in stream order: values, widths and the block of each."""
    q = t.fields
    qmin, rbits = q.min(axis=0), range_bits(q)
    lbits = bit_length(rbits)
    mask, lo, bits, seg = _sparse_segments(t)
    need = _need_blocks(t.times)
    vals, wids, blocks = [], [], []
    for s in range(len(mask)):
        # A segment's record travels with the next key at or after it.
        anchor = int(np.searchsorted(seg, s))
        rec_v, rec_w = [mask[s]], [SEGMENT]
        if mask[s]:
            rec_v += list(np.stack((bits[s], lo[s] - qmin), axis=1).ravel())
            rec_w += list(np.stack((lbits, rbits), axis=1).ravel())
        vals.append(np.array(rec_v))
        wids.append(np.array(rec_w))
        blocks.append(np.full(len(rec_v), need[anchor]))
        keys = np.flatnonzero(seg == s)
        vals.append((q[keys] - lo[s]).ravel())
        wids.append(np.broadcast_to(bits[s], (len(keys), q.shape[1])).ravel())
        blocks.append(np.repeat(need[keys], q.shape[1]))
    return np.concatenate(vals), np.concatenate(wids), np.concatenate(blocks)


def write_stream(tracks: list[EncodedTrack]) -> tuple[bytes, int, np.ndarray, np.ndarray]:
    """The key stream; returns ``(bytes, bits, block of each field, bit offset of each field)`` in stream order."""
    vals, wids, blocks, owner = [], [], [], []
    for j, t in enumerate(tracks):
        if t.encoding == GRID:
            v, w, b = _grid_records(t)
        elif t.encoding == SPARSE:
            v, w, b = _sparse_records(t)
        else:
            rv, rw = _keyed_records(t)
            v, w = rv.ravel(), rw.ravel()
            b = np.repeat(_need_blocks(t.times), rv.shape[1])
        vals.append(v)
        wids.append(w)
        blocks.append(b)
        owner.append(np.full(v.shape[0], j))
    if not vals:
        return b"", 0, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    block = np.concatenate(blocks)
    # Stable: each track's fields keep their own order inside a block.
    order = np.argsort(block * len(tracks) + np.concatenate(owner), kind="stable")
    v, w = np.concatenate(vals)[order], np.concatenate(wids)[order]
    writer = BitWriter()
    writer.add(v, w)
    offsets = np.concatenate(([0], np.cumsum(w)[:-1]))
    return writer.to_bytes(), writer.nbits, block[order], offsets


def jump_blocks(num_samples: int, sample_rate: float, interval: float) -> list[int]:
    """Blocks of the jump frames: every ``interval`` seconds rounded down to whole segments (at least one)."""
    every = max(1, math.floor(interval * sample_rate / SEGMENT))
    blocks = [SEGMENT * s - 2 for s in range(every, num_samples // SEGMENT + 1, every)]
    return [b for b in blocks if b + LEAD <= num_samples - 1]


def write_jumps(
    tracks: list[EncodedTrack], num_samples: int, sample_rate: float, interval: float, blocks: np.ndarray,
    offsets: np.ndarray, total_bits: int,
) -> bytes:  # fmt: skip
    """Jump frames every ``interval`` seconds (rounded down to whole segments, at least one)."""
    blocks_of_jumps = jump_blocks(num_samples, sample_rate, interval) if tracks else []
    w = BitWriter()
    w.add(len(blocks_of_jumps), 32)
    for jb in blocks_of_jumps:
        i = int(np.searchsorted(blocks, jb, side="left"))
        w.add(jb, 32)
        w.add(int(offsets[i]) if i < len(offsets) else total_bits, 32)
        for t in tracks:
            if t.encoding != GRID:
                _snapshot(w, t, jb)
    return w.to_bytes()


def _snapshot(w: BitWriter, t: EncodedTrack, block: int) -> None:
    """The keys a track holds when a cursor reaches ``block`` (and, SPARSE, its segment state)."""
    need = _need_blocks(t.times)
    k = int(np.searchsorted(need, block, side="left"))
    first = max(0, k - SNAPSHOT_KEYS)
    index_bits = _index_bits(t)
    w.add(first, index_bits)
    w.add(k - first, 3)
    if t.encoding == BITSQUID:
        rv, rw = _keyed_records(t)
        w.add(rv[first:k], rw[first:k])
        return
    qmin, rbits = t.fields.min(axis=0), range_bits(t.fields)
    for i in range(first, k):
        w.add(int(t.times[i]), index_bits)
        w.add(t.fields[i] - qmin, rbits)
    if k > first:
        mask, lo, bits, seg = _sparse_segments(t)
        s, low = int(seg[k - 1]), int(t.times[k - 1] % SEGMENT)
        w.add(int(mask[s]) & ~((2 << low) - 1), SEGMENT)
        w.add(np.stack((bits[s], lo[s] - qmin), axis=1).ravel(), np.stack((bit_length(rbits), rbits), axis=1).ravel())
