"""The value formats and bit fields of ``.lanim``: encoders (offline) and decoders (runtime) agree."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from loligo.anim.offline.bitpack import BitWriter
from loligo.anim.offline.quantize import bitsquid_vector_encode, smallest_three_encode, step_codes
from loligo.anim.runtime.bits import HeaderReader, padded, read_bits
from loligo.anim.runtime.formats import bitsquid_vector_decode, smallest_three_decode, step_from_code
from loligo.errors import CompressionError
from loligo.math.quat import quat_angle, quat_normalize


@settings(deadline=None)
@given(st.lists(st.floats(1e-12, 1.0), min_size=1, max_size=50))
def test_a_step_code_gives_the_largest_codable_step_not_above_the_asked_one(steps):
    steps = np.array(steps)
    codes = step_codes(steps)
    assert np.all(step_from_code(codes) <= steps)
    assert np.all((codes == 0) | (step_from_code(codes - 1) > steps))


@given(st.lists(st.tuples(st.integers(0, 2**57 - 1), st.integers(0, 57)), min_size=1, max_size=200), st.data())
@settings(max_examples=200, deadline=None)
def test_bit_fields_read_back_as_written(fields, data):
    w = BitWriter()
    fields = [(v & ((1 << n) - 1), n) for v, n in fields]
    for v, n in fields:
        if data.draw(st.booleans()):
            w.add(v, n)  # one field
        else:
            w.add(np.array([v]), np.array([n]))  # an array of one
    raw = w.to_bytes()
    assert len(raw) == (w.nbits + 7) // 8
    buf, pos = padded(raw), 0
    reader = HeaderReader(raw, "<test>", "fields")
    for v, n in fields:
        assert read_bits(buf, pos, n) == v
        assert reader.bits(n) == v
        pos += n


def test_smallest_three_keeps_the_rotation_within_its_resolution():
    rng = np.random.default_rng(3)
    q = quat_normalize(rng.normal(size=(5000, 4)))
    for bits in (10, 15):
        back = smallest_three_decode(smallest_three_encode(q, bits), bits)
        # Each stored component is within half a step of (2/sqrt 2) / (2^bits - 1); the angle about 4 of those.
        step = np.sqrt(2.0) / ((1 << bits) - 1)
        assert quat_angle(q, back).max() < 4 * step
        assert np.allclose(np.linalg.norm(back, axis=1), 1.0)


def test_the_bitsquid_vector_format_has_its_0_3_mm_resolution():
    v = np.random.default_rng(4).uniform(-10, 10, size=(1000, 3))
    back = bitsquid_vector_decode(bitsquid_vector_encode(v, "test"))
    assert np.abs(back - v).max() <= 20.0 / 65535 / 2 + 1e-12


def test_a_value_too_big_for_its_field_is_a_compression_error():
    w = BitWriter()
    with pytest.raises(CompressionError):
        w.add(1 << 16, 16)
    with pytest.raises(CompressionError):
        w.add(np.array([3, -1]), 8)
