"""The gameplay demo's items through the GL renderer: each item still on the ground is a cube of its own colour
where the camera math puts it, and a picked-up item is no longer drawn. The image is small: the CPU draws."""

from __future__ import annotations

import numpy as np

from loligo.data import compiled_clips
from loligo.engine import World
from loligo.engine.crowd import populate
from loligo.engine.scene_graph import SceneGraph
from loligo.gameplay.crowd_demo import GameplayDemo
from loligo.render import Camera, Model, Renderer, Scene
from loligo.render.models import BOX_MESH, MATERIAL_IDS

SIZE = (160, 90)
CUBE = 0.6  # metres: larger than the demo's so that each item covers several of the few pixels


def _gold(image: np.ndarray, pixel: np.ndarray) -> bool:
    """Whether the 5 x 5 pixels around ``pixel`` hold the props' gold (bright red and green, little blue)."""
    x, y = pixel.round().astype(int)
    patch = image[max(0, y - 2) : y + 3, max(0, x - 2) : x + 3].astype(int)
    return bool(np.any((patch[..., 0] > 150) & (patch[..., 1] > 110) & (patch[..., 2] < 90)))


def _drawn_props(renderer: Renderer) -> int:
    ops = renderer.last.ops
    return int(ops["count"][ops["material"] == MATERIAL_IDS["prop"]].sum())


def test_items_on_the_ground_are_drawn_and_picked_up_ones_are_not() -> None:
    camera = Camera(eye=(0.0, 9.0, 5.0), target=(0.0, 0.0, 0.0), fov_y=60.0, aspect=SIZE[0] / SIZE[1], far=60.0)
    with World(compiled_clips(), 2) as world:
        populate(world, 1)
        game = GameplayDemo(20, seed=3)
        update = game.attach(world)
        # No characters drawn (the gameplay scene's walkers are not the animated crowd): only ground and items.
        nobody = SceneGraph(np.zeros(0), np.zeros(1), np.zeros((0, 3, 4)), world.jobs)
        model = Model(
            BOX_MESH, MATERIAL_IDS["character"], np.eye(3, 4, dtype=np.float32)[None], np.zeros(1, np.int32), 1
        )
        scene = Scene(nobody, [model], np.zeros(0, np.int64), np.zeros((0, 3), np.float32))
        with Renderer(scene, "gl", SIZE, camera, world.jobs) as renderer:
            before = game.item_centres(CUBE)
            renderer.set_props(before, CUBE)
            first = renderer.render_frame()
            assert _drawn_props(renderer) == len(before) == 10
            for _ in range(600):  # until a character walks over an item (respawns take 3 s)
                update(1.0 / 60.0)
                if len(game.item_centres(CUBE)) < len(before):
                    break
            after = game.item_centres(CUBE)
            renderer.set_props(after, CUBE)
            second = renderer.render_frame()
            assert _drawn_props(renderer) == len(after) < len(before)
    seen = [p for p in camera.to_pixels(before, *SIZE) if 3 <= p[0] < SIZE[0] - 3 and 3 <= p[1] < SIZE[1] - 3]
    assert len(seen) >= 8 and all(_gold(first, p) for p in seen)
    assert all(
        _gold(second, p) for p in camera.to_pixels(after, *SIZE) if 3 <= p[0] < SIZE[0] - 3 and 3 <= p[1] < SIZE[1] - 3
    )
    gone = [b for b in before if np.min(np.linalg.norm(after - b, axis=1), initial=9.0) > 2 * CUBE]
    assert gone and not any(_gold(second, p) for p in camera.to_pixels(np.array(gone), *SIZE))
