"""Decoding of the quantized value formats (the encoders live in ``loligo.anim.offline.quantize``).

- Grid values (default profile): integer ``q`` times the track's step, the step coded in 16 bits as
  ``2 ** (-code / 1024)``.
- Smallest three (quaternions): 2 bits for the index of the largest component, ``b`` bits for each of the
  other three over (-1/sqrt(2), 1/sqrt(2)); the largest is restored from the unit length.
- Vector3 of the BitSquid post: 16 bits per component over -10..10 (metres for translations).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from loligo.math.kernels import dequantize_range, smallest_three_row, unit_remainder
from loligo.math.quat import quat_mul, quat_normalize

INLINES = ("loligo.math.kernels",)  # modules compiled into this module's cached Numba code
INLINES_DIGEST = "02c8c876fe320cae"  # loligo.numba_options.sources_digest(INLINES): a test asks for the new value

STEP_CODE_BITS = 16
STEP_CODE_SCALE = 1024.0
REFERENCE_BITS = 15  # smallest-three bits per component of a rotation track's reference quaternion
BITSQUID_QUAT_BITS = 10
BITSQUID_VECTOR_BITS = 16
BITSQUID_VECTOR_RANGE = 10.0
BITSQUID_TIME_BITS = 16

BITSQUID_VECTOR_TOP = float((1 << BITSQUID_VECTOR_BITS) - 1)
BITSQUID_VECTOR_SPAN = 2.0 * BITSQUID_VECTOR_RANGE


def step_from_code(code: int | np.ndarray) -> np.ndarray:
    """The grid step (track units) of a 16-bit step code."""
    return np.exp2(-np.asarray(code, dtype=np.float64) / STEP_CODE_SCALE)


def grid_values(q: np.ndarray, step: float) -> np.ndarray:
    """Values of grid indices ``q (n, C)`` for a track whose step is ``step``."""
    return np.asarray(q, dtype=np.float64) * step


def restore_w(xyz: np.ndarray) -> np.ndarray:
    """Quaternions ``(n, 4)`` from their ``x, y, z (n, 3)`` with ``w >= 0`` restored from the unit length."""
    xyz = np.ascontiguousarray(xyz, dtype=np.float64)
    out = np.empty((xyz.shape[0], 4))
    _restore_w(xyz, out)
    return out


@njit(nogil=True, cache=True)
def _restore_w(xyz, out):
    for i in range(xyz.shape[0]):
        x, y, z = xyz[i, 0], xyz[i, 1], xyz[i, 2]
        out[i, 0], out[i, 1], out[i, 2] = x, y, z
        out[i, 3] = unit_remainder(x * x + y * y + z * z)


def smallest_three_decode(fields: np.ndarray, bits: int) -> np.ndarray:
    """Quaternions ``(n, 4)`` from ``fields (n, 4)``: largest-component index, then the three others."""
    fields = np.ascontiguousarray(fields, dtype=np.int64)
    out = np.empty((fields.shape[0], 4))
    _smallest_three_rows(fields, float((1 << bits) - 1), out)
    return out


@njit(nogil=True, cache=True)
def _smallest_three_rows(fields, top, out):
    for i in range(fields.shape[0]):
        smallest_three_row(fields, i, top, out, i)


def bitsquid_vector_decode(fields: np.ndarray) -> np.ndarray:
    """Vectors ``(n, 3)`` from the post's 16-bit fields over -10..10."""
    values = np.asarray(fields[:, :3], dtype=np.float64)
    return dequantize_range(values, BITSQUID_VECTOR_TOP, BITSQUID_VECTOR_SPAN, BITSQUID_VECTOR_RANGE)


def finish_rotations(values: np.ndarray, reference: np.ndarray | None) -> np.ndarray:
    """Unit rotations from curve values ``(n, 4)``: normalised, then turned by the track's reference if any."""
    q = quat_normalize(values)
    return q if reference is None else quat_mul(reference, q)
