"""The object-space error metric (loligo.anim.error): analytic cases, properties, and ACL's own figures."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA, REFERENCE
from hypothesis import given, settings
from hypothesis import strategies as st

from loligo.anim import Clip, Skeleton
from loligo.anim.error import measure_error
from loligo.errors import LoligoError
from loligo.io.acl import read_acl_clip
from loligo.math.quat import quat_from_axis_angle, quat_normalize

Z = np.array([0.0, 0.0, 1.0])


def _two_bones(root_angle: float = 0.0, samples: int = 5) -> Clip:
    """A root at the origin turned ``root_angle`` about z, and a child 10 cm along the root's x axis."""
    skeleton = Skeleton(["root", "child"], [-1, 0])
    rot = np.zeros((samples, 2, 4))
    rot[..., 3] = 1.0
    rot[:, 0] = quat_from_axis_angle(Z, root_angle)
    tr = np.zeros((samples, 2, 3))
    tr[:, 1] = [0.1, 0.0, 0.0]
    return Clip(skeleton, 30.0, rot, tr)


def _random_clip(rng: np.random.Generator, samples: int, parents: list[int], scale: np.ndarray | None = None) -> Clip:
    b = len(parents)
    rot = quat_normalize(rng.normal(size=(samples, b, 4)))
    tr = rng.normal(scale=0.2, size=(samples, b, 3))
    sc = np.ones((samples, b, 3)) if scale is None else scale
    return Clip(Skeleton([f"b{i}" for i in range(b)], parents), 30.0, rot, tr, sc)


def test_identical_clips_have_zero_error() -> None:
    clip = _random_clip(np.random.default_rng(0), 40, [-1, 0, 1, 1, 3])
    report = measure_error(clip, clip, local=True)
    assert report.max == 0.0 and report.mean == 0.0 and report.p99 == 0.0
    assert np.all(report.local.rotation < 1e-12) and np.all(report.local.translation == 0.0)


@pytest.mark.parametrize("theta", [1e-4, 0.01, 0.3])
def test_rotation_offset_at_the_root_gives_the_chord_of_each_vertex(theta: float) -> None:
    shell = 0.03
    report = measure_error(_two_bones(0.0), _two_bones(theta), shell=shell, local=True)
    chord = 2.0 * np.sin(theta / 2.0)
    # Root: its x and y vertices sit at radius `shell` from the rotation axis. Child: its x vertex is the
    # farthest from the axis, at 10 cm + shell.
    assert report.bone_max == pytest.approx([shell * chord, (0.1 + shell) * chord], rel=1e-9)
    assert report.max == pytest.approx((0.1 + shell) * chord, rel=1e-9)
    assert report.worst_bone_name == "child"
    assert report.local.rotation == pytest.approx([theta, 0.0], abs=1e-7)
    assert report.local.translation == pytest.approx([0.0, 0.0])


def test_shell_per_bone() -> None:
    theta = 0.05
    report = measure_error(_two_bones(0.0), _two_bones(theta), shell=np.array([0.01, 0.05]))
    chord = 2.0 * np.sin(theta / 2.0)
    assert report.bone_max == pytest.approx([0.01 * chord, 0.15 * chord], rel=1e-9)
    assert [name for _, name, _ in report.bones_worst_first()] == ["child", "root"]


def test_worst_sample_time_and_summary_statistics() -> None:
    ref = _two_bones(0.0, samples=10)
    cand = _two_bones(0.0, samples=10)
    cand.translations[7, 1, 1] += 0.002  # 2 mm off on the child at sample 7 only
    cand.translations[3, 1, 1] += 0.001
    report = measure_error(ref, cand)
    assert report.max == pytest.approx(0.002)
    assert (report.worst_sample, report.worst_bone_name) == (7, "child")
    assert report.worst_time == pytest.approx(7 / 30.0)
    assert report.mean == pytest.approx((0.002 + 0.001) / 20.0)
    assert report.p99 == pytest.approx(np.percentile([0.002, 0.001] + [0.0] * 18, 99))
    summary = report.to_dict()
    assert summary["bones"][0]["name"] == "child" and summary["worst_sample"]["index"] == 7


def test_candidate_at_another_rate_is_evaluated_at_reference_times() -> None:
    skeleton = Skeleton(["root"], [-1])

    def moving(rate: float, samples: int) -> Clip:
        t = np.arange(samples) / rate
        tr = np.zeros((samples, 1, 3))
        tr[:, 0, 0] = 0.5 * t  # linear, so interpolation between samples is exact
        rot = np.tile([0.0, 0.0, 0.0, 1.0], (samples, 1, 1))
        return Clip(skeleton, rate, rot, tr)

    ref = moving(30.0, 31)
    assert measure_error(ref, moving(60.0, 61)).max < 1e-12
    assert measure_error(ref, moving(45.0, 46)).max < 1e-12
    assert measure_error(ref, moving(10.0, 11)).max < 1e-12


def test_bone_order_of_the_candidate_does_not_matter() -> None:
    rng = np.random.default_rng(4)
    ref = _random_clip(rng, 12, [-1, 0, 0])
    other = _random_clip(rng, 12, [-1, 0, 0])
    swapped = Clip(
        Skeleton(["b0", "b2", "b1"], [-1, 0, 0]),
        30.0,
        other.rotations[:, [0, 2, 1]],
        other.translations[:, [0, 2, 1]],
    )
    assert np.array_equal(measure_error(ref, other).errors, measure_error(ref, swapped).errors)


def test_different_skeletons_are_refused() -> None:
    ref = _random_clip(np.random.default_rng(5), 4, [-1, 0, 1])
    renamed = Clip(Skeleton(["b0", "b1", "x"], [-1, 0, 1]), 30.0, ref.rotations, ref.translations)
    reparented = Clip(Skeleton(["b0", "b1", "b2"], [-1, 0, 0]), 30.0, ref.rotations, ref.translations)
    with pytest.raises(LoligoError, match="different skeletons"):
        measure_error(ref, renamed)
    with pytest.raises(LoligoError, match="parent"):
        measure_error(ref, reparented)
    with pytest.raises(LoligoError, match="composition"):
        measure_error(ref, ref, composition="euler")
    with pytest.raises(LoligoError, match="shell"):
        measure_error(ref, ref, shell=-1.0)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), uniform=st.floats(-2.0, 2.0).filter(lambda s: abs(s) > 0.1))
def test_compositions_agree_without_non_uniform_scale_and_error_is_symmetric(seed: int, uniform: float) -> None:
    rng = np.random.default_rng(seed)
    parents = [-1, 0, 1, 1, 0]
    scale = np.full((6, 5, 3), uniform)
    a = _random_clip(rng, 6, parents, scale)
    b = _random_clip(rng, 6, parents, scale)
    ab = measure_error(a, b)
    assert np.allclose(ab.errors, measure_error(b, a).errors, rtol=1e-12, atol=1e-15)
    assert np.allclose(ab.errors, measure_error(a, b, composition="qvv").errors, rtol=1e-9, atol=1e-12)


# ACL 2.1.0's own figures between a clip and what it decoded from its compression (../shared/reference/README.md):
# max error in cm, worst bone, worst time in seconds (None where the README gives none).
ACL_ORACLE = {
    "104_30": (0.0225232, "lFoot", 10.7917),
    "49_15": (0.0118456, None, None),
    "127_14": (0.0108697, None, None),
    "09_02_with_scale": (0.010015, "leftEye", 0.25),
}


@pytest.mark.parametrize("name", sorted(ACL_ORACLE))
def test_reproduces_acl_error_on_its_decoded_clips(name: str) -> None:
    expect_cm, worst_bone, worst_time = ACL_ORACLE[name]
    raw = read_acl_clip(DATA / "acl" / f"{name}.acl.sjson", unit=0.01)
    decoded = read_acl_clip(REFERENCE / "acl-decoded" / f"{name}.decoded.acl.sjson", unit=0.01)
    assert raw.skeleton.names == decoded.skeleton.names and raw.num_samples == decoded.num_samples
    # ACL composes object space as rtm's qvv_mul does; "matrix" agrees with it unless a parent has
    # non-uniform scale, as in 09_02_with_scale.
    acl = measure_error(raw, decoded, shell=0.03, composition="qvv")
    assert acl.max * 100 == pytest.approx(expect_cm, rel=0.005)
    if worst_bone is not None:
        assert acl.worst_bone_name == worst_bone and acl.worst_time == pytest.approx(worst_time, abs=1e-4)
    matrix = measure_error(raw, decoded, shell=0.03)
    if name == "09_02_with_scale":
        # The head's x scale shears its children under full affine composition: a few percent more error.
        assert 1.02 < matrix.max / acl.max < 1.08
    else:
        assert matrix.max == pytest.approx(acl.max, rel=1e-9)


def test_zero_and_negative_scales_stay_finite_in_both_compositions() -> None:
    rng = np.random.default_rng(6)
    scale = np.ones((4, 3, 3))
    scale[:, 0] = [[0.0, -1.0, 1.0], [-0.5, 0.0, 2.0], [0.0, 0.0, 0.0], [-1.0, -1.0, -1.0]]
    a = _random_clip(rng, 4, [-1, 0, 1], scale)
    b = _random_clip(rng, 4, [-1, 0, 1], scale)
    for composition in ("matrix", "qvv"):
        assert np.all(np.isfinite(measure_error(a, b, composition=composition).errors))
        assert measure_error(a, a, composition=composition).max == 0.0
