"""The scalar Numba kernels of ``loligo.math.kernels`` agree with the vectorised NumPy forms (and so with scipy)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from loligo.anim.offline.quantize import smallest_three_encode
from loligo.anim.runtime.formats import smallest_three_decode
from loligo.math import kernels
from loligo.math.quat import quat_mul, quat_normalize, quat_to_matrix

quats = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=4).map(np.array)


@njit
def _product(a, b):
    return kernels.qmul(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3])


@njit
def _normalized(q):
    return kernels.qnormalize(q[0], q[1], q[2], q[3])


@njit
def _rotation_scale(q, s):
    return kernels.rotation_scale(q[0], q[1], q[2], q[3], s[0], s[1], s[2], 1.0, 2.0)


@settings(max_examples=60, deadline=None)
@given(quats, quats)
def test_product_and_normalisation_are_the_numpy_ones_to_the_bit(a, b):
    assert np.array_equal(np.array(_product(a, b)), quat_mul(a, b))
    assert np.array_equal(np.array(_normalized(a)), quat_normalize(a))


def test_a_zero_quaternion_normalises_to_the_identity():
    assert _normalized(np.zeros(4)) == (0.0, 0.0, 0.0, 1.0)


@settings(max_examples=60, deadline=None)
@given(quats, st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3).map(np.array))
def test_rotation_scale_is_the_rotation_matrix_with_scaled_columns(q, s):
    q = quat_normalize(q)
    got = np.array(_rotation_scale(q, s)).reshape(3, 3)
    np.testing.assert_allclose(got, quat_to_matrix(q) * s[None, :], atol=1e-12)


@njit
def _round_trip(q, bits):
    top = float((1 << bits) - 1)
    idx = kernels.largest_component(q[0], q[1], q[2], q[3])
    sign = -1.0 if q[idx] < 0.0 else 1.0
    fields = np.zeros((1, 4), np.int64)
    fields[0, 0] = idx
    slot = 1
    for k in range(4):
        if k != idx:
            fields[0, slot] = int(kernels.quantize_unit(q[k] * sign, top))
            slot += 1
    out = np.zeros((1, 4))
    kernels.smallest_three_row(fields, 0, top, out, 0)
    return fields, out


@settings(max_examples=60, deadline=None)
@given(quats, st.sampled_from([10, 15]))
def test_smallest_three_encodes_as_the_offline_encoder_and_decodes_as_the_runtime_decoder(q, bits):
    q = quat_normalize(q)
    fields, decoded = _round_trip(q, bits)
    assert np.array_equal(fields, smallest_three_encode(q[None], bits))
    assert np.array_equal(decoded, smallest_three_decode(fields, bits))
    assert np.abs(np.abs(decoded[0] @ q) - 1.0) < 1e-5
