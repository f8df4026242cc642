"""Reading little-endian bit fields: the key stream in Numba, the small headers in Python."""

from __future__ import annotations

import numpy as np
from numba import njit

from loligo.errors import FormatError

# Bytes of zeros appended after a bit buffer in memory so that an 8-byte load never runs past the end.
PAD_BYTES = 8
MAX_FIELD_BITS = 57  # one unaligned 8-byte load holds any field up to this width


def padded(data: bytes) -> np.ndarray:
    """``data`` as a uint8 array followed by ``PAD_BYTES`` zeros, ready for :func:`read_bits`."""
    out = np.zeros(len(data) + PAD_BYTES, dtype=np.uint8)
    out[: len(data)] = np.frombuffer(data, dtype=np.uint8)
    return out


@njit(nogil=True, cache=True)
def read_bits(buf: np.ndarray, pos: int, width: int) -> int:
    """The ``width``-bit field (0..57) starting at bit ``pos`` of ``buf`` (padded), least significant bit first."""
    byte = pos >> 3
    word = np.uint64(0)
    for i in range(8):
        word |= np.uint64(buf[byte + i]) << np.uint64(8 * i)
    word >>= np.uint64(pos & 7)
    if width == 0:
        return 0
    return np.int64(word & ((np.uint64(1) << np.uint64(width)) - np.uint64(1)))


def zigzag_decode(u: int) -> int:
    """Signed integer of a zigzag code (0, -1, 1, -2, ... -> 0, 1, 2, 3, ...)."""
    return (u >> 1) ^ -(u & 1)


class HeaderReader:
    """Sequential reader of a small bit-packed header; running past the end is a :class:`FormatError`."""

    def __init__(self, data: bytes, source: str, what: str) -> None:
        self._value = int.from_bytes(data, "little")
        self._size = 8 * len(data)
        self.pos = 0
        self.source = source
        self.what = what

    def bits(self, width: int) -> int:
        """The next ``width``-bit unsigned field."""
        if self.pos + width > self._size:
            raise FormatError(
                f"{self.what} ends early: needed {width} more bits, {self._size - self.pos} left",
                source=self.source,
                where=f"{self.what} bit {self.pos}",
            )
        v = (self._value >> self.pos) & ((1 << width) - 1)
        self.pos += width
        return v

    def signed(self, length_bits: int = 6) -> int:
        """A signed integer stored as its bit length (``length_bits`` bits) and that many bits of zigzag code."""
        return zigzag_decode(self.bits(self.bits(length_bits)))

    def fail(self, msg: str) -> FormatError:
        return FormatError(msg, source=self.source, where=f"{self.what} bit {self.pos}")
