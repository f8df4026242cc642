"""The crowd game of game.py with its per-character loop on whole NumPy arrays: the baseline of
`loligo bench script`. Spawning, targets, clip switches and events are game.py's own functions.
"""

import importlib.util
from pathlib import Path

import numpy as np

from loligo.script.api import Events, World

_spec = importlib.util.spec_from_file_location("crowd_game", Path(__file__).with_name("game.py"))
game = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(game)
init, on_event, crowd = game.init, game.on_event, game.crowd
positions = World.buffer(3 * 65536)
headings = World.buffer(65536)


def update(dt: float) -> None:
    n = World.get_positions(positions)
    World.get_headings(headings)
    slots = np.array(crowd["slots"])
    speed = np.array(crowd["speed"], dtype=float)
    xz = positions[: 3 * n].reshape(n, 3)[slots][:, [0, 2]]
    delta = np.column_stack([crowd["tx"], crowd["tz"]]) - xz
    d = np.sqrt(delta[:, 0] * delta[:, 0] + delta[:, 1] * delta[:, 1])
    arrived = d < game.ARRIVE
    for i in np.flatnonzero(arrived & (speed > 0)):
        crowd["speed"][i] = 0
        Events.send("arrived", crowd["units"][i], float(d[i]))
    moving = ~arrived
    step = np.minimum(speed[moving] * dt, d[moving])
    moved = xz[moving] + delta[moving] / d[moving, None] * step[:, None]
    positions[3 * slots[moving]] = moved[:, 0]
    positions[3 * slots[moving] + 2] = moved[:, 1]
    headings[slots[moving]] = np.arctan2(delta[moving, 0], delta[moving, 1])
    World.set_positions(positions, n)
    World.set_headings(headings, n)
