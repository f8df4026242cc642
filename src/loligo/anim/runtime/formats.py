"""Decoding of the quantized value formats (the encoders live in ``loligo.anim.offline.quantize``).

- Grid values (default profile): integer ``q`` times the track's step, the step coded in 16 bits as
  ``2 ** (-code / 1024)``.
- Smallest three (quaternions): 2 bits for the index of the largest component, ``b`` bits for each of the
  other three over (-1/sqrt(2), 1/sqrt(2)); the largest is restored from the unit length.
- Vector3 of the BitSquid post: 16 bits per component over -10..10 (metres for translations).
"""

from __future__ import annotations

import numpy as np

from loligo.math.quat import quat_mul, quat_normalize

STEP_CODE_BITS = 16
STEP_CODE_SCALE = 1024.0
REFERENCE_BITS = 15  # smallest-three bits per component of a rotation track's reference quaternion
BITSQUID_QUAT_BITS = 10
BITSQUID_VECTOR_BITS = 16
BITSQUID_VECTOR_RANGE = 10.0
BITSQUID_TIME_BITS = 16

_INV_SQRT2 = 1.0 / np.sqrt(2.0)
# For each index of the largest component, the slots of the three stored ones (in increasing order).
_OTHER_SLOTS = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])


def step_from_code(code: int | np.ndarray) -> np.ndarray:
    """The grid step (track units) of a 16-bit step code."""
    return np.exp2(-np.asarray(code, dtype=np.float64) / STEP_CODE_SCALE)


def grid_values(q: np.ndarray, step: float) -> np.ndarray:
    """Values of grid indices ``q (n, C)`` for a track whose step is ``step``."""
    return np.asarray(q, dtype=np.float64) * step


def restore_w(xyz: np.ndarray) -> np.ndarray:
    """Quaternions ``(n, 4)`` from their ``x, y, z (n, 3)`` with ``w >= 0`` restored from the unit length."""
    w = np.sqrt(np.maximum(0.0, 1.0 - np.einsum("ij,ij->i", xyz, xyz)))
    return np.concatenate((xyz, w[:, None]), axis=1)


def smallest_three_decode(fields: np.ndarray, bits: int) -> np.ndarray:
    """Quaternions ``(n, 4)`` from ``fields (n, 4)``: largest-component index, then the three others."""
    fields = np.asarray(fields, dtype=np.int64)
    top = float((1 << bits) - 1)
    others = (fields[:, 1:4] / top * 2.0 - 1.0) * _INV_SQRT2
    largest = np.sqrt(np.maximum(0.0, 1.0 - np.einsum("ij,ij->i", others, others)))
    n = fields.shape[0]
    q = np.empty((n, 4))
    idx = fields[:, 0]
    rows = np.arange(n)
    q[rows, idx] = largest
    slots = _OTHER_SLOTS[idx]
    for k in range(3):
        q[rows, slots[:, k]] = others[:, k]
    return q


def bitsquid_vector_decode(fields: np.ndarray) -> np.ndarray:
    """Vectors ``(n, 3)`` from the post's 16-bit fields over -10..10."""
    top = float((1 << BITSQUID_VECTOR_BITS) - 1)
    return np.asarray(fields[:, :3], dtype=np.float64) / top * (2.0 * BITSQUID_VECTOR_RANGE) - BITSQUID_VECTOR_RANGE


def finish_rotations(values: np.ndarray, reference: np.ndarray | None) -> np.ndarray:
    """Unit rotations from curve values ``(n, 4)``: normalised, then turned by the track's reference if any."""
    q = quat_normalize(values)
    return q if reference is None else quat_mul(reference, q)
