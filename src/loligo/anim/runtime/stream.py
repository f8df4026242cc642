"""The key stream: every curve point of every animated track, in the order playback needs them.

The stream is a sequence of blocks, one per sample ``f = 0 .. S-1``. Key ``k`` of a track is needed when time
reaches ``t_{k-2}`` (the 4-point segment ``k-2 .. k-1`` reads ``D_{k-3} .. D_k``), so block ``f`` holds, track
by track in table order, every key whose ``t_{k-2}`` is ``f`` (block 0: keys 0, 1 and 2). The track of a
record is implied by that order: a decoder that knows where each track is knows which tracks have a key in
the block, so no index is spent per key. A ``GRID`` track's key ``k`` with ``k % 16 == 0`` is preceded by its
segment record (per component: bits per key, then the segment's smallest index relative to the track's).
A ``SPARSE`` track has keys on some samples only: before its next key come the records of the segments up to
the one holding it, each a 16-bit mask of the segment's samples that are keys, then (if any) its range.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from loligo.anim.runtime.bits import read_bits
from loligo.anim.runtime.layout import BITSQUID, GRID, SEGMENT, SPARSE, TrackLayout
from loligo.errors import FormatError

ERR_TRUNCATED = 1
ERR_TIME = 2
ERR_SEGMENT = 3
_MESSAGES = {
    ERR_TRUNCATED: "the stream ends before every key is read",
    ERR_TIME: "key times must start at 0, increase, and end at the last sample",
    ERR_SEGMENT: "a segment asks for more bits per key than the track's range has",
}


@njit(nogil=True, cache=True)
def _bits(stream, pos, width):
    """:func:`read_bits` at an unsigned position: Numba then indexes the buffer without its negative-index
    fix-up, so LLVM merges the eight byte loads into one (about half the cost of a key)."""
    return read_bits(stream, np.uint64(pos), width)


@njit(nogil=True, cache=True)
def _read_range(stream, nbits, pos, j, n_fields, len_bits, range_bits, qmin, seg_bits, seg_base):
    """A segment's range record (per component: bits per key, smallest index); returns ``(pos, error code)``."""
    for c in range(n_fields[j]):
        if pos + len_bits[j, c] + range_bits[j, c] > nbits:
            return pos, ERR_TRUNCATED
        b = _bits(stream, pos, len_bits[j, c])
        pos += len_bits[j, c]
        if b > range_bits[j, c]:
            return pos, ERR_SEGMENT
        seg_bits[j, c] = b
        seg_base[j, c] = qmin[j, c] + _bits(stream, pos, range_bits[j, c])
        pos += range_bits[j, c]
    return pos, 0


@njit(nogil=True, cache=True)
def decode_blocks(
    stream, nbits, pos, first_block, end_block, encoding, n_keys, key_offset, n_fields, time_bits, field_bits,
    len_bits, range_bits, qmin, num_samples, next_key, seg_bits, seg_base, cur_seg, mask_left, key_time,
    key_fields, bits_used, window=0,
):  # fmt: skip
    """Read blocks ``first_block .. end_block-1`` starting at bit ``pos``; returns ``(pos, error code)``.

    Keys land in ``key_time (K,)`` (samples) and ``key_fields (K, 4)`` (quantized fields) at
    ``key_offset[j] + k``; ``next_key``, ``seg_bits``, ``seg_base`` and (SPARSE) ``cur_seg``, ``mask_left``
    carry each track's place between calls; ``bits_used (T, 2)`` accumulates record and key bits per track.
    ``window`` (a power of two, 0 for none) keeps only each track's last ``window`` keys, key ``k`` at
    ``key_offset[j] + k % window``: the active window of a playback cursor (4 is enough for any segment).
    """
    n_seg = (num_samples + SEGMENT - 1) // SEGMENT
    slot = window - 1 if window else -1  # k & slot: the key's place in the track's rows
    for f in range(first_block, end_block):
        for j in range(encoding.shape[0]):
            off = key_offset[j]
            enc = encoding[j]
            if enc == GRID:  # key times are the indices: the keys up to f + 2 (block 0: 0, 1, 2; then one per block)
                k = next_key[j]
                while k < n_keys[j] and k <= f + 2:
                    start = pos
                    if k % SEGMENT == 0:
                        pos, err = _read_range(stream, nbits, pos, j, n_fields, len_bits, range_bits, qmin, seg_bits,
                                               seg_base)  # fmt: skip
                        if err:
                            next_key[j] = k
                            return pos, err
                        bits_used[j, 0] += pos - start
                        start = pos
                    row = np.uint64(off + (k & slot))
                    key_time[row] = k
                    for c in range(n_fields[j]):
                        if pos + seg_bits[j, c] > nbits:
                            next_key[j] = k
                            return pos, ERR_TRUNCATED
                        key_fields[row, c] = seg_base[j, c] + _bits(stream, pos, seg_bits[j, c])
                        pos += seg_bits[j, c]
                    bits_used[j, 1] += pos - start
                    k += 1
                next_key[j] = k
                continue
            while next_key[j] < n_keys[j]:
                k = next_key[j]
                # SPARSE and BITSQUID key times come from the key read two before.
                if k > 2 and key_time[off + ((k - 2) & slot)] > f:
                    break
                start = pos
                if enc == SPARSE:
                    # Segment records (a 16-bit key mask, then the range if any key) come right before the next key.
                    while mask_left[j] == 0:
                        if cur_seg[j] + 1 >= n_seg or pos + SEGMENT > nbits:
                            return pos, ERR_TRUNCATED
                        cur_seg[j] += 1
                        mask = _bits(stream, pos, SEGMENT)
                        pos += SEGMENT
                        if mask:
                            pos, err = _read_range(stream, nbits, pos, j, n_fields, len_bits, range_bits, qmin,
                                                   seg_bits, seg_base)  # fmt: skip
                            if err:
                                return pos, err
                        mask_left[j] = mask
                    bits_used[j, 0] += pos - start
                    start = pos
                    low = 0
                    while not (mask_left[j] >> low) & 1:
                        low += 1
                    mask_left[j] &= mask_left[j] - 1
                    t = cur_seg[j] * SEGMENT + low
                else:
                    need = time_bits[j]
                    for c in range(n_fields[j]):
                        need += field_bits[j, c]
                    if pos + need > nbits:
                        return pos, ERR_TRUNCATED
                    t = _bits(stream, pos, time_bits[j])
                    pos += time_bits[j]
                if (k == 0 and t != 0) or (k > 0 and t <= key_time[off + ((k - 1) & slot)]) or t > num_samples - 1:
                    return pos, ERR_TIME
                if k == n_keys[j] - 1 and t != num_samples - 1:
                    return pos, ERR_TIME
                key_time[off + (k & slot)] = t
                if enc == BITSQUID:
                    for c in range(n_fields[j]):
                        key_fields[off + (k & slot), c] = _bits(stream, pos, field_bits[j, c])
                        pos += field_bits[j, c]
                else:
                    for c in range(n_fields[j]):
                        if pos + seg_bits[j, c] > nbits:
                            return pos, ERR_TRUNCATED
                        key_fields[off + (k & slot), c] = seg_base[j, c] + _bits(stream, pos, seg_bits[j, c])
                        pos += seg_bits[j, c]
                bits_used[j, 1] += pos - start
                next_key[j] = k + 1
    return pos, 0


class StreamState:
    """A decoder's place in the stream: per-track next key and segment range, and the keys read so far."""

    def __init__(self, layout: TrackLayout) -> None:
        t = layout.num_tracks
        self.layout = layout
        self.key_offset = layout.key_offset
        total = int(self.key_offset[-1])
        self.next_key = np.zeros(t, dtype=np.int64)
        self.seg_bits = np.zeros((t, 4), dtype=np.int64)
        self.seg_base = np.zeros((t, 4), dtype=np.int64)
        self.cur_seg = np.full(t, -1, dtype=np.int64)
        self.mask_left = np.zeros(t, dtype=np.int64)
        self.key_time = np.zeros(total)
        self.key_fields = np.zeros((total, 4), dtype=np.int64)
        self.bits_used = np.zeros((t, 2), dtype=np.int64)
        self.first_key = np.zeros(t, dtype=np.int64)  # the earliest key this state holds, per track

    def run(self, stream: np.ndarray, nbits: int, pos: int, first_block: int, end_block: int, source: str) -> int:
        """Decode blocks ``first_block .. end_block-1`` from bit ``pos``; returns the bit position after them."""
        lay = self.layout
        pos, err = decode_blocks(
            stream, nbits, pos, first_block, end_block, lay.encoding, lay.n_keys, self.key_offset, lay.n_fields,
            lay.time_bits, lay.field_bits, lay.len_bits, lay.range_bits, lay.qmin, lay.num_samples, self.next_key,
            self.seg_bits, self.seg_base, self.cur_seg, self.mask_left, self.key_time, self.key_fields, self.bits_used,
        )  # fmt: skip
        if err:
            raise FormatError(_MESSAGES[err], source=source, where=f"key stream bit {pos}")
        return pos

    def check_complete(self, source: str) -> None:
        """Raise unless every key of every track has been read."""
        short = np.flatnonzero(self.next_key < self.layout.n_keys)
        if len(short):
            raise FormatError(f"track {short[0]} is missing keys at the end of the stream", source=source)
