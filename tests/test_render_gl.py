"""The GL back-end (moderngl on headless EGL, Mesa llvmpipe) end to end: a box lands on the pixels the camera
math says, the crowd shows where its characters stand, `loligo render` of a clip raw vs decoded at 0.01 cm,
the skinned glTF meshes, the video files, and a clear error when GL is missing. Images are small: the CPU draws."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from conftest import DATA
from PIL import Image

from loligo.data import compiled_clips
from loligo.engine import World
from loligo.engine.crowd import populate
from loligo.engine.scene_graph import SceneGraph
from loligo.jobs import JobSystem
from loligo.profiler.chrome_trace import load_chrome_trace
from loligo.render import PASSES, Camera, Model, Renderer, Scene
from loligo.render.models import BOX_MESH, MATERIAL_IDS

SIZE = (320, 180)


def _loligo(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "loligo", *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "COLUMNS": "120", **(env or {})})  # fmt: skip


def _box_scene(jobs: JobSystem, centre: tuple[float, float, float], half: float) -> Scene:
    """One unit of one bone at ``centre`` carrying a red cube ``2 half`` metres wide."""
    placement = np.eye(3, 4, dtype=np.float32)[None].copy()
    placement[0, :, 3] = centre
    graph = SceneGraph(np.array([-1]), np.array([0, 1]), placement, jobs, 1)
    graph.update(np.array([[0, 0, 0, 1]], np.float32), np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
    shape = np.zeros((1, 3, 4), np.float32)
    shape[0, :, :3] = np.eye(3) * 2 * half
    model = Model(BOX_MESH, MATERIAL_IDS["character"], shape, np.zeros(1, np.int32), 2 * half)
    return Scene(graph, [model], np.zeros(1, np.int64), np.array([[1.0, 0.0, 0.0]], np.float32))


def test_a_box_lands_where_the_camera_math_says() -> None:
    centre, half = (1.0, 0.5, -2.0), 0.25
    camera = Camera(eye=(0.0, 1.5, 3.0), target=(0.5, 0.5, -1.0), fov_y=50.0, aspect=SIZE[0] / SIZE[1], far=50.0)
    with JobSystem(1) as jobs, Renderer(_box_scene(jobs, centre, half), "gl", SIZE, camera, jobs) as renderer:
        image = renderer.render_frame()
    assert image.shape == (SIZE[1], SIZE[0], 3) and image.dtype == np.uint8
    red = (image[..., 0] > 120) & (image[..., 1] < 90) & (image[..., 2] < 90)
    ys, xs = np.nonzero(red)
    expected = camera.to_pixels(np.array(centre), *SIZE)
    assert abs(xs.mean() - expected[0]) < 2.0 and abs(ys.mean() - expected[1]) < 2.0
    corners = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)]) + centre
    pixels = camera.to_pixels(corners, *SIZE)
    # The red pixels fill the projected corners' bounding box (within a pixel) and nothing outside it.
    assert xs.min() >= pixels[:, 0].min() - 1 and xs.max() <= pixels[:, 0].max() + 1
    assert ys.min() >= pixels[:, 1].min() - 1 and ys.max() <= pixels[:, 1].max() + 1
    assert xs.max() - xs.min() > 0.8 * np.ptp(pixels[:, 0]) and ys.max() - ys.min() > 0.8 * np.ptp(pixels[:, 1])


def test_a_crowd_frame_differs_from_the_background_where_the_characters_stand() -> None:
    with World(compiled_clips(), 2) as world:
        populate(world, 16)
        world.frame(0.5)
        with Renderer(world, "gl", SIZE) as renderer:
            crowd = renderer.render_frame().astype(int)
            camera = renderer.camera
            pelvis = world.scene_graph.world[renderer.unit_centre, :, 3]
        nobody = SceneGraph(np.zeros(0), np.zeros(1), np.zeros((0, 3, 4)), world.jobs)
        empty = Scene(nobody, renderer.scene.models, np.zeros(0, np.int64), np.zeros((0, 3), np.float32))
        with Renderer(empty, "gl", SIZE, camera, world.jobs) as renderer:
            ground = renderer.render_frame().astype(int)
    changed = np.abs(crowd - ground).max(axis=-1) > 12
    pixels = camera.to_pixels(pelvis, *SIZE).round().astype(int)
    seen = [(x, y) for x, y in pixels if 3 <= x < SIZE[0] - 3 and 3 <= y < SIZE[1] - 3]
    assert len(seen) >= len(pixels) / 2
    for x, y in seen:
        assert changed[y - 3 : y + 4, x - 3 : x + 4].any(), (x, y)
    assert 0.01 < changed.mean() < 0.5


@pytest.mark.parametrize(("file", "unit"), [("bvh/12_01.bvh", "0.056444"), ("gltf/cesium_man.gltf", "m")])
def test_render_of_a_clip_raw_vs_decoded_at_a_hundredth_of_a_cm(tmp_path: Path, file: str, unit: str) -> None:
    out = tmp_path / "compare.png"
    done = _loligo("render", str(DATA / file), "--unit", unit, "--compare", "--error", "0.01cm", "--size", "240x180",
                   "--time", "1.0", "-o", str(out))  # fmt: skip
    assert done.returncode == 0, done.stderr
    image = np.asarray(Image.open(out)).astype(int)
    assert image.shape == (180, 480, 3)
    raw, decoded = image[:, :240], image[:, 240:]
    background = np.abs(raw - raw[0:1, 0:1]).max(axis=-1) > 40
    assert background.sum() > 150  # the character is there (boxes, or the skinned mesh)
    assert (np.abs(raw - decoded).max(axis=-1) > 24).sum() <= 6


def test_videos_of_a_clip_and_the_crowd(tmp_path: Path) -> None:
    gif = tmp_path / "fox.gif"
    done = _loligo("render", str(DATA / "gltf/Fox.glb"), "--clip", "1", "--unit", "cm", "--size", "160x90", "--fps",
                   "12", "-o", str(gif))  # fmt: skip
    assert done.returncode == 0, done.stderr
    with Image.open(gif) as image:
        assert image.n_frames == 9 and image.size == (160, 90)  # 0.71 s at 12 fps: 8.5 periods, both ends
    mp4 = tmp_path / "crowd.mp4"
    png = tmp_path / "crowd.png"
    done = _loligo("demo", "--characters", "20", "--frames", "6", "--threads", "2", "--size", "160x90",
                   "--video", str(mp4), "--render", str(png), "--profile", str(tmp_path / "trace.json"))  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert f"wrote {mp4}" in done.stdout and f"wrote {png}" in done.stdout
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    assert tuple(meta["size"]) == (160, 90) and sum(1 for _ in reader) == 6
    picture = np.asarray(Image.open(png)).astype(int)
    assert picture.shape == (90, 160, 3)
    colourful = np.ptp(picture, axis=-1) > 60  # the characters' clothes; the sky and the ground are greyish
    assert colourful.mean() > 0.005
    assert sorted(p.name for p in tmp_path.iterdir()) == ["crowd.mp4", "crowd.png", "fox.gif", "trace.json"]
    names = {e["name"] for e in load_chrome_trace(tmp_path / "trace.json")}
    assert {*PASSES, "gather", "build_display_list", "AnimationPlayer::update"} <= names  # the profiler shows them


def test_no_gl_gives_one_line_naming_the_missing_package(tmp_path: Path) -> None:
    out = tmp_path / "crowd.png"
    done = _loligo("demo", "--characters", "4", "--frames", "1", "--render", str(out),
                   env={"LOLIGO_LIBEGL": "libEGL-not-installed.so.1"})  # fmt: skip
    assert done.returncode == 2
    assert "libegl1" in done.stderr and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--size", "12x7"], "expected WIDTHxHEIGHT"),
        (["--video", "crowd.avi"], "expected a .png, .gif, .mp4 file"),
        (["--video", "crowd.mp4", "--size", "161x90"], "even width and height"),
    ],
)
def test_bad_render_options_are_refused_before_any_work(tmp_path: Path, args: list[str], message: str) -> None:
    args = [str(tmp_path / a) if a.startswith("crowd.") else a for a in args]
    done = _loligo("demo", "--characters", "4", "--frames", "1", "--render", str(tmp_path / "x.png"), *args)
    assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr
    assert not list(tmp_path.iterdir())
