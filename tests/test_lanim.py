"""The ``.lanim`` format: round trips, and damaged or truncated files give only the library's own errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import DATA, ROOT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.anim.clip import Clip
from loligo.anim.error import measure_error
from loligo.anim.offline import compress
from loligo.anim.runtime import CompressedClip
from loligo.anim.runtime.layout import BITSQUID, GRID, SPARSE
from loligo.anim.skeleton import Skeleton
from loligo.errors import LoligoError
from loligo.io import load_clip
from loligo.math.quat import quat_from_axis_angle


@st.composite
def clips(draw) -> Clip:
    """Small random clips: a random hierarchy, smooth rotations and translations, some tracks still."""
    n_bones = draw(st.integers(1, 5))
    n_samples = draw(st.integers(1, 80))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    parents = [-1] + [int(rng.integers(-1, i)) for i in range(1, n_bones)]
    t = np.linspace(0.0, 1.0, n_samples)[:, None]
    axes = rng.normal(size=(n_bones, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angle = rng.uniform(0, 3, n_bones) * np.sin(rng.uniform(0.5, 6, n_bones) * t + rng.uniform(0, 6, n_bones))
    angle[:, rng.random(n_bones) < 0.3] = 0.4  # constant rotations
    rot = quat_from_axis_angle(axes[None], angle)
    moving = (rng.random(n_bones) < 0.4)[:, None]
    tr = (
        rng.normal(scale=0.3, size=(1, n_bones, 3))
        + moving * rng.normal(scale=0.1, size=(n_bones, 3)) * np.cos(3 * t)[..., None]
    )
    sk = Skeleton([f"bone{i}" for i in range(n_bones)], parents)
    return Clip(sk, float(draw(st.sampled_from([24.0, 30.0, 120.0]))), rot, tr)


SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(clips(), st.sampled_from(["default", "bitsquid"]), st.sampled_from([1e-4, 1e-3, 1e-2]))
def test_round_trip_is_exact_and_the_default_profile_keeps_its_bound(clip, profile, error):
    compressed = compress(clip, error=error, profile=profile, jump_interval=0.2)
    data = compressed.to_bytes()
    loaded = CompressedClip.from_bytes(data)
    assert loaded.to_bytes() == data
    decoded = loaded.decompress()
    assert decoded == compressed.decompress()
    if profile == "default":
        assert measure_error(clip, decoded).max <= error
    # Random access through the jump frames gives the same pose as decoding everything.
    for i in {0, clip.num_samples // 3, clip.num_samples - 1}:
        rot, tr, sc = loaded.sample(i / clip.sample_rate)
        np.testing.assert_allclose(rot, decoded.rotations[i], atol=1e-12)
        np.testing.assert_allclose(tr, decoded.translations[i], atol=1e-12)
        np.testing.assert_allclose(sc, decoded.scales[i], atol=1e-12)


@pytest.fixture(scope="module", params=["default", "bitsquid"])
def sample_clip(request) -> CompressedClip:
    rng = np.random.default_rng(7)
    sk = Skeleton(["a", "b", "c", "d"], [-1, 0, 1, 1])
    t = np.linspace(0, 2, 240)[:, None]
    rot = quat_from_axis_angle(np.array([0.0, 0.6, 0.8]), np.sin(3 * t + rng.uniform(0, 1, 4)))
    rot[:, 3] = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), rng.normal(scale=0.01, size=(240, 1)))[:, 0]
    tr = np.repeat(rng.normal(size=(1, 4, 3)), 240, axis=0)
    tr[:, 0, 1] = np.cos(t[:, 0])
    compressed = compress(Clip(sk, 120.0, rot, tr), error=1e-3, jump_interval=0.5, profile=request.param)
    # Every kind of track and jump frame is there to be damaged: grid and sparse tracks, or keyed ones.
    assert set(compressed.layout.encoding) == ({GRID, SPARSE} if request.param == "default" else {BITSQUID})
    assert len(compressed.jump_frames) > 2
    return compressed


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_truncated_or_edited_files_raise_only_library_errors(sample_clip, data):
    raw = sample_clip.to_bytes()
    if data.draw(st.booleans()):
        damaged = raw[: data.draw(st.integers(0, len(raw) - 1))]
    else:
        buf = bytearray(raw)
        for _ in range(data.draw(st.integers(1, 4))):
            buf[data.draw(st.integers(0, len(buf) - 1))] = data.draw(st.integers(0, 255))
        damaged = bytes(buf)
    if damaged == raw:
        return
    with pytest.raises(LoligoError):
        CompressedClip.from_bytes(damaged)


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_damaged_parts_behind_a_valid_checksum_never_crash_the_decoder(sample_clip, data):
    # The checksum stops random damage; these edits go through it, to exercise the decoder's own checks.
    part = data.draw(st.sampled_from(["header", "stream", "jumps"]))
    blob = bytearray(getattr(sample_clip, part))
    if data.draw(st.booleans()) and blob:
        blob = blob[: data.draw(st.integers(0, len(blob) - 1))]
    else:
        for _ in range(data.draw(st.integers(1, 3))):
            if blob:
                blob[data.draw(st.integers(0, len(blob) - 1))] ^= 1 << data.draw(st.integers(0, 7))
    fields = {part: bytes(blob)}
    if part == "stream":
        fields["stream_bits"] = min(sample_clip.stream_bits, 8 * len(blob))
    damaged = dataclasses.replace(sample_clip, **fields).to_bytes()
    try:
        loaded = CompressedClip.from_bytes(damaged)
        loaded.decompress()
        loaded.sample(0.7)
        loaded.sample(1.9)
    except LoligoError as exc:
        assert "\n" not in str(exc)


def test_a_lanim_remembers_the_source_file_format_and_unit():
    clip = load_clip(DATA / "bvh" / "pybvh_bvh_test2.bvh", unit=0.056444)
    packed = compress(clip, error=1e-3, source="pybvh_bvh_test2.bvh", source_format="bvh", source_unit=0.056444)
    loaded = CompressedClip.from_bytes(packed.to_bytes())
    assert (loaded.source, loaded.source_format, loaded.source_unit) == ("pybvh_bvh_test2.bvh", "bvh", 0.056444)


def test_a_version_1_file_written_before_the_source_unit_still_loads():
    # Written by the compressor of format version 1 (rigged_simple.gltf, default options).
    old = CompressedClip.load(ROOT / "tests" / "data" / "rigged_simple-v1.lanim")
    assert old.source == "rigged_simple.gltf" and (old.source_format, old.source_unit) == ("", 0.0)
    fresh = compress(load_clip(DATA / "gltf" / "rigged_simple.gltf"))
    assert old.decompress() == fresh.decompress()
    # Saved again, it is a current file that keeps what it had.
    again = CompressedClip.from_bytes(old.to_bytes())
    assert again.source == "rigged_simple.gltf" and again.decompress() == fresh.decompress()
