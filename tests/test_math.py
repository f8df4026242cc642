import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from loligo.math.quat import (
    make_continuous,
    matrix_to_quat,
    quat_angle,
    quat_conj,
    quat_from_euler,
    quat_mul,
    quat_normalize,
    quat_rotate,
    quat_slerp,
    quat_to_euler,
    quat_to_matrix,
)

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]


def _random_quats(n: int, seed: int = 0) -> np.ndarray:
    return quat_normalize(np.random.default_rng(seed).normal(size=(n, 4)))


def test_product_and_rotation_agree_with_scipy() -> None:
    a, b = _random_quats(200, 1), _random_quats(200, 2)
    v = np.random.default_rng(3).normal(size=(200, 3))
    expect = (Rotation.from_quat(a) * Rotation.from_quat(b)).as_quat()
    assert np.max(quat_angle(quat_mul(a, b), expect)) < 1e-6
    assert np.allclose(quat_rotate(a, v), Rotation.from_quat(a).apply(v))
    assert np.allclose(quat_to_matrix(a), Rotation.from_quat(a).as_matrix())
    assert np.allclose(quat_mul(a, quat_conj(a)), [0, 0, 0, 1])


def test_matrix_round_trip_keeps_the_rotation() -> None:
    q = _random_quats(1000)
    assert np.max(quat_angle(q, matrix_to_quat(quat_to_matrix(q)))) < 1e-6


@settings(max_examples=200, deadline=None)
@given(
    st.sampled_from(ORDERS),
    st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
)
def test_euler_round_trip_in_every_order(order: str, angles: list[float]) -> None:
    q = quat_from_euler(np.array(angles), order)
    assert np.allclose(quat_from_euler(np.array(angles), order), Rotation.from_euler(order, angles).as_quat()) or (
        np.allclose(-q, Rotation.from_euler(order, angles).as_quat())
    )
    back = quat_from_euler(quat_to_euler(q, order), order)
    assert quat_angle(q, back) < 1e-6


def test_euler_at_gimbal_lock() -> None:
    for order in ORDERS:
        q = quat_from_euler(np.array([0.3, np.pi / 2, -0.7]), order)
        assert quat_angle(q, quat_from_euler(quat_to_euler(q, order), order)) < 1e-6


def test_make_continuous_removes_sign_flips() -> None:
    q = _random_quats(1, 5)[0]
    seq = np.array([q, -q, q, -q])
    out = make_continuous(seq)
    assert np.allclose(out, q)


def test_slerp_midpoint_halves_the_angle() -> None:
    a = np.array([0.0, 0.0, 0.0, 1.0])
    b = quat_from_euler(np.array([0.0, 0.0, 1.0]), "XYZ")
    mid = quat_slerp(a, b, 0.5)
    assert np.isclose(quat_angle(a, mid), 0.5)
