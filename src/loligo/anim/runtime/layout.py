"""The track table of a compressed clip: which sub-tracks are default, constant or animated, the constants,
and how every animated track is coded. Parsed from the clip's bit-packed header.

Header layout (bit fields, least significant bit first; see ``docs/compression.md``):

1. ``B`` bones (16 bits); for bone ``i`` its parent + 1 in ``bit_length(i)`` bits (0 for a root).
2. The kind of every sub-track (2 bits each, bone by bone: rotation, translation, scale).
3. The constants: smallest-three bits per rotation component (5 bits), the step codes of constant
   translations and scales (16 bits each); then bone by bone, rotations as smallest three, translations and
   scales as three grid indices (5-bit length + zigzag).
4. One header per animated track (bone order; rotation, translation, scale): a 2-bit encoding, then
   - ``GRID`` (default profile, every sample a key): rotations a bit "w dropped" and a reference
     quaternion (smallest three, 2 + 3 x 15 bits); the step code (16 bits); per stored component the
     smallest grid index (6-bit length + zigzag) and the bits of the track's index range (6 bits);
   - ``SPARSE`` (default profile, Hermite keys on some samples): as ``GRID``, then the number of keys in
     ``bit_length(S)`` bits;
   - ``BITSQUID`` (the post's curve points): the number of keys - 1 (16 bits).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from loligo.anim.clip import SUB_TRACKS, TrackKind
from loligo.anim.runtime.bits import HeaderReader
from loligo.anim.runtime.formats import (
    BITSQUID_QUAT_BITS,
    BITSQUID_TIME_BITS,
    BITSQUID_VECTOR_BITS,
    REFERENCE_BITS,
    STEP_CODE_BITS,
    grid_values,
    smallest_three_decode,
    step_from_code,
)

SEGMENT = 16  # samples per segment of a GRID or SPARSE track: each carries its own index range in the stream
GRID = 0
BITSQUID = 1
SPARSE = 2
ENCODINGS = ("grid", "bitsquid", "sparse")
MAX_FIELDS = 4
MAX_RANGE_BITS = 40
CONSTANT_LENGTH_BITS = 5


@dataclass
class TrackLayout:
    """Everything the stream decoder needs about the tracks, as arrays for the Numba kernels.

    Per bone: ``parents (B,)``, ``kinds (B, 3)`` (:class:`TrackKind`), ``constants`` maps ``(bone, sub_track)``
    to the constant value. Per animated track ``j`` (``T`` of them): ``bone[j]``, ``sub_track[j]`` (0 rotation,
    1 translation, 2 scale), ``encoding[j]``, ``n_keys[j]``, ``n_fields[j]`` fields per key, ``time_bits[j]``,
    ``field_bits (T, 4)`` (BITSQUID widths), ``len_bits``/``range_bits``/``qmin`` ``(T, 4)`` (GRID segment
    records), ``step[j]``, ``drop_w[j]``, ``reference[j]`` (a unit quaternion, or None).
    """

    num_samples: int
    parents: np.ndarray
    kinds: np.ndarray
    constants: dict[tuple[int, int], np.ndarray]
    bone: np.ndarray
    sub_track: np.ndarray
    encoding: np.ndarray
    n_keys: np.ndarray
    n_fields: np.ndarray
    time_bits: np.ndarray
    field_bits: np.ndarray
    len_bits: np.ndarray
    range_bits: np.ndarray
    qmin: np.ndarray
    step: np.ndarray
    drop_w: np.ndarray
    reference: list[np.ndarray | None]
    part_bits: dict[str, int] = field(default_factory=dict)

    @property
    def num_tracks(self) -> int:
        return int(self.bone.shape[0])

    @property
    def key_offset(self) -> np.ndarray:
        """Index of every track's first key in the flat key arrays, ``(T + 1,)``."""
        return np.concatenate(([0], np.cumsum(self.n_keys))).astype(np.int64)

    def snapshot_tracks(self) -> np.ndarray:
        """Indices of the tracks whose keys do not fall on every sample (their windows go into jump frames)."""
        return np.flatnonzero(self.encoding != GRID)


def parse_header(data: bytes, num_samples: int, source: str) -> TrackLayout:
    """The :class:`TrackLayout` of a header blob; a :class:`FormatError` naming the bit where it is wrong."""
    r = HeaderReader(data, source, "track table")
    parts: dict[str, int] = {}
    n = r.bits(16)
    parents = np.empty(n, dtype=np.int64)
    for i in range(n):
        p = r.bits(i.bit_length()) - 1
        if p >= i:
            raise r.fail(f"bone {i} has parent {p}: parents must come before their children")
        parents[i] = p
    parts["hierarchy"] = r.pos
    kinds = np.array([r.bits(2) for _ in range(3 * n)], dtype=np.int8).reshape(n, 3)
    if np.any(kinds > TrackKind.ANIMATED):
        raise r.fail("a sub-track kind is 3: expected 0 (default), 1 (constant) or 2 (animated)")
    parts["track kinds"] = r.pos - sum(parts.values())
    constants = {}
    rotation_bits = r.bits(5)
    steps = (0.0, float(step_from_code(r.bits(STEP_CODE_BITS))), float(step_from_code(r.bits(STEP_CODE_BITS))))
    for b, s in np.argwhere(kinds == TrackKind.CONSTANT):
        if s == 0:
            fields = np.array([[r.bits(2)] + [r.bits(rotation_bits) for _ in range(3)]])
            constants[(int(b), 0)] = smallest_three_decode(fields, rotation_bits)[0]
        else:
            fields = np.array([[r.signed(CONSTANT_LENGTH_BITS) for _ in range(3)]])
            constants[(int(b), int(s))] = grid_values(fields, steps[s])[0]
    parts["constants"] = r.pos - sum(parts.values())
    animated = np.argwhere(kinds == TrackKind.ANIMATED)
    if len(animated) and num_samples < 2:
        raise r.fail("an animated track needs at least 2 samples")
    t = len(animated)
    lay = TrackLayout(
        num_samples=num_samples,
        parents=parents,
        kinds=kinds,
        constants=constants,
        bone=animated[:, 0].astype(np.int64),
        sub_track=animated[:, 1].astype(np.int64),
        encoding=np.zeros(t, dtype=np.int64),
        n_keys=np.zeros(t, dtype=np.int64),
        n_fields=np.zeros(t, dtype=np.int64),
        time_bits=np.zeros(t, dtype=np.int64),
        field_bits=np.zeros((t, MAX_FIELDS), dtype=np.int64),
        len_bits=np.zeros((t, MAX_FIELDS), dtype=np.int64),
        range_bits=np.zeros((t, MAX_FIELDS), dtype=np.int64),
        qmin=np.zeros((t, MAX_FIELDS), dtype=np.int64),
        step=np.ones(t),
        drop_w=np.zeros(t, dtype=bool),
        reference=[None] * t,
    )
    for j, s in enumerate(lay.sub_track):
        enc = r.bits(2)
        lay.encoding[j] = enc
        if enc in (GRID, SPARSE):
            lay.n_keys[j] = num_samples
            width = 3
            if s == 0:
                lay.drop_w[j] = bool(r.bits(1))
                fields = np.array([[r.bits(2)] + [r.bits(REFERENCE_BITS) for _ in range(3)]])
                lay.reference[j] = smallest_three_decode(fields, REFERENCE_BITS)[0]
                width = 3 if lay.drop_w[j] else 4
            lay.step[j] = step_from_code(r.bits(STEP_CODE_BITS))
            lay.n_fields[j] = width
            for c in range(width):
                lay.qmin[j, c] = r.signed()
                rb = r.bits(6)
                if rb > MAX_RANGE_BITS:
                    raise r.fail(f"track {j}: {rb} range bits, at most {MAX_RANGE_BITS}")
                lay.range_bits[j, c] = rb
                lay.len_bits[j, c] = rb.bit_length()
            if enc == SPARSE:
                lay.n_keys[j] = r.bits(num_samples.bit_length())
                if not 2 <= lay.n_keys[j] <= num_samples:
                    raise r.fail(f"track {j}: {lay.n_keys[j]} keys, expected 2 to {num_samples}")
        elif enc == BITSQUID:
            lay.n_keys[j] = r.bits(16) + 1
            if lay.n_keys[j] < 2:
                raise r.fail(f"track {j}: an animated track needs at least 2 keys")
            lay.time_bits[j] = BITSQUID_TIME_BITS
            if s == 0:
                lay.n_fields[j] = 4
                lay.field_bits[j] = (2, BITSQUID_QUAT_BITS, BITSQUID_QUAT_BITS, BITSQUID_QUAT_BITS)
            else:
                lay.n_fields[j] = 3
                lay.field_bits[j, :3] = BITSQUID_VECTOR_BITS
        else:
            raise r.fail(f"track {j} ({SUB_TRACKS[s]} of bone {lay.bone[j]}): unknown encoding {enc}")
    parts["track headers"] = r.pos - sum(parts.values())
    lay.part_bits = parts
    return lay
