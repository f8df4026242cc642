"""The crowd game of game.lua with the per-character loop on whole NumPy arrays: the baseline of
`loligo bench script`. Events, clip switches and new characters are per character as in game.lua.
"""

import numpy as np

from loligo.script.api import AnimationPlayer, Events, Unit, World

ARENA = 40.0
ARRIVE = 0.5
RETIRE_AFTER = 3

crowd = {"units": [], "slots": [], "by_slot": {}, "gait": [], "arrivals": []}
target = np.zeros((0, 2))  # per character: target x, z
speed = np.zeros(0)
GAITS = []
positions = World.buffer(3 * 65536)
headings = World.buffer(65536)


def clip_named(name):
    return next(c for c in range(World.clip_count()) if World.clip_name(c) == name)


def gait_of(s):
    return 1 if s < 1.2 else 2 if s < 2.2 else 3


def new_target(i):
    target[i, 0] = (World.random() - 0.5) * ARENA
    target[i, 1] = (World.random() - 0.5) * ARENA
    speed[i] = 0.5 + 2.5 * World.random()
    gait = gait_of(speed[i])
    if gait != crowd["gait"][i]:
        crowd["gait"][i] = gait
        AnimationPlayer.play(crowd["units"][i], GAITS[gait - 1], 0.0)
    AnimationPlayer.set_speed(crowd["units"][i], 0.6 + 0.4 * float(speed[i]))


def spawn(i):
    global target, speed
    x, z = (World.random() - 0.5) * ARENA, (World.random() - 0.5) * ARENA
    unit = World.spawn(GAITS[0], x, 0.0, z, 0.0)
    if i == len(crowd["units"]):
        for key in ("units", "slots", "gait", "arrivals"):
            crowd[key].append(0)
        target, speed = np.vstack([target, [[0.0, 0.0]]]), np.append(speed, 0.0)
    crowd["units"][i], crowd["slots"][i], crowd["gait"][i], crowd["arrivals"][i] = unit, Unit.slot(unit), 1, 0
    crowd["by_slot"][Unit.slot(unit)] = i
    new_target(i)


def init():
    GAITS[:] = [clip_named("12_01"), clip_named("127_14"), clip_named("49_15")]
    for i in range(int(World.setting("characters", 200))):
        spawn(i)


def update(dt):
    n = World.get_positions(positions)
    World.get_headings(headings)
    slots = np.array(crowd["slots"])
    xz = positions[: 3 * n].reshape(n, 3)[slots][:, [0, 2]]
    delta = target - xz
    d = np.sqrt(delta[:, 0] * delta[:, 0] + delta[:, 1] * delta[:, 1])
    arrived = d < ARRIVE
    for i in np.flatnonzero(arrived & (speed > 0)):
        speed[i] = 0
        Events.send("arrived", crowd["units"][i], float(d[i]))
    moving = ~arrived
    step = np.minimum(speed[moving] * dt, d[moving])
    moved = xz[moving] + delta[moving] / d[moving, None] * step[:, None]
    positions[3 * slots[moving]] = moved[:, 0]
    positions[3 * slots[moving] + 2] = moved[:, 1]
    headings[slots[moving]] = np.arctan2(delta[moving, 0], delta[moving, 1])
    World.set_positions(positions, n)
    World.set_headings(headings, n)


def on_event(event):
    if event.name != "arrived":
        return
    i = crowd["by_slot"][Unit.slot(event.unit)]
    crowd["arrivals"][i] += 1
    if crowd["arrivals"][i] >= RETIRE_AFTER:
        World.destroy(event.unit)
        spawn(i)
    else:
        new_target(i)
