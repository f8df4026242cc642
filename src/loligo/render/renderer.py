"""The renderer of a scene: gather (parallel jobs, one RenderContext each), merge-n-sort, display-list
building (parallel jobs), submit to a back-end; each pass a profiler scope (``Renderer::gather``,
``Renderer::merge_sort``, ``Renderer::build_display_lists``, ``Renderer::submit``).

    with World(clips) as world:
        populate(world, 1000)
        world.frame(0.0)
        with Renderer(world, backend="gl", size=(640, 360)) as renderer:
            image = renderer.render_frame()      # (360, 640, 3) uint8; None from the null back-end
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, field
from time import perf_counter

import numpy as np

from loligo import profiler
from loligo.engine.scene_graph import SceneGraph
from loligo.engine.world import World
from loligo.jobs import JobSystem
from loligo.render.backends import Backend, make_backend
from loligo.render.camera import Camera, framing
from loligo.render.context import CLEAR_COLOR, CLEAR_DEPTH, STATE_RECORD, RenderContext
from loligo.render.display_list import DisplayList, build_display_list
from loligo.render.gather import GatherInput, ModelTable, gather, pack_colors
from loligo.render.merge_sort import merge_sort
from loligo.render.models import (
    BOX_MESH,
    GROUND_MESH,
    MATERIAL_IDS,
    Geometry,
    Model,
    bone_boxes,
    box_geometry,
    ground_geometry,
)
from loligo.render.sort_key import DEFAULT_LAYOUT, SortKeyLayout

PASSES = ("Renderer::gather", "Renderer::merge_sort", "Renderer::build_display_lists", "Renderer::submit")
BACKGROUND = (0.62, 0.70, 0.78, 1.0)
LIGHT = (0.45, 0.8, 0.35)
GROUND = (0.30, 0.30, 0.27)  # linear RGB
PROP = (0.95, 0.75, 0.05)  # linear RGB: a gold no golden-ratio clothing hue comes close to
CROWD_FRAMING = 0.35  # of a crowd's half width: what the default camera keeps in view at its centre


@dataclass
class Scene:
    """What the renderer draws: the units of a scene ``graph`` (its ``world`` matrices are read at each frame),
    each unit's model (``unit_model (units,)`` into ``models``), colour ``(units, 3)`` and the meshes the models
    use beyond the built-in box and ground (``meshes``: id -> geometry)."""

    graph: SceneGraph
    models: list[Model]
    unit_model: np.ndarray
    unit_color: np.ndarray
    meshes: dict[int, Geometry] = field(default_factory=dict)

    @classmethod
    def of_world(
        cls, world: World, models: dict[int, Model] | None = None, meshes: dict[int, Geometry] | None = None
    ) -> Scene:
        """The scene of a :class:`World`: each clip's model is ``models[clip]`` if given, else the bone boxes of
        its first frame; each unit gets a colour of its own."""
        clips = world.player.clips
        chosen = [(models or {}).get(i) or bone_boxes(c.skeleton, c.sample(0.0)) for i, c in enumerate(clips)]
        unit_model = np.asarray(world.player.batch.clip_indices, np.int64)
        return cls(world.scene_graph, chosen, unit_model, unit_colors(len(unit_model)), dict(meshes or {}))


def unit_colors(n: int) -> np.ndarray:
    """``n`` distinct clothing colours ``(n, 3)`` (hues a golden-ratio step apart), in linear RGB."""
    hues = [colorsys.hsv_to_rgb((i * 0.618034) % 1.0, 0.55, 0.85) for i in range(n)]
    return np.array(hues, np.float32).reshape(n, 3) ** 2.2


@dataclass
class RenderTimes:
    """Wall seconds of the last frame's passes; ``gpu`` is the back-end finishing the frame (readback)."""

    gather: float = 0.0
    merge_sort: float = 0.0
    build: float = 0.0
    submit: float = 0.0
    gpu: float = 0.0

    @property
    def front_end(self) -> float:
        return self.gather + self.merge_sort + self.build


class Renderer:
    """Renders ``scene`` (a :class:`Scene`, or a :class:`World` whose clips are drawn as bone boxes) with
    ``backend`` (``"null"``, ``"gl"`` or a :class:`Backend`) at ``size`` (width, height) pixels.

    ``camera`` defaults to one framing the units of the first frame. Gathering runs ``gather_jobs`` jobs and
    display-list building ``build_jobs`` jobs (default: two per thread) on ``jobs`` (default: the world's job
    system). ``layout`` is the sort key layout (it needs the fields viewport, layer, translucent, depth and
    material, and the layers opaque and translucent).
    """

    def __init__(
        self,
        scene: Scene | World,
        backend: str | Backend = "null",
        size: tuple[int, int] = (640, 360),
        camera: Camera | None = None,
        jobs: JobSystem | None = None,
        gather_jobs: int | None = None,
        build_jobs: int | None = None,
        layout: SortKeyLayout = DEFAULT_LAYOUT,
        recorder: profiler.Recorder = profiler.recorder,
    ) -> None:
        if isinstance(scene, World):
            jobs = jobs or scene.jobs
            scene = Scene.of_world(scene)
        self.scene = scene
        self._own_jobs = jobs is None  # closed with the renderer
        self.jobs = jobs or JobSystem(1)
        self.size = getattr(backend, "size", None) or size  # a back-end made for a size draws that size
        self.camera = camera
        self.gather_jobs = gather_jobs or 2 * self.jobs.threads
        self.build_jobs = build_jobs or 2 * self.jobs.threads
        self.layout = layout
        self.recorder = recorder
        self.table = ModelTable.of(scene.models)
        self.contexts = [RenderContext(i) for i in range(self.gather_jobs + 1)]  # 0: camera and ground
        joints = np.diff(self.table.joint_start)[scene.unit_model]
        self.unit_skin = np.concatenate([[0], np.cumsum(joints)[:-1]]).astype(np.int64)
        # One identity row after the palette: props ride on it (a negative bone row reads the palette).
        self.skin = np.zeros((int(joints.sum()) + 1, 3, 4), np.float32)
        self.skin[-1] = np.eye(3, 4)
        self.props = np.zeros((0, 3, 4), np.float32)
        self.prop_color = pack_colors(np.array([PROP]))[0]
        self.unit_centre = scene.graph.unit_offsets[:-1] + self.table.centre_bone[scene.unit_model]
        self.unit_color = pack_colors(scene.unit_color)
        self.shapes = np.concatenate([self.table.shapes, np.zeros((1, 3, 4), np.float32)])  # the last: the ground
        self.times = RenderTimes()
        self.last: DisplayList | None = None
        self.backend = make_backend(backend, size) if isinstance(backend, str) else backend
        self.backend.upload_meshes({BOX_MESH: box_geometry(), GROUND_MESH: ground_geometry(), **scene.meshes})

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self.backend.close()
        if self._own_jobs:
            self.jobs.close()

    def set_props(self, centres: np.ndarray, size: float = 0.3, color: tuple[float, float, float] = PROP) -> None:
        """Draw a cube ``size`` metres wide at each of ``centres (n, 3)`` (world space, on no unit) in ``color``
        (linear RGB) from the next frame on, in place of the previous props."""
        centres = np.asarray(centres, np.float32).reshape(-1, 3)
        self.props = np.zeros((len(centres), 3, 4), np.float32)
        self.props[:, :, :3] = np.eye(3) * size
        self.props[:, :, 3] = centres
        self.prop_color = pack_colors(np.array([color]))[0]

    def frame_camera(self) -> Camera:
        """A camera over the units of the current frame: one or a few seen whole; a large crowd seen from
        above its near edge, filling the picture and fading into the fog (the far units are culled by the
        frustum's sides)."""
        centres = self.scene.graph.world[self.unit_centre, :, 3].astype(np.float64)
        lo, hi = (centres.min(axis=0), centres.max(axis=0)) if len(centres) else (np.zeros(3), np.zeros(3))
        centre = (lo + hi) / 2.0
        centre[1] = 0.8
        half = float(np.max(hi - lo)) / 2.0
        camera = framing(centre, CROWD_FRAMING * half + 1.8, self.size[0] / self.size[1])
        camera.far = max(camera.far, float(np.linalg.norm(np.subtract(camera.eye, centre))) + 1.5 * half + 5.0)
        return camera

    def render_frame(self) -> np.ndarray | None:
        """Draw the scene as it is after the last scene graph update; the back-end's image (``(height, width,
        3)`` uint8) or None. :attr:`times` holds the passes' wall seconds, :attr:`last` the display list."""
        if self.camera is None:
            self.camera = self.frame_camera()
        scope = self.recorder.scope
        t0 = perf_counter()
        with scope(PASSES[0]):
            self._gather()
        t1 = perf_counter()
        with scope(PASSES[1]):
            stream = merge_sort(self.contexts, self.jobs)
        t2 = perf_counter()
        with scope(PASSES[2]):
            display = build_display_list(stream, self.contexts, self.jobs, self.build_jobs, scope)
            display.bones, display.skin, display.shapes = self.scene.graph.world, self.skin, self.shapes
        t3 = perf_counter()
        with scope(PASSES[3]):
            image = self.backend.submit(display)
        t4 = perf_counter()
        gpu = self.backend.last_finish_seconds
        self.times = RenderTimes(t1 - t0, t2 - t1, t3 - t2, t4 - t3 - gpu, gpu)
        self.last = display
        return image

    def _gather(self) -> None:
        scene, cam = self.scene, self.camera
        assert cam is not None
        for ctx in self.contexts:
            ctx.reset()
        self._setup(self.contexts[0], cam)
        job = GatherInput.of(scene.graph.world, scene.graph.unit_offsets, scene.unit_model, self.unit_skin,
                             self.unit_color, self.unit_centre, self.table, cam, self.layout, self.skin)  # fmt: skip
        units = len(scene.unit_model)
        bounds = np.linspace(0, units, len(self.contexts)).astype(np.int64)
        scope = self.recorder.scope

        def run(i: int) -> None:
            with scope("gather"):
                gather(job, self.contexts[i + 1], int(bounds[i]), int(bounds[i + 1]))

        self.jobs.wait([self.jobs.submit(run, i, name=f"gather[{i}]") for i in range(len(self.contexts) - 1)])

    def _setup(self, ctx: RenderContext, cam: Camera) -> None:
        """The frame's state command (target, viewport, clear, camera) and the ground, into context 0."""
        w, h = self.size
        state = np.zeros((), STATE_RECORD)
        state["viewport"], state["clear"], state["clear_flags"] = (0, 0, w, h), BACKGROUND, CLEAR_COLOR | CLEAR_DEPTH
        state["view_proj"], state["eye"] = cam.view_proj(), cam.eye
        state["light"] = np.asarray(LIGHT) / np.linalg.norm(LIGHT)
        state["fog_distance"] = cam.far
        ctx.state(int(self.layout.pack(viewport=0)), state)
        self.shapes = np.concatenate([self.table.shapes, self.props, self.shapes[-1:]])  # the last: the ground
        extent = 2.0 * cam.far
        self.shapes[-1] = [[extent, 0, 0, cam.target[0]], [0, 1, 0, 0], [0, 0, extent, cam.target[2]]]
        ground = ctx.reserve_instances(1)
        ground[0] = len(self.shapes) - 1, -1.0, pack_colors(np.array([GROUND]))[0], 0.0  # bone row unused
        key = self.layout.pack(viewport=0, layer=self.layout.layer("background"), material=MATERIAL_IDS["ground"])
        ctx.draws(key.reshape(1), GROUND_MESH, MATERIAL_IDS["ground"], np.array([ctx.num_instances - 1]), np.array([1]))
        if len(self.props):
            rows = ctx.reserve_instances(len(self.props))
            rows[:, 0] = len(self.table.shapes) + np.arange(len(self.props))
            rows[:, 1], rows[:, 2], rows[:, 3] = -len(self.skin), self.prop_color, 0.0  # -1 - (len - 1): identity
            key = self.layout.pack(viewport=0, layer=self.layout.layer("opaque"), material=MATERIAL_IDS["prop"])
            ctx.draws(key.reshape(1), BOX_MESH, MATERIAL_IDS["prop"], np.array([ctx.num_instances - len(rows)]),
                      np.array([len(rows)]))  # fmt: skip
