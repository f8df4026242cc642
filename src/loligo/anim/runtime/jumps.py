"""Jump frames: where a seek restarts the stream.

Every jump frame names a block ``B`` (for clips with ``GRID`` tracks, the block two samples before a segment
starts, so that those tracks restart with a segment record) and the stream bit offset of that block, plus
for every keyed track a snapshot of the keys it holds at that point (at most the last four read before ``B``,
enough for any window from sample ``B + 3`` on). Decoding from there fills every window for samples
``>= B + 3``; the first usable sample of a jump frame is ``B + 3``. Jump 0 is implicit: block 0, bit 0.

Bit layout: count (32 bits); per jump frame: block (32), bit offset (32), then per keyed track: the index of
its first snapshot key (16 bits), the number of keys (3 bits) and the key records as in the stream.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loligo.anim.runtime.bits import HeaderReader
from loligo.anim.runtime.layout import SEGMENT, TrackLayout

LEAD = 3  # samples after a jump frame's block before every window is filled
SNAPSHOT_KEYS = 4


@dataclass
class JumpFrame:
    """``block`` to restart at, ``bit_offset`` of that block in the stream, and per keyed track ``j``:
    ``first[j]`` (index of its first snapshot key), ``times[j] (n,)`` and ``fields[j] (n, 4)``."""

    block: int
    bit_offset: int
    first: dict[int, int]
    times: dict[int, np.ndarray]
    fields: dict[int, np.ndarray]

    @property
    def first_sample(self) -> int:
        """The earliest sample whose window this jump frame fills."""
        return 0 if self.block == 0 else self.block + LEAD


def parse_jumps(data: bytes, layout: TrackLayout, stream_bits: int, source: str) -> list[JumpFrame]:
    """Jump frames from their blob (jump 0 first); a :class:`FormatError` for anything inconsistent."""
    r = HeaderReader(data, source, "jump frames")
    keyed = layout.keyed_tracks()
    has_grid = layout.num_tracks > len(keyed)
    frames = [JumpFrame(0, 0, {}, {}, {})]
    for _ in range(r.bits(32)):
        block, offset = r.bits(32), r.bits(32)
        if not frames[-1].block < block < layout.num_samples or offset > stream_bits or offset < frames[-1].bit_offset:
            raise r.fail(f"jump frame at block {block}, bit {offset}: blocks and offsets must increase inside the clip")
        if has_grid and (block + 2) % SEGMENT:
            raise r.fail(f"jump frame at block {block}: with grid tracks a jump block is 2 before a segment")
        frame = JumpFrame(block, offset, {}, {}, {})
        for j in keyed:
            first, count = r.bits(16), r.bits(3)
            if count > SNAPSHOT_KEYS or first + count > layout.n_keys[j]:
                raise r.fail(f"track {j}: snapshot of keys {first}..{first + count - 1} does not fit the track")
            times = np.array([0.0] * count)
            fields = np.zeros((count, 4), dtype=np.int64)
            for i in range(count):
                times[i] = r.bits(int(layout.time_bits[j]))
                for c in range(layout.n_fields[j]):
                    fields[i, c] = r.bits(int(layout.field_bits[j, c]))
            frame.first[int(j)], frame.times[int(j)], frame.fields[int(j)] = first, times, fields
        frames.append(frame)
    return frames


def jump_for(frames: list[JumpFrame], sample: int) -> JumpFrame:
    """The latest jump frame that fills the window of ``sample``."""
    best = frames[0]
    for fr in frames:
        if fr.first_sample <= sample:
            best = fr
    return best
