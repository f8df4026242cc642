"""Affine transforms from (rotation, translation, scale) and forward kinematics."""

from __future__ import annotations

import numpy as np

from loligo.math.quat import quat_to_matrix


def compose_matrices(rotations: np.ndarray, translations: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """4x4 matrices ``T @ R @ S`` of local transforms; inputs ``(..., 4)``, ``(..., 3)``, ``(..., 3)``."""
    shape = np.broadcast_shapes(rotations.shape[:-1], translations.shape[:-1], scales.shape[:-1])
    m = np.zeros(shape + (4, 4))
    m[..., :3, :3] = quat_to_matrix(rotations) * np.asarray(scales, dtype=np.float64)[..., None, :]
    m[..., :3, 3] = translations
    m[..., 3, 3] = 1.0
    return m


def forward_kinematics(local: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Object-space matrices ``(..., B, 4, 4)`` from local ones, bones parents first (``parents[i] < i``).

    Composed as full affine matrices, so negative and non-uniform scale are exact (as ACL does through
    3x4 matrices).
    """
    world = np.empty_like(local)
    for b, p in enumerate(parents):
        if p < 0:
            world[..., b, :, :] = local[..., b, :, :]
        else:
            world[..., b, :, :] = world[..., p, :, :] @ local[..., b, :, :]
    return world
