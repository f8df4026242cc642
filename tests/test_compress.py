"""The compressor's promise: with the default profile no raw sample of any bone is further than the threshold
from the raw clip in object space, on every shared clip; the output is deterministic and decodes the same way
through every path of the runtime."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import BVH_UNITS, DATA

from loligo.anim.clip import Clip
from loligo.anim.error import measure_error
from loligo.anim.offline.compress import compress
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.layout import SPARSE
from loligo.anim.skeleton import Skeleton
from loligo.bench.compression_bench import shared_clip as bench_clip
from loligo.errors import CompressionError

ACL_CLIPS = sorted(p.name[: -len(".acl.sjson")] for p in (DATA / "acl").glob("*.acl.sjson") if "track_list" not in p.name
                   and p.name != "format_reference.acl.sjson")  # fmt: skip
THRESHOLD = 1e-4


def shared_clip(name: str) -> Clip:
    return bench_clip(DATA, "bvh" if name in BVH_UNITS else "acl", name)


def test_every_shared_bvh_file_has_a_unit():
    assert sorted(BVH_UNITS) == sorted(p.stem for p in (DATA / "bvh").glob("*.bvh"))


@pytest.mark.parametrize("name", ACL_CLIPS + sorted(BVH_UNITS))
def test_default_profile_keeps_every_sample_within_the_threshold(name):
    clip = shared_clip(name)
    compressed = compress(clip, error=THRESHOLD, shell=0.03)
    report = measure_error(clip, compressed.decompress(), shell=0.03)
    assert report.max <= THRESHOLD
    # Honest size: far smaller than raw on any clip with more than a handful of samples.
    assert compressed.sizes()["compressed"] < clip.raw_size / (4 if clip.num_samples > 20 else 1.5)


def test_same_input_gives_the_same_bytes_and_the_file_round_trips(tmp_path):
    clip = shared_clip("127_14")
    a, b = compress(clip), compress(clip)
    assert a.to_bytes() == b.to_bytes()
    path = tmp_path / "clip.lanim"
    a.save(path)
    loaded = CompressedClip.load(path)
    assert loaded.to_bytes() == a.to_bytes()
    assert loaded.skeleton == clip.skeleton
    assert loaded.decompress() == a.decompress()


@pytest.mark.parametrize(("name", "profile"), [("127_14", "default"), ("pybvh_bvh_test2", "default"),
                                               ("49_15", "bitsquid")])  # fmt: skip
def test_random_access_sample_agrees_with_full_decompression(name, profile):
    clip = shared_clip(name)
    compressed = compress(clip, profile=profile, error=THRESHOLD if profile == "default" else 0.01)
    full = compressed.decompress()
    for i in sorted({0, 1, 2, 15, 16, 17, 18, 19, 33, clip.num_samples // 2, clip.num_samples - 1}):
        i = min(i, clip.num_samples - 1)
        rot, tr, sc = compressed.sample(i / clip.sample_rate)
        np.testing.assert_allclose(rot, full.rotations[i], atol=1e-12)
        np.testing.assert_allclose(tr, full.translations[i], atol=1e-12)
        np.testing.assert_allclose(sc, full.scales[i], atol=1e-12)
    # Between samples: the decompressed curve at twice the rate holds the same in-between points.
    double = compressed.decompress(rate=2 * clip.sample_rate)
    for i in (1, 3, 35, 2 * clip.num_samples - 3):
        rot, tr, _ = compressed.sample(i / (2 * clip.sample_rate))
        np.testing.assert_allclose(rot, double.rotations[i], atol=1e-12)
        np.testing.assert_allclose(tr, double.translations[i], atol=1e-12)


def test_a_larger_threshold_gives_a_smaller_file_within_its_bound():
    clip = shared_clip("49_15")
    tight, loose = compress(clip, error=1e-4), compress(clip, error=1e-3)
    assert loose.sizes()["compressed"] < 0.8 * tight.sizes()["compressed"]
    assert measure_error(clip, loose.decompress()).max <= 1e-3


def test_per_bone_error_bounds_are_honoured_and_looser_bounds_pay():
    clip = shared_clip("49_15")
    bounds = np.full(clip.num_bones, THRESHOLD)
    fingers = np.array(["Thumb" in n or "Index" in n or "Mid" in n or "Ring" in n or "Pinky" in n
                        for n in clip.skeleton.names])  # fmt: skip
    bounds[~fingers] = 4 * THRESHOLD  # a body seen from afar, hands seen up close
    compressed = compress(clip, error=bounds)
    errors = measure_error(clip, compressed.decompress()).bone_max
    assert np.all(errors <= bounds)
    assert compressed.sizes()["compressed"] < 0.9 * compress(clip).sizes()["compressed"]


def test_per_bone_shell_distances_are_honoured():
    clip = shared_clip("127_14")
    shell = np.full(clip.num_bones, 0.03)
    shell[:5] = 0.2  # a long shell on the spine makes its rotations matter more
    compressed = compress(clip, shell=shell)
    assert measure_error(clip, compressed.decompress(), shell=shell).max <= THRESHOLD


def test_bad_options_are_compression_errors():
    clip = shared_clip("81_16")
    for kwargs in ({"error": 0.0}, {"error": float("nan")}, {"profile": "zip"}, {"shell": -1.0},
                   {"jump_interval": 0.0}, {"error": [1e-4, 1e-4, 1e-4]}):  # fmt: skip
        with pytest.raises(CompressionError):
            compress(clip, **kwargs)


def test_single_sample_and_static_clips_compress_to_constants():
    sk = Skeleton(["root", "child"], [-1, 0])
    rot = np.tile([0.0, 0.0, np.sin(0.3), np.cos(0.3)], (1, 2, 1))
    tr = np.tile([0.0, 0.1, 0.0], (1, 2, 1))
    for samples in (1, 5):
        clip = Clip(sk, 30.0, np.repeat(rot, samples, 0), np.repeat(tr, samples, 0))
        compressed = compress(clip)
        assert compressed.layout.num_tracks == 0
        assert measure_error(clip, compressed.decompress()).max <= THRESHOLD


def test_bitsquid_profile_reports_its_object_space_error_honestly():
    clip = shared_clip("49_15")
    compressed = compress(clip, profile="bitsquid", error=THRESHOLD)
    assert compressed.profile == "bitsquid"
    error = measure_error(clip, compressed.decompress()).max
    # The post's 10-bit quaternions cannot reach 0.01 cm at a 3 cm shell on CMU clips (0.4-0.9 cm floor).
    assert 1e-3 < error < 2e-2
    layout = compressed.layout
    assert np.all(layout.time_bits[layout.n_keys > 0] == 16)
    # A looser local threshold removes most keys.
    loose = compress(clip, profile="bitsquid", error=0.01)
    assert loose.layout.n_keys.sum() < 0.2 * layout.n_keys.sum()


def test_bitsquid_profile_rejects_values_outside_its_range_naming_the_track():
    sk = Skeleton(["root", "arm"], [-1, 0])
    tr = np.zeros((4, 2, 3))
    tr[:, 1, 0] = [0.0, 5.0, 12.0, 3.0]  # 12 m: outside -10..10 m
    rot = np.tile([0.0, 0.0, 0.0, 1.0], (4, 2, 1))
    with pytest.raises(CompressionError, match="'arm' translation.*12"):
        compress(Clip(sk, 30.0, rot, tr), profile="bitsquid")


def test_at_120_fps_and_a_looser_bound_tracks_keep_only_the_keys_they_need():
    clip = shared_clip("pymo_AV_8Walk_Meredith_HVHA_Rep1")
    compressed = compress(clip, error=0.01, jump_interval=0.5)
    layout = compressed.layout
    sparse = layout.encoding == SPARSE
    assert sparse.sum() >= layout.num_tracks // 2
    assert layout.n_keys[sparse].max() < 0.6 * clip.num_samples
    decoded = compressed.decompress()
    assert measure_error(clip, decoded).max <= 0.01
    # Seeks land between jump frames, whose snapshots restore the sparse tracks' windows.
    for i in (0, 5, 61, 62, 63, 64, 200, 517, clip.num_samples - 1):
        rot, tr, _ = compressed.sample(i / clip.sample_rate)
        np.testing.assert_allclose(rot, decoded.rotations[i], atol=1e-12)
        np.testing.assert_allclose(tr, decoded.translations[i], atol=1e-12)
    loaded = CompressedClip.from_bytes(compressed.to_bytes())
    assert loaded.decompress() == decoded
