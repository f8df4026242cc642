"""The renderer (``loligo.render``) drawing a script's world: one :class:`Renderer` over the clip pools' scene
graph, made again when the pools grow (the graph is new then). Free pool instances have zero placements, so
their boxes collapse to a point."""

from __future__ import annotations

import numpy as np

from loligo import profiler
from loligo.render import Camera, Renderer, Scene, bone_boxes
from loligo.render.renderer import unit_colors
from loligo.script.clip_pools import ClipPools


class ScriptRenderer:
    """Renders the pools' instances with ``backend`` (``"null"`` or ``"gl"``) at ``size`` (width, height)."""

    def __init__(self, pools: ClipPools, backend: str, size: tuple[int, int], recorder: profiler.Recorder) -> None:
        self.pools, self.backend, self.size, self.recorder = pools, backend, size, recorder
        self.models = [bone_boxes(c.skeleton, c.sample(0.0)) for c in pools.clips]
        self.camera: Camera | None = None  # None: framed on the units at the first frame drawn
        self.renderer: Renderer | None = None
        self.image: np.ndarray | None = None

    def set_camera(self, eye: tuple[float, float, float], target: tuple[float, float, float]) -> None:
        self.camera = Camera(eye=eye, target=target, aspect=self.size[0] / self.size[1])
        if self.renderer is not None:
            self.renderer.camera = self.camera

    @property
    def draws(self) -> int:
        return self.renderer.last.draws if self.renderer is not None and self.renderer.last is not None else 0

    def render(self) -> None:
        """Draw the frame the pools' scene graph holds (after the engine's frame)."""
        graph = self.pools.graph
        if graph is None:
            return
        if self.renderer is None or self.renderer.scene.graph is not graph:
            self.close()
            unit_model = np.repeat(np.arange(len(self.pools.clips)), self.pools.capacity)
            scene = Scene(graph, self.models, unit_model, unit_colors(len(unit_model)))
            self.renderer = Renderer(scene, self.backend, self.size, self.camera, self.pools.jobs,
                                     recorder=self.recorder)  # fmt: skip
        self.image = self.renderer.render_frame()
        self.camera = self.renderer.camera

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
