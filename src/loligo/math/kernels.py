"""Scalar quaternion and quantization kernels for Numba code: one definition of each, inlined where it is used.

Every kernel takes and returns scalars (a quaternion is ``x, y, z, w``), so that the compiled loops that call it
keep their values in registers; ``inline="always"`` puts the body into the caller's code (Numba then compiles
it with the caller's options, e.g. ``fastmath`` in the scene graph). The vectorised NumPy forms for whole
arrays live in :mod:`loligo.math.quat`. A compiled caller's on-disk cache does not see a change here by itself:
each caller records a digest of the sources it inlines (:mod:`loligo.numba_cache`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

INV_SQRT2 = 1.0 / math.sqrt(2.0)


@njit(inline="always")
def qmul(ax, ay, az, aw, bx, by, bz, bw):
    """Hamilton product ``a * b`` (apply ``b``, then ``a``) as four scalars."""
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


@njit(inline="always")
def qnormalize(x, y, z, w):
    """``q / |q|``; a zero quaternion becomes the identity."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if norm > 0.0:
        return x / norm, y / norm, z / norm, w / norm
    return 0.0, 0.0, 0.0, 1.0


@njit(inline="always")
def rotation_scale(x, y, z, w, sx, sy, sz, one, two):
    """The 3x3 part ``R S`` of an affine transform (row-major, 9 scalars): column ``j`` of the rotation matrix
    of the unit quaternion ``x, y, z, w`` scaled by ``s_j``. ``one`` and ``two`` carry the arithmetic's type
    (pass ``np.float32`` ones for float32 code: a float64 literal would promote every product)."""
    return (
        (one - two * (y * y + z * z)) * sx,
        two * (x * y - w * z) * sy,
        two * (x * z + w * y) * sz,
        two * (x * y + w * z) * sx,
        (one - two * (x * x + z * z)) * sy,
        two * (y * z - w * x) * sz,
        two * (x * z - w * y) * sx,
        two * (y * z + w * x) * sy,
        (one - two * (x * x + y * y)) * sz,
    )


@njit(inline="always")
def unit_remainder(squares):
    """The last component of a unit quaternion whose other components' squares sum to ``squares`` (>= 0)."""
    return math.sqrt(max(0.0, 1.0 - squares))


@njit(inline="always")
def dequantize_unit(field, top):
    """A smallest-three component from its integer ``field`` over ``0 .. top``: ``(-1/sqrt 2, 1/sqrt 2)``."""
    return (field / top * 2.0 - 1.0) * INV_SQRT2


@njit(inline="always")
def quantize_unit(value, top):
    """The integer (as a float) of a smallest-three component ``value``: the inverse of :func:`dequantize_unit`."""
    v = min(max(value * math.sqrt(2.0), -1.0), 1.0)
    return np.rint((v + 1.0) * 0.5 * top)


@njit(inline="always")
def dequantize_range(field, top, span, offset):
    """A value over ``-offset .. span - offset`` from its integer ``field`` over ``0 .. top``."""
    return field / top * span - offset


@njit(inline="always")
def largest_component(x, y, z, w):
    """Index (0..3) of the component of largest magnitude, the first of equals."""
    idx, best = 0, abs(x)
    if abs(y) > best:
        idx, best = 1, abs(y)
    if abs(z) > best:
        idx, best = 2, abs(z)
    if abs(w) > best:
        idx = 3
    return idx


@njit(inline="always")
def smallest_three_row(fields, row, top, out, out_row):
    """Decode the smallest-three quaternion ``fields[row]`` (largest-component index, then the three others
    over ``0 .. top``) into ``out[out_row, :4]``."""
    largest = fields[row, 0]
    squares = 0.0
    slot = 1
    for e in range(4):
        if e != largest:
            v = dequantize_unit(fields[row, slot], top)
            out[out_row, e] = v
            squares += v * v
            slot += 1
    out[out_row, largest] = unit_remainder(squares)
