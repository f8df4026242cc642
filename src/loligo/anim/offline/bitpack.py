"""Writing little-endian bit fields (the inverse of ``loligo.anim.runtime.bits``)."""

from __future__ import annotations

import numpy as np
from numba import njit

from loligo.anim.runtime.bits import MAX_FIELD_BITS
from loligo.errors import CompressionError


@njit(nogil=True, cache=True)
def _pack(values: np.ndarray, widths: np.ndarray, nbits: int) -> np.ndarray:
    out = np.zeros((nbits + 7) // 8 + 8, dtype=np.uint8)
    pos = 0
    for i in range(values.shape[0]):
        w = widths[i]
        v = np.uint64(values[i])
        while w > 0:
            take = min(w, 8 - (pos & 7))
            out[pos >> 3] |= np.uint8((v & np.uint64((1 << take) - 1)) << np.uint64(pos & 7))
            v >>= np.uint64(take)
            pos += take
            w -= take
    return out[: (nbits + 7) // 8]


def zigzag(v: int) -> int:
    """Zigzag code of a signed integer (0, -1, 1, -2 -> 0, 1, 2, 3)."""
    return (v << 1) ^ -(v < 0)


def bit_length(v: np.ndarray) -> np.ndarray:
    """Bits needed for each non-negative integer of ``v`` (0 for 0)."""
    return np.frexp(np.asarray(v, dtype=np.float64))[1].astype(np.int64)


class BitWriter:
    """Collects bit fields in order; :meth:`to_bytes` packs them least significant bit first."""

    def __init__(self) -> None:
        self._values: list[np.ndarray] = []
        self._widths: list[np.ndarray] = []
        # Single fields gather here (cheaper than one array each) until an array comes.
        self._scalars: list[tuple[int, int]] = []
        self.nbits = 0

    def _flush(self) -> None:
        if self._scalars:
            v, w = zip(*self._scalars, strict=True)
            self._values.append(np.array(v, dtype=np.int64))
            self._widths.append(np.array(w, dtype=np.int64))
            self._scalars = []

    def add(self, values: np.ndarray | int, widths: np.ndarray | int) -> None:
        """Append fields (arrays of values and widths, broadcast together, or one value and width)."""
        if isinstance(values, int | np.integer) and isinstance(widths, int | np.integer):
            v, w = int(values), int(widths)
            if w > MAX_FIELD_BITS or v < 0 or v >> w:
                raise CompressionError(f"a value of {v} does not fit its {w}-bit field of the .lanim format")
            self._scalars.append((v, w))
            self.nbits += w
            return
        v, w = np.broadcast_arrays(
            np.asarray(values, dtype=np.int64).ravel(), np.asarray(widths, dtype=np.int64).ravel()
        )
        if np.any(w > MAX_FIELD_BITS) or np.any((v >> np.minimum(w, 63)) != 0) or np.any(v < 0):
            raise CompressionError("a value does not fit its bit field of the .lanim format")
        self._flush()
        self._values.append(v)
        self._widths.append(w)
        self.nbits += int(w.sum())

    def signed(self, value: int, length_bits: int = 6) -> None:
        """A signed integer as its bit length (``length_bits`` bits) and that many bits of zigzag code."""
        z = zigzag(int(value))
        self.add(z.bit_length(), length_bits)
        self.add(z, z.bit_length())

    def to_bytes(self) -> bytes:
        self._flush()
        if not self._values:
            return b""
        return _pack(np.concatenate(self._values), np.concatenate(self._widths), self.nbits).tobytes()
