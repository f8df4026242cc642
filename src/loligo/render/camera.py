"""A perspective camera: view and projection matrices (OpenGL clip space, right-handed, +Y up), the view
frustum's planes for culling, and world-to-pixel projection (what the tests check the rendered pixels against)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Camera:
    """``eye`` looks at ``target`` (metres) with vertical field of view ``fov_y`` degrees; ``near`` and ``far``
    clip distances in metres; ``aspect`` is width / height."""

    eye: tuple[float, float, float] = (0.0, 2.0, 6.0)
    target: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 45.0
    aspect: float = 16 / 9
    near: float = 0.1
    far: float = 200.0

    @property
    def forward(self) -> np.ndarray:
        f = np.subtract(self.target, self.eye).astype(np.float64)
        return f / np.linalg.norm(f)

    def view(self) -> np.ndarray:
        """World -> view (4, 4): the camera at the origin looking down -Z."""
        f = self.forward
        up = np.array([0.0, 1.0, 0.0]) if abs(f[1]) < 0.999 else np.array([0.0, 0.0, -1.0])
        s = np.cross(f, up)
        s /= np.linalg.norm(s)
        u = np.cross(s, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u, -f
        m[:3, 3] = -m[:3, :3] @ np.asarray(self.eye, dtype=np.float64)
        return m

    def projection(self) -> np.ndarray:
        t = 1.0 / np.tan(np.radians(self.fov_y) / 2.0)
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0], m[1, 1] = t / self.aspect, t
        m[2, 2], m[2, 3], m[3, 2] = (f + n) / (n - f), 2.0 * f * n / (n - f), -1.0
        return m

    def view_proj(self) -> np.ndarray:
        return self.projection() @ self.view()

    def frustum_planes(self) -> np.ndarray:
        """The six planes ``(6, 4)`` ``a x + b y + c z + d >= 0`` inside, normals of unit length."""
        m = self.view_proj()
        planes = np.array([m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]])
        return planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)

    def to_pixels(self, points: np.ndarray, width: int, height: int) -> np.ndarray:
        """Pixel coordinates ``(..., 2)`` (x right, y down from the top-left corner) of world ``points (..., 3)``."""
        p = np.asarray(points, dtype=np.float64)
        clip = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1) @ self.view_proj().T
        ndc = clip[..., :2] / clip[..., 3:4]
        return np.stack([(ndc[..., 0] + 1.0) * 0.5 * width, (1.0 - ndc[..., 1]) * 0.5 * height], axis=-1)


def framing(center: np.ndarray, radius: float, aspect: float, fov_y: float = 40.0, elevation: float = 28.0) -> Camera:
    """A camera that sees a sphere (``center``, ``radius`` metres) whole, from above at ``elevation`` degrees
    and a quarter turn round to one side."""
    fit = radius / np.tan(np.radians(min(fov_y, fov_y * aspect) / 2.0))
    e, a = np.radians(elevation), np.radians(35.0)
    direction = np.array([np.sin(a) * np.cos(e), np.sin(e), np.cos(a) * np.cos(e)])
    eye = np.asarray(center, dtype=np.float64) + direction * fit
    return Camera(
        tuple(eye), tuple(np.asarray(center, float)), fov_y, aspect, max(0.05, fit - 3 * radius), fit + 3 * radius
    )
