"""The null back-end: records each submitted display list (for tests, and to time the front end alone)."""

from __future__ import annotations

from loligo.render.display_list import DisplayList
from loligo.render.models import Geometry


class NullBackend:
    """Keeps the meshes it was given and the last ``keep`` display lists submitted (``submitted``, oldest first)."""

    last_finish_seconds = 0.0

    def __init__(self, keep: int = 8) -> None:
        self.keep = keep
        self.meshes: dict[int, Geometry] = {}
        self.submitted: list[DisplayList] = []

    def upload_meshes(self, meshes: dict[int, Geometry]) -> None:
        self.meshes.update(meshes)

    def submit(self, display: DisplayList) -> None:
        self.submitted = [*self.submitted, display][-self.keep :]

    def close(self) -> None:
        self.submitted = []
