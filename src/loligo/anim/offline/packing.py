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
from loligo.anim.runtime.layout import BITSQUID, CONSTANT_LENGTH_BITS, GRID, SEGMENT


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
        if t.encoding == GRID:
            if t.sub_track == 0:
                w.add(int(t.drop_w), 1)
                w.add(t.reference_fields, [2] + [REFERENCE_BITS] * 3)
            w.add(t.step_code, 16)
            qmin = t.fields.min(axis=0)
            for c, rb in enumerate(range_bits(t.fields)):
                w.signed(int(qmin[c]))
                w.add(int(rb), 6)
        else:
            w.add(t.fields.shape[0] - 1, 16)
    return w.to_bytes()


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


def write_stream(tracks: list[EncodedTrack]) -> tuple[bytes, int, np.ndarray, np.ndarray]:
    """The key stream; returns ``(bytes, bits, block of each field, bit offset of each field)`` in stream order."""
    vals, wids, blocks, owner = [], [], [], []
    for j, t in enumerate(tracks):
        if t.encoding == GRID:
            v, w, b = _grid_records(t)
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


def write_jumps(
    tracks: list[EncodedTrack], num_samples: int, sample_rate: float, interval: float, blocks: np.ndarray,
    offsets: np.ndarray, total_bits: int,
) -> bytes:  # fmt: skip
    """Jump frames every ``interval`` seconds (rounded down to whole segments, at least one)."""
    every = max(1, math.floor(interval * sample_rate / SEGMENT))
    jump_blocks = [SEGMENT * s - 2 for s in range(every, num_samples // SEGMENT + 1, every)]
    jump_blocks = [b for b in jump_blocks if b + LEAD <= num_samples - 1] if tracks else []
    w = BitWriter()
    w.add(len(jump_blocks), 32)
    for jb in jump_blocks:
        i = int(np.searchsorted(blocks, jb, side="left"))
        w.add(jb, 32)
        w.add(int(offsets[i]) if i < len(offsets) else total_bits, 32)
        for t in tracks:
            if t.encoding != BITSQUID:
                continue
            need = _need_blocks(t.times)
            k = int(np.searchsorted(need, jb, side="left"))
            first = max(0, k - SNAPSHOT_KEYS)
            w.add(first, 16)
            w.add(k - first, 3)
            rv, rw = _keyed_records(t)
            w.add(rv[first:k], rw[first:k])
    return w.to_bytes()
