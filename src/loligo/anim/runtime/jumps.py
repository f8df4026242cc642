"""Jump frames: where a seek restarts the stream.

Every jump frame names a block ``B`` (the block two samples before a segment starts, so that ``GRID`` tracks
restart with a segment record) and the stream bit offset of that block, plus for every other track (SPARSE,
BITSQUID) a snapshot of the keys it holds at that point (at most the last four read before ``B``, enough for
any window from sample ``B + 3`` on). Decoding from there fills every window for samples ``>= B + 3``; the
first usable sample of a jump frame is ``B + 3``. Jump 0 is implicit: block 0, bit 0.

Bit layout: count (32 bits); per jump frame: block (32), bit offset (32), then per snapshot track: the index of
its first snapshot key and the number of keys (``bit_length(S)`` and 3 bits), the keys (BITSQUID: as in the
stream; SPARSE: time in ``bit_length(S)`` bits, per component the index above the track's smallest in the
track's range bits), and for SPARSE the segment state after them (the mask of keys still to come, 16 bits,
then per component bits per key and smallest index as in a segment record).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loligo.anim.runtime.bits import HeaderReader
from loligo.anim.runtime.layout import BITSQUID, SEGMENT, TrackLayout

LEAD = 3  # samples after a jump frame's block before every window is filled
SNAPSHOT_KEYS = 4


@dataclass
class JumpFrame:
    """``block`` to restart at, ``bit_offset`` of that block in the stream, and per keyed track ``j``:
    ``first[j]`` (index of its first snapshot key), ``times[j] (n,)`` and ``fields[j] (n, 4)``; for SPARSE
    tracks ``segment[j] = (mask_left, bits (4,), base (4,))``, the segment state after the last snapshot key."""

    block: int
    bit_offset: int
    first: dict[int, int]
    times: dict[int, np.ndarray]
    fields: dict[int, np.ndarray]
    segment: dict[int, tuple[int, np.ndarray, np.ndarray]]

    @property
    def first_sample(self) -> int:
        """The earliest sample whose window this jump frame fills."""
        return 0 if self.block == 0 else self.block + LEAD


def parse_jumps(data: bytes, layout: TrackLayout, stream_bits: int, source: str) -> list[JumpFrame]:
    """Jump frames from their blob (jump 0 first); a :class:`FormatError` for anything inconsistent."""
    r = HeaderReader(data, source, "jump frames")
    snap = layout.snapshot_tracks()
    has_grid = layout.num_tracks > len(snap)
    index_bits = layout.num_samples.bit_length()
    frames = [JumpFrame(0, 0, {}, {}, {}, {})]
    for _ in range(r.bits(32)):
        block, offset = r.bits(32), r.bits(32)
        if not frames[-1].block < block < layout.num_samples or offset > stream_bits or offset < frames[-1].bit_offset:
            raise r.fail(f"jump frame at block {block}, bit {offset}: blocks and offsets must increase inside the clip")
        if has_grid and (block + 2) % SEGMENT:
            raise r.fail(f"jump frame at block {block}: with grid tracks a jump block is 2 before a segment")
        frame = JumpFrame(block, offset, {}, {}, {}, {})
        for j in snap:
            j = int(j)
            first, count = r.bits(index_bits), r.bits(3)
            if count > SNAPSHOT_KEYS or first + count > layout.n_keys[j]:
                raise r.fail(f"track {j}: snapshot of keys {first}..{first + count - 1} does not fit the track")
            keyed = layout.encoding[j] == BITSQUID
            times = np.zeros(count)
            fields = np.zeros((count, 4), dtype=np.int64)
            for i in range(count):
                times[i] = r.bits(int(layout.time_bits[j]) if keyed else index_bits)
                for c in range(layout.n_fields[j]):
                    if keyed:
                        fields[i, c] = r.bits(int(layout.field_bits[j, c]))
                    else:
                        fields[i, c] = layout.qmin[j, c] + r.bits(int(layout.range_bits[j, c]))
            if np.any(np.diff(times) <= 0) or np.any(times > layout.num_samples - 1):
                raise r.fail(f"track {j}: snapshot key times must increase inside the clip")
            if not keyed and count:
                mask = r.bits(SEGMENT)
                bits, base = np.zeros(4, dtype=np.int64), np.zeros(4, dtype=np.int64)
                for c in range(layout.n_fields[j]):
                    bits[c] = r.bits(int(layout.len_bits[j, c]))
                    base[c] = layout.qmin[j, c] + r.bits(int(layout.range_bits[j, c]))
                # Keys still to come lie after the last snapshot key in its segment.
                if np.any(bits > layout.range_bits[j]) or mask & ((2 << int(times[-1]) % SEGMENT) - 1):
                    raise r.fail(f"track {j}: snapshot segment state is inconsistent")
                frame.segment[j] = (mask, bits, base)
            frame.first[j], frame.times[j], frame.fields[j] = first, times, fields
        frames.append(frame)
    return frames


def jump_for(frames: list[JumpFrame], sample: int) -> JumpFrame:
    """The latest jump frame that fills the window of ``sample``."""
    best = frames[0]
    for fr in frames:
        if fr.first_sample <= sample:
            best = fr
    return best
