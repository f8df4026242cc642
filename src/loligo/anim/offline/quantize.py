"""Encoders of the value formats that ``loligo.anim.runtime.formats`` decodes."""

from __future__ import annotations

import numpy as np

from loligo.anim.runtime.formats import (
    BITSQUID_VECTOR_BITS,
    BITSQUID_VECTOR_RANGE,
    STEP_CODE_BITS,
    STEP_CODE_SCALE,
    step_from_code,
)
from loligo.errors import CompressionError

_SQRT2 = np.sqrt(2.0)


def step_codes(steps: np.ndarray) -> np.ndarray:
    """The 16-bit codes of the largest codable steps not above ``steps`` (a finer step never loses accuracy)."""
    steps = np.asarray(steps, dtype=np.float64)
    top = (1 << STEP_CODE_BITS) - 1
    codes = np.clip(np.ceil(-np.log2(steps) * STEP_CODE_SCALE), 0, top).astype(np.int64)
    for _ in range(2):  # log2 rounding is off by at most one code
        codes = np.where((codes < top) & (step_from_code(codes) > steps), codes + 1, codes)
    return codes


def step_code(step: float) -> int:
    """:func:`step_codes` of one step."""
    return int(step_codes(np.array([step]))[0])


def grid_indices(values: np.ndarray, step: float) -> np.ndarray:
    """Nearest grid indices (int64) of ``values`` for grid step ``step``."""
    return np.rint(np.asarray(values) / step).astype(np.int64)


def smallest_three_encode(q: np.ndarray, bits: int) -> np.ndarray:
    """Fields ``(n, 4)`` (largest-component index, three others) of unit quaternions ``q (n, 4)``."""
    q = np.asarray(q, dtype=np.float64)
    idx = np.argmax(np.abs(q), axis=1)
    rows = np.arange(q.shape[0])
    q = q * np.where(q[rows, idx] < 0.0, -1.0, 1.0)[:, None]
    keep = np.ones_like(q, dtype=bool)
    keep[rows, idx] = False
    others = q[keep].reshape(-1, 3)
    top = (1 << bits) - 1
    u = np.rint((np.clip(others * _SQRT2, -1.0, 1.0) + 1.0) * 0.5 * top).astype(np.int64)
    return np.concatenate((idx[:, None], u), axis=1)


def bitsquid_vector_encode(v: np.ndarray, what: str) -> np.ndarray:
    """The post's 16-bit fields ``(n, 3)`` of vectors ``v (n, 3)``; :class:`CompressionError` outside -10..10."""
    v = np.asarray(v, dtype=np.float64)
    over = np.abs(v) > BITSQUID_VECTOR_RANGE
    if np.any(over):
        s, c = np.argwhere(over)[0]
        raise CompressionError(
            f"{what}: component {'xyz'[c]} is {v[s, c]:.6g} at sample {s}, outside the bitsquid profile's "
            f"-{BITSQUID_VECTOR_RANGE:g}..{BITSQUID_VECTOR_RANGE:g} range"
        )
    top = (1 << BITSQUID_VECTOR_BITS) - 1
    return np.rint((v + BITSQUID_VECTOR_RANGE) / (2.0 * BITSQUID_VECTOR_RANGE) * top).astype(np.int64)
