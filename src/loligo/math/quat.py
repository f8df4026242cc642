"""Unit quaternions stored ``(x, y, z, w)``, Hamilton product, vectorised over any leading axes.

``quat_mul(a, b)`` is the rotation that applies ``b`` first, then ``a`` (as matrices: ``A @ B``).
"""

from __future__ import annotations

import numpy as np

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` (apply ``b``, then ``a``); shapes broadcast, last axis 4."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b), -1, 0)
    return np.stack(
        (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ),
        axis=-1,
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse of a unit quaternion)."""
    q = np.asarray(q)
    return np.concatenate((-q[..., :3], q[..., 3:]), axis=-1)


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Scale to unit length; a zero quaternion becomes the identity."""
    q = np.asarray(q, dtype=np.float64)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    out = np.where(n > 0.0, q / np.where(n > 0.0, n, 1.0), IDENTITY)
    return out


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v (..., 3)`` by unit quaternions ``q (..., 4)``."""
    q = np.asarray(q)
    v = np.asarray(v)
    u = q[..., :3]
    w = q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of unit quaternions ``(..., 4)``."""
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    m = np.stack(
        (
            1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
            2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
            2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy),
        ),
        axis=-1,
    )  # fmt: skip
    return m.reshape(m.shape[:-1] + (3, 3))


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` of rotation matrices ``(..., 3, 3)`` (Shepperd's method, w >= 0)."""
    m = np.asarray(m, dtype=np.float64)
    flat = m.reshape(-1, 3, 3)
    out = np.empty((flat.shape[0], 4))
    tr = flat[:, 0, 0] + flat[:, 1, 1] + flat[:, 2, 2]
    diag = np.stack((flat[:, 0, 0], flat[:, 1, 1], flat[:, 2, 2]), axis=-1)
    # Pick the numerically largest of w, x, y, z to divide by.
    choice = np.argmax(np.concatenate((diag, tr[:, None]), axis=-1), axis=-1)
    for c in range(4):
        sel = choice == c
        if not np.any(sel):
            continue
        a = flat[sel]
        if c == 3:
            s = np.sqrt(1.0 + tr[sel]) * 2.0
            q = np.stack(
                ((a[:, 2, 1] - a[:, 1, 2]) / s, (a[:, 0, 2] - a[:, 2, 0]) / s, (a[:, 1, 0] - a[:, 0, 1]) / s, s / 4),
                axis=-1,
            )
        else:
            i, j, k = c, (c + 1) % 3, (c + 2) % 3
            s = np.sqrt(np.maximum(1.0 + a[:, i, i] - a[:, j, j] - a[:, k, k], 0.0)) * 2.0
            q = np.empty((a.shape[0], 4))
            q[:, i] = s / 4
            q[:, j] = (a[:, j, i] + a[:, i, j]) / s
            q[:, k] = (a[:, k, i] + a[:, i, k]) / s
            q[:, 3] = (a[:, k, j] - a[:, j, k]) / s
        out[sel] = q
    out *= np.where(out[:, 3:] < 0.0, -1.0, 1.0)
    return quat_normalize(out).reshape(m.shape[:-2] + (4,))


_AXES = {"X": np.array([1.0, 0.0, 0.0]), "Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0.0, 1.0])}


def quat_from_axis_angle(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Quaternions of rotations by ``angle`` radians about unit ``axis``; shapes broadcast."""
    half = 0.5 * np.asarray(angle, dtype=np.float64)[..., None]
    return np.concatenate((np.asarray(axis) * np.sin(half), np.cos(half)), axis=-1)


def quat_from_euler(angles: np.ndarray, order: str) -> np.ndarray:
    """Quaternions of intrinsic Euler rotations, radians ``(..., 3)`` in the order written (BVH style).

    ``order="ZXY"`` means ``R = Rz(a0) @ Rx(a1) @ Ry(a2)``: the channel written first is the outermost.
    """
    angles = np.asarray(angles, dtype=np.float64)
    order = order.upper()
    q = np.broadcast_to(IDENTITY, angles.shape[:-1] + (4,))
    for i, ax in enumerate(order):
        q = quat_mul(q, quat_from_axis_angle(_AXES[ax], angles[..., i]))
    return q


def quat_to_euler(q: np.ndarray, order: str) -> np.ndarray:
    """Intrinsic Euler angles (radians, ``(..., 3)``) in ``order`` such that ``quat_from_euler`` gives ``q`` back.

    Works for any of the six Tait-Bryan orders (each axis once).
    """
    order = order.upper()
    idx = ["XYZ".index(c) for c in order]
    i, j, k = idx
    m = quat_to_matrix(q)
    # Parity of the permutation decides the signs of the off-diagonal terms.
    sign = 1.0 if (j - i) % 3 == 1 else -1.0
    a1 = np.arcsin(np.clip(sign * m[..., i, k], -1.0, 1.0))
    a0 = np.arctan2(-sign * m[..., j, k], m[..., k, k])
    a2 = np.arctan2(-sign * m[..., i, j], m[..., i, i])
    # Gimbal lock: put all of the rotation in the first angle.
    lock = np.abs(sign * m[..., i, k]) > 1.0 - 1e-12
    if np.any(lock):
        a2 = np.where(lock, 0.0, a2)
        a0 = np.where(lock, np.arctan2(sign * m[..., k, j], m[..., j, j]), a0)
    return np.stack((a0, a1, a2), axis=-1)


def make_continuous(q: np.ndarray, axis: int = 0) -> np.ndarray:
    """Flip signs along ``axis`` so that consecutive quaternions lie in the same hemisphere."""
    q = np.array(q, dtype=np.float64, copy=True)
    q = np.moveaxis(q, axis, 0)
    if q.shape[0] > 1:
        dots = np.einsum("...i,...i->...", q[1:], q[:-1])
        flips = np.cumprod(np.where(dots < 0.0, -1.0, 1.0), axis=0)
        q[1:] *= flips[..., None]
    return np.moveaxis(q, 0, axis)


def quat_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle in radians of the rotation between unit quaternions ``a`` and ``b`` (sign-insensitive)."""
    d = np.abs(np.einsum("...i,...i->...", a, b))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def quat_slerp(a: np.ndarray, b: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Spherical interpolation from ``a`` to ``b`` at ``u`` in 0..1, along the shorter arc."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)[..., None]
    d = np.einsum("...i,...i->...", a, b)[..., None]
    b = np.where(d < 0.0, -b, b)
    d = np.abs(d)
    theta = np.arccos(np.clip(d, -1.0, 1.0))
    s = np.sin(theta)
    near = s < 1e-9
    safe_s = np.where(near, 1.0, s)
    wa = np.where(near, 1.0 - u, np.sin((1.0 - u) * theta) / safe_s)
    wb = np.where(near, u, np.sin(u * theta) / safe_s)
    return quat_normalize(wa * a + wb * b)


def quat_nlerp(a: np.ndarray, b: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Normalised linear interpolation along the shorter arc."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)[..., None]
    d = np.einsum("...i,...i->...", a, b)[..., None]
    b = np.where(d < 0.0, -b, b)
    return quat_normalize((1.0 - u) * a + u * b)
