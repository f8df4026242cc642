"""Render back-ends: what turns a display list into pixels. ``null`` records what it was given; ``gl``
draws with OpenGL 3.3 (moderngl) on a headless EGL context."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from loligo.render.display_list import DisplayList
from loligo.render.models import Geometry

BACKENDS = ("null", "gl")


class Backend(Protocol):
    """A back-end: meshes are uploaded once, then each frame's display list is submitted in order."""

    #: Seconds the last submit spent waiting for the device to finish the frame (0 when it does not wait).
    last_finish_seconds: float

    def upload_meshes(self, meshes: dict[int, Geometry]) -> None: ...

    def submit(self, display: DisplayList) -> np.ndarray | None: ...

    def close(self) -> None: ...


def make_backend(name: str, size: tuple[int, int]) -> Backend:
    """The back-end called ``name`` (one of :data:`BACKENDS`) drawing ``size`` (width, height) pixels."""
    if name == "null":
        from loligo.render.backends.null import NullBackend

        return NullBackend()
    if name == "gl":
        from loligo.render.backends.gl import GLBackend

        return GLBackend(size)
    raise ValueError(f"no render back-end {name!r}: expected one of {', '.join(BACKENDS)}")
