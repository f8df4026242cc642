"""One clip on film: the raw clip (as read from its file) and the same clip decoded from its compressed form,
each posed by a scene graph and drawn by its own renderer with one shared camera, optionally side by side."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from loligo.anim.clip import Clip
from loligo.anim.runtime import CompressedClip
from loligo.engine.scene_graph import SceneGraph
from loligo.jobs import JobSystem
from loligo.render.camera import Camera, framing
from loligo.render.models import Geometry, Model, bone_boxes, skinned_model
from loligo.render.renderer import Renderer, Scene

MESH_ID = 2  # the first id after the built-in box and ground
Sampler = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]  # local pose at a time in seconds


@dataclass
class ClipSource:
    """A clip to draw: ``sample(t)`` gives its local pose, on ``skeleton`` parents; ``model``/``meshes`` say
    how it looks (bone boxes, or the file's skinned mesh)."""

    name: str
    sample: Sampler
    parents: np.ndarray
    duration: float


def model_for(path: Path, skeleton_clip: Clip | CompressedClip, unit: float) -> tuple[Model, dict[int, Geometry]]:
    """The file's skinned mesh where it has one (glTF), else the bone boxes of the clip's first frame."""
    if path.suffix.lower() in (".gltf", ".glb"):
        from loligo.io.gltf_mesh import read_skinned_mesh

        mesh = read_skinned_mesh(path, unit)
        if mesh is not None:
            model, geometry = skinned_model(mesh, skeleton_clip.skeleton, MESH_ID)
            return model, {MESH_ID: geometry}
    return bone_boxes(skeleton_clip.skeleton, skeleton_clip.sample(0.0)), {}


class ClipFilm:
    """Renders ``sources`` (one or two: raw, decoded) of one clip with ``model`` at ``size`` pixels per source,
    the images side by side; the camera frames the clip's whole motion. Use as a context manager."""

    def __init__(self, sources: list[ClipSource], model: Model, meshes: dict[int, Geometry], size: tuple[int, int],
                 backend: str = "gl") -> None:  # fmt: skip
        self.sources = sources
        self.jobs = JobSystem(1)
        self.graphs = [self._graph(s) for s in sources]
        color = (
            np.array([[0.85, 0.35, 0.3]], np.float32) if not model.skinned else np.array([[0.7, 0.7, 0.72]], np.float32)
        )
        camera = self._camera(sources[0], self.graphs[0], model, size)
        self.renderers = [
            Renderer(Scene(g, [model], np.zeros(1, np.int64), color, meshes), backend, size, camera, self.jobs)
            for g in self.graphs
        ]

    def _graph(self, source: ClipSource) -> SceneGraph:
        placement = np.eye(3, 4, dtype=np.float32)[None]
        return SceneGraph(source.parents, np.array([0, len(source.parents)]), placement, self.jobs, 1)

    @staticmethod
    def _camera(source: ClipSource, graph: SceneGraph, model: Model, size: tuple[int, int]) -> Camera:
        """A camera seeing the clip's centre bone all through the clip."""
        centres = []
        for t in np.linspace(0.0, source.duration, 24):
            graph.update(*(np.ascontiguousarray(a, np.float32) for a in source.sample(float(t))))
            centres.append(graph.world[model.centre_bone, :, 3].astype(np.float64))
        lo, hi = np.min(centres, axis=0), np.max(centres, axis=0)
        reach = np.linalg.norm(graph.world[:, :, 3] - graph.world[model.centre_bone, :, 3], axis=1).max()
        return framing((lo + hi) / 2.0, float(np.linalg.norm(hi - lo)) / 2.0 + float(reach) + 0.3, size[0] / size[1])

    def __enter__(self) -> ClipFilm:
        return self

    def __exit__(self, *exc: object) -> None:
        for r in self.renderers:
            r.close()
        self.jobs.close()

    def frame(self, t: float) -> np.ndarray:
        """The image at clip time ``t`` seconds: each source's view, left to right."""
        images = []
        for source, graph, renderer in zip(self.sources, self.graphs, self.renderers, strict=True):
            graph.update(*(np.ascontiguousarray(a, np.float32) for a in source.sample(t)))
            images.append(renderer.render_frame())
        return np.hstack(images)

    def frames(self, fps: float) -> Iterator[np.ndarray]:
        """Every frame of the clip at ``fps``, from 0 to its duration."""
        count = max(1, int(round(self.sources[0].duration * fps)) + 1)
        for i in range(count):
            yield self.frame(min(i / fps, self.sources[0].duration))


def raw_source(clip: Clip) -> ClipSource:
    return ClipSource(f"{clip.name} (raw)", clip.sample, clip.skeleton.parents, clip.duration)


def decoded_source(clip: CompressedClip) -> ClipSource:
    return ClipSource(f"{clip.name} (decoded)", clip.sample, clip.layout.parents, clip.duration)
