"""The pickup scene: a crowd walks by scripted steering, picks up items scattered on the ground and bumps into
each other; optionally a player whose aura reaches most of the crowd (the post's "player island").

Each frame the systems emit events (timers: ``think`` and ``respawn``; the spatial hash: ``collide``,
``pickup`` and ``aura``), the events run through islands on the job system, their queued commands are
applied, then the crowd moves. The handlers exist twice, as Numba kernels and as a Lua script, with the same
rules; either runs in parallel.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from time import perf_counter, thread_time

import numpy as np
from numba import njit

from loligo import profiler
from loligo.gameplay import commands
from loligo.gameplay.dispatch import FrameStats, Gameplay
from loligo.gameplay.entities import Entities
from loligo.gameplay.events import EventType
from loligo.gameplay.handlers import NumbaHandler
from loligo.gameplay.lua import LuaHandler, LuaScript
from loligo.gameplay.spatial import query
from loligo.jobs import JobSystem

SCHEMA = {"position": ("x", "y"), "velocity": ("x", "y"), "health": (), "inventory": (), "active": (),
          "timer": (), "counter": (), "score": (), "charge": ()}  # fmt: skip
SCORE, CHARGE = 7, 8  # component ids of score and charge (their positions in SCHEMA)
GAME = 0  # the score board's slot: made first, global
SPEED = 1.4  # m/s
BUMP, REACH, CELL = 0.8, 0.7, 2.0  # metres: bump distance, pickup reach, grid cell (sight: 3 x 3 cells)
RESPAWN = 3.0  # seconds an item stays picked up
SAMPLES = 16  # headings the steering script scores by default (the work per steering event)
PLAYER_MODES = ("none", "island", "global", "commutes")
HANDLERS = ("numba", "lua")
LCG_MOD = 2147483647.0  # the Park-Miller generator: exact in doubles in Numba and Lua alike


def event_types(player: str = "none") -> list[EventType]:
    """The scene's event types; with ``player="commutes"`` the aura declares its player slot commuting."""
    return [
        EventType("think", ("character",), ("tx", "ty", "interval", "samples")),
        EventType("respawn", ("item",), ("half",)),
        EventType("collide", ("a", "b"), ("nx", "ny")),
        EventType("pickup", ("character", "item")),
        EventType("aura", ("player", "character"), ("falloff",), commutes=("player",) if player == "commutes" else ()),
    ]


@njit(nogil=True, cache=True)
def _lcg(seed: float) -> float:
    return (seed * 16807.0) % LCG_MOD


@njit(nogil=True, cache=True)
def on_think(
    rows: np.ndarray,
    index: np.ndarray,
    payload: np.ndarray,
    out: np.ndarray,
    n: int,
    velocity: np.ndarray,
    timer: np.ndarray,
    counter: np.ndarray,
) -> int:
    """Steering: score ``samples`` headings by the target, the current heading and noise; walk the best one."""
    for k in range(len(rows)):
        r = rows[k]
        c = index[r, 0]
        tx, ty, interval, samples = payload[r, 0], payload[r, 1], payload[r, 2], int(payload[r, 3])
        vx, vy = velocity[c, 0], velocity[c, 1]
        s = _lcg(counter[c] * 7919.0 + c + 1.0)
        best, bx, by = -1e300, 0.0, 0.0
        for i in range(samples):
            angle = 2.0 * np.pi * i / samples
            dx, dy = np.cos(angle), np.sin(angle)
            s = _lcg(s)
            score = 2.0 * (dx * tx + dy * ty) + (dx * vx + dy * vy) / SPEED + s / LCG_MOD - 0.5
            if score > best:
                best, bx, by = score, dx, dy
        velocity[c, 0], velocity[c, 1] = SPEED * bx, SPEED * by
        counter[c] += 1.0
        timer[c] = interval * (0.5 + _lcg(s) / LCG_MOD)
    return n


@njit(nogil=True, cache=True)
def on_respawn(
    rows: np.ndarray,
    index: np.ndarray,
    payload: np.ndarray,
    out: np.ndarray,
    n: int,
    position: np.ndarray,
    active: np.ndarray,
    counter: np.ndarray,
) -> int:
    for k in range(len(rows)):
        r = rows[k]
        item = index[r, 0]
        half = payload[r, 0]
        s = _lcg(counter[item] * 104729.0 + item + 1.0)
        u = _lcg(s)
        position[item, 0] = (2.0 * s / LCG_MOD - 1.0) * half
        position[item, 1] = (2.0 * u / LCG_MOD - 1.0) * half
        active[item] = 1.0
        counter[item] += 1.0
    return n


@njit(nogil=True, cache=True)
def on_collide(
    rows: np.ndarray,
    index: np.ndarray,
    payload: np.ndarray,
    out: np.ndarray,
    n: int,
    velocity: np.ndarray,
    health: np.ndarray,
) -> int:
    """Equal masses: the two exchange their velocities along the normal when they approach."""
    for k in range(len(rows)):
        r = rows[k]
        a, b = index[r, 0], index[r, 1]
        nx, ny = payload[r, 0], payload[r, 1]
        d = (velocity[a, 0] - velocity[b, 0]) * nx + (velocity[a, 1] - velocity[b, 1]) * ny
        if d > 0.0:
            velocity[a, 0] -= d * nx
            velocity[a, 1] -= d * ny
            velocity[b, 0] += d * nx
            velocity[b, 1] += d * ny
            health[a] -= 1.0
            health[b] -= 1.0
            n = commands.play_sound(out, n, k, 1)
    return n


@njit(nogil=True, cache=True)
def on_pickup(
    rows: np.ndarray,
    index: np.ndarray,
    payload: np.ndarray,
    out: np.ndarray,
    n: int,
    position: np.ndarray,
    inventory: np.ndarray,
    active: np.ndarray,
    timer: np.ndarray,
) -> int:
    for k in range(len(rows)):
        r = rows[k]
        c, item = index[r, 0], index[r, 1]
        if active[item] > 0.0:
            active[item] = 0.0
            timer[item] = RESPAWN
            inventory[c] += 1.0
            n = commands.add(out, n, k, GAME, SCORE, 1.0, 0)
            n = commands.spawn_effect(out, n, k, position[item, 0], position[item, 1], 1)
            n = commands.play_sound(out, n, k, 2)
    return n


@njit(nogil=True, cache=True)
def on_aura(
    rows: np.ndarray, index: np.ndarray, payload: np.ndarray, out: np.ndarray, n: int, health: np.ndarray
) -> int:
    """The player's aura heals whoever it reaches; the player gains charge through a queued (commuting) add."""
    for k in range(len(rows)):
        r = rows[k]
        player, c = index[r, 0], index[r, 1]
        falloff = payload[r, 0]
        health[c] = min(100.0, health[c] + 0.01 * falloff)
        n = commands.add(out, n, k, player, CHARGE, falloff, 0)
    return n


NUMBA_HANDLERS = {
    "think": NumbaHandler(on_think, ("velocity", "timer", "counter"), max_commands=0),
    "respawn": NumbaHandler(on_respawn, ("position", "active", "counter"), max_commands=0),
    "collide": NumbaHandler(on_collide, ("velocity", "health"), max_commands=1),
    "pickup": NumbaHandler(on_pickup, ("position", "inventory", "active", "timer"), max_commands=3),
    "aura": NumbaHandler(on_aura, ("health",), max_commands=1),
}


SCRIPT = Path(__file__).with_name("scene.lua")  # the scene's Lua handlers


@dataclass
class SceneFrame:
    """One frame's wall seconds: the emitting systems, the events (:class:`FrameStats`) and the movement; and
    the CPU seconds of the systems and the movement (serial, on the caller)."""

    systems_seconds: float
    movement_seconds: float
    stats: FrameStats
    serial_cpu_seconds: float = 0.0

    def parallel_bound(self, threads: int) -> float:
        """What ``threads`` free cores could gain on this frame (:meth:`FrameStats.parallel_bound`)."""
        return self.stats.parallel_bound(threads, self.serial_cpu_seconds)

    @property
    def seconds(self) -> float:
        return self.systems_seconds + self.stats.seconds + self.movement_seconds


class PickupScene:
    """``characters`` walking on a square (about 4 square metres each) among ``characters // 2`` items; handlers
    in ``handler_kind`` ("numba" or "lua") on ``jobs``. ``player``: "none"; "island" (a player whose aura
    reaches most of the crowd, joined to all of it); "global" (the same player made a global entity);
    "commutes" (the aura's player slot declared commuting). ``think_interval`` is the mean seconds between two
    steering decisions of a character, ``steering_samples`` the headings it scores each time."""

    def __init__(
        self,
        characters: int,
        jobs: JobSystem,
        handler_kind: str = "numba",
        player: str = "none",
        seed: int = 0,
        think_interval: float = 0.5,
        steering_samples: int = SAMPLES,
        debug: bool = False,
        recorder: profiler.Recorder = profiler.recorder,
        trace: bool = False,
    ) -> None:
        if player not in PLAYER_MODES or handler_kind not in HANDLERS:
            raise ValueError(f"player {player!r}, handlers {handler_kind!r}: expected {PLAYER_MODES}, {HANDLERS}")
        items = max(1, characters // 2)
        self.half = float(np.sqrt(characters))
        self.think_interval = think_interval
        self.steering_samples = steering_samples
        self.entities = ents = Entities(2 + characters + items, SCHEMA)
        ents.create(is_global=True)  # the score board, slot GAME
        self.player = None if player == "none" else ents.index(ents.create(is_global=player == "global"))
        self.character_slots = ents.create_many(characters) & 0xFFFFFFFF
        self.item_slots = ents.create_many(items) & 0xFFFFFFFF
        rng = np.random.default_rng(seed)
        c = ents.components
        heading = rng.uniform(-np.pi, np.pi, characters)
        c["position"][self.character_slots] = rng.uniform(-self.half, self.half, (characters, 2))
        c["velocity"][self.character_slots] = SPEED * np.stack([np.cos(heading), np.sin(heading)], axis=1)
        c["health"][self.character_slots] = 100.0
        c["timer"][self.character_slots] = rng.uniform(0.0, think_interval, characters)
        c["position"][self.item_slots] = rng.uniform(-self.half, self.half, (items, 2))
        c["active"][self.item_slots] = 1.0
        types = event_types(player)
        self.gameplay = Gameplay(ents, types, jobs, debug=debug, recorder=recorder, trace=trace)
        self.script = LuaScript(SCRIPT, ents, types, debug) if handler_kind == "lua" else None
        for name, handler in NUMBA_HANDLERS.items():
            lua = self.script and LuaHandler(self.script, "on_" + name, handler.max_commands)
            self.gameplay.on(name, lua or handler)
        self.recorder = recorder

    def _emit(self, dt: float) -> None:
        """The systems: timers, then the spatial hash (and the player's aura); their events in that order."""
        ents, c, events = self.entities, self.entities.components, self.gameplay.events
        chars, items = self.character_slots, self.item_slots
        bumps, normals, picks, target = query(c["position"][chars], c["position"][items], c["active"][items],
                                              self.half, CELL, BUMP, REACH)  # fmt: skip
        c["timer"][chars] -= dt
        due = np.flatnonzero(c["timer"][chars] <= 0.0)
        settings = np.tile([self.think_interval, self.steering_samples], (len(due), 1))
        think = np.concatenate([target[due], settings], axis=1)
        events.emit_many("think", ents.ids_of(chars[due])[:, None], think)
        waiting = items[c["active"][items] <= 0.0]
        c["timer"][waiting] -= dt
        back = waiting[c["timer"][waiting] <= 0.0]
        events.emit_many("respawn", ents.ids_of(back)[:, None], np.full((len(back), 1), self.half))
        events.emit_many("collide", ents.ids_of(chars[bumps]), normals)
        events.emit_many("pickup", ents.ids_of(np.stack([chars[picks[:, 0]], items[picks[:, 1]]], axis=1)))
        if self.player is not None:
            reach = np.hypot(*(c["position"][chars] - c["position"][self.player]).T) / self.half
            near = np.flatnonzero(reach < 1.0)
            pairs = np.stack([np.full(len(near), self.player), chars[near]], axis=1)
            events.emit_many("aura", ents.ids_of(pairs), (1.0 - reach[near])[:, None])

    def _move(self, dt: float) -> None:
        c, chars = self.entities.components, self.character_slots
        position = c["position"][chars] + c["velocity"][chars] * dt
        velocity = c["velocity"][chars]
        outside = np.abs(position) > self.half
        velocity[outside] = -velocity[outside]  # walls bounce
        c["position"][chars] = np.clip(position, -self.half, self.half)
        c["velocity"][chars] = velocity

    def frame(self, dt: float) -> SceneFrame:
        """Emit, process the events (islands on the job system, then the commands), move; all inside the
        profiler scope ``Gameplay::update``."""
        with self.recorder.scope("Gameplay::update"):
            t0, c0 = perf_counter(), thread_time()
            with self.recorder.scope("Gameplay::systems"):
                self._emit(dt)
            t1, c1 = perf_counter(), thread_time()
            stats = self.gameplay.process()
            t2, c2 = perf_counter(), thread_time()
            with self.recorder.scope("Gameplay::movement"):
                self._move(dt)
            return SceneFrame(t1 - t0, perf_counter() - t2, stats, c1 - c0 + thread_time() - c2)

    def state(self) -> dict[str, np.ndarray]:
        """The world state: every component, the live flags and generations, the effects and sounds so far."""
        state = self.entities.snapshot()
        state["effects"] = self.gameplay.log.all_effects()
        state["sounds"] = self.gameplay.log.all_sounds()
        return state
