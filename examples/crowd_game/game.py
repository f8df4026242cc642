"""The crowd game of game.lua in Python, line for line: characters walk to random targets, pick their clip by
speed, and react to the "arrived" event (a new target; after three arrivals a character leaves and a new one
takes its place). Run it: loligo run examples/crowd_game/game.py --frames 300 --headless
"""

import math

from loligo.script.api import AnimationPlayer, Event, Events, Unit, World

ARENA = 40.0  # metres: targets fall in [-ARENA/2, ARENA/2] on x and z
ARRIVE = 0.5  # metres from the target counts as arrived
RETIRE_AFTER = 3  # arrivals before a character leaves

crowd = {"units": [], "slots": [], "by_slot": {}, "tx": [], "tz": [], "speed": [], "gait": [], "arrivals": []}
GAITS = []  # clip index of each gait: walk, jog, run (by the clips' names)
positions = World.buffer(3 * 65536)  # bulk buffers: 3 numbers per slot, 1 per slot
headings = World.buffer(65536)


def clip_named(name: str) -> int:
    for c in range(World.clip_count()):
        if World.clip_name(c) == name:
            return c
    raise ValueError("no clip named " + name)


def gait_of(speed: float) -> int:
    if speed < 1.2:
        return 1
    if speed < 2.2:
        return 2
    return 3


def new_target(i: int) -> None:
    crowd["tx"][i] = (World.random() - 0.5) * ARENA
    crowd["tz"][i] = (World.random() - 0.5) * ARENA
    crowd["speed"][i] = 0.5 + 2.5 * World.random()
    gait = gait_of(crowd["speed"][i])
    if gait != crowd["gait"][i]:
        crowd["gait"][i] = gait
        AnimationPlayer.play(crowd["units"][i], GAITS[gait - 1], 0.0)
    AnimationPlayer.set_speed(crowd["units"][i], 0.6 + 0.4 * crowd["speed"][i])


def spawn(i: int) -> None:
    x, z = (World.random() - 0.5) * ARENA, (World.random() - 0.5) * ARENA
    unit = World.spawn(GAITS[0], x, 0.0, z, 0.0)
    if i == len(crowd["units"]):
        for key in ("units", "slots", "tx", "tz", "speed", "gait", "arrivals"):
            crowd[key].append(0)
    crowd["units"][i], crowd["slots"][i], crowd["gait"][i], crowd["arrivals"][i] = unit, Unit.slot(unit), 1, 0
    crowd["by_slot"][Unit.slot(unit)] = i
    new_target(i)


def init() -> None:
    GAITS[:] = [clip_named("12_01"), clip_named("127_14"), clip_named("49_15")]
    for i in range(int(World.setting("characters", 200))):
        spawn(i)


def update(dt: float) -> None:
    n = World.get_positions(positions)
    World.get_headings(headings)
    units, slots, tx, tz, speed = crowd["units"], crowd["slots"], crowd["tx"], crowd["tz"], crowd["speed"]
    for i in range(len(units)):
        s = slots[i]
        x, z = positions[3 * s], positions[3 * s + 2]
        dx, dz = tx[i] - x, tz[i] - z
        d = math.sqrt(dx * dx + dz * dz)
        if d < ARRIVE:
            if speed[i] > 0:
                speed[i] = 0
                Events.send("arrived", units[i], d)
        else:
            step = min(speed[i] * dt, d)
            positions[3 * s], positions[3 * s + 2] = x + dx / d * step, z + dz / d * step
            headings[s] = math.atan2(dx, dz)
    World.set_positions(positions, n)
    World.set_headings(headings, n)


def on_event(event: Event) -> None:
    if event.name != "arrived":
        return
    i = crowd["by_slot"][Unit.slot(event.unit)]
    crowd["arrivals"][i] += 1
    if crowd["arrivals"][i] >= RETIRE_AFTER:
        World.destroy(event.unit)
        spawn(i)
    else:
        new_target(i)


def shutdown() -> None:
    print(f"crowd_game: {World.unit_count()} characters after {World.frame()} frames")
