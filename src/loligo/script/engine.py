"""The engine side of the script interface: the methods the declaration's functions name.

Bindings check argument types and handles before calling (a method gets slot indices and plain numbers) and
pass vectors spread over numbers; a method raises :class:`ScriptError` with the function's name for a value
it cannot take (a clip index out of range, say).
"""

from __future__ import annotations

import math
import random
from array import array
from collections import deque
from dataclasses import dataclass
from time import perf_counter

import numpy as np

from loligo import profiler
from loligo.anim.runtime import CompressedClip
from loligo.engine.world import SYSTEMS
from loligo.jobs import JobSystem
from loligo.script.clip_pools import ClipPools
from loligo.script.handles import HandleTable
from loligo.script.lua_runtime import ScriptError
from loligo.script.script_render import ScriptRenderer


@dataclass(frozen=True, slots=True)
class Event:
    """What ``on_event`` receives: ``name``, the ``unit`` handle it concerns, a number ``value``."""

    name: str
    unit: int
    value: float


class ScriptEngine:
    """Units with handles (at most ``max_units``), the clips they play (``clip_names`` for ``World.clip_name``),
    the event queue, a seeded random generator, and the frame: animation, then scene graph, on a job system of
    ``threads`` threads, then with ``render = (backend, (width, height))`` the renderer. Scopes and counters go
    to ``recorder``."""

    def __init__(
        self,
        clips: list[CompressedClip],
        clip_names: list[str] | None = None,
        threads: int | None = 1,
        max_units: int = 65536,
        seed: int = 0,
        settings: dict[str, float] | None = None,
        render: tuple[str, tuple[int, int]] | None = None,
        kernel_jobs: int = 10,
        recorder: profiler.Recorder = profiler.recorder,
    ) -> None:
        self.clips = list(clips)
        self.clip_names = list(clip_names) if clip_names else [c.name or f"clip{i}" for i, c in enumerate(clips)]
        self.recorder = recorder
        self.units = HandleTable(max_units)
        # Plain double arrays (a script reads one unit's numbers several times faster than from NumPy), seen
        # by NumPy as `positions (max_units, 3)` and `headings (max_units,)` for the bulk calls and the frame.
        self._pos = array("d", bytes(24 * max_units))
        self._head = array("d", bytes(8 * max_units))
        self.positions = np.frombuffer(self._pos).reshape(max_units, 3)
        self.headings = np.frombuffer(self._head)
        self.alive = np.zeros(max_units, bool)
        self.buffers: dict[int, np.ndarray] = {}  # Lua buffers by address (their memory is these arrays)
        self._clip = [0] * max_units
        self._local = [0] * max_units  # the unit's instance in its clip's pool
        self.jobs = JobSystem(threads)
        self.pools = ClipPools(self.clips, self.jobs, kernel_jobs, recorder.scope)
        self.renderer = ScriptRenderer(self.pools, *render, recorder) if render else None
        self.events: deque[Event] = deque()
        self._random = random.Random(seed)
        self.settings = dict(settings or {})
        self._scopes: list[object] = []
        self.game_time = 0.0
        self.frames = 0
        self.animation_seconds = 0.0  # of the last frame: the engine's own work, not the script's

    def close(self) -> None:
        if self.renderer:
            self.renderer.close()
        self.jobs.close()

    def __enter__(self) -> ScriptEngine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def advance(self, dt: float) -> None:
        """The engine's part of a frame: every unit's animation and world matrices, then the clock."""
        t0 = perf_counter()
        used = self.units.used
        self.pools.frame(dt, self.positions[:used], self.headings[:used], SYSTEMS)
        if self.renderer:
            self.renderer.render()
        self.game_time += dt
        self.frames += 1
        self.animation_seconds = perf_counter() - t0

    def end_frame(self) -> None:
        """Close the scopes a script left open (so the profiler's frame is whole), then end the frame."""
        while self._scopes:
            self._scopes.pop().__exit__(None, None, None)
        self.recorder.frame_end()

    def post_event(self, name: str, unit: int, value: float) -> None:
        """Queue an event for the next frame's ``on_event`` calls (from the script or any engine system)."""
        self.events.append(Event(name, unit, float(value)))

    def take_events(self) -> list[Event]:
        taken = list(self.events)
        self.events.clear()
        return taken

    def _clip_index(self, clip: int, function: str) -> int:
        if not 0 <= clip < len(self.clips):
            raise ScriptError(f"{function}: clip {clip} is outside 0..{len(self.clips) - 1}")
        return clip

    # -- World ---------------------------------------------------------------------------------------------

    def world_spawn(self, clip: int, x: float, y: float, z: float, heading: float) -> int:
        self._clip_index(clip, "World.spawn")
        slot, handle = self.units.create("World.spawn")
        self.positions[slot] = (x, y, z)
        self.headings[slot] = heading
        self.alive[slot] = True
        self._clip[slot] = clip
        self._local[slot] = self.pools.acquire(clip, slot, 0.0, 1.0)
        return handle

    def world_destroy(self, slot: int) -> None:
        self.pools.release(self._clip[slot], self._local[slot])
        self.positions[slot] = 0.0
        self.headings[slot] = 0.0
        self.alive[slot] = False
        self.units.destroy(slot)

    def world_unit_count(self) -> int:
        return self.units.alive

    def world_slot_count(self) -> int:
        return self.units.used

    def world_clip_count(self) -> int:
        return len(self.clips)

    def world_clip_name(self, clip: int) -> str:
        return self.clip_names[self._clip_index(clip, "World.clip_name")]

    def world_clip_duration(self, clip: int) -> float:
        return float(self.clips[self._clip_index(clip, "World.clip_duration")].duration)

    def world_time(self) -> float:
        return self.game_time

    def world_frame(self) -> int:
        return self.frames

    def world_random(self) -> float:
        return self._random.random()

    def world_setting(self, name: str, default: float) -> float:
        return self.settings.get(name, default)

    def world_nop(self) -> None:
        return None

    def new_lua_buffer(self, size: int) -> int:
        """The address of ``size`` new float64 zeros for a Lua ``World.buffer`` (kept until released)."""
        memory = np.zeros(max(1, size))
        address = memory.ctypes.data
        self.buffers[address] = memory[:size]
        return address

    def release_lua_buffer(self, address: int) -> None:
        self.buffers.pop(address, None)

    def world_get_positions(self, buffer: np.ndarray) -> int:
        used = self.units.used
        if buffer.size < 3 * used:
            raise ScriptError(f"World.get_positions: the buffer holds {buffer.size} numbers, {3 * used} needed")
        buffer[: 3 * used] = self.positions[:used].reshape(-1)
        return used

    def world_set_positions(self, buffer: np.ndarray, count: int) -> None:
        if not 0 <= count <= self.units.used or buffer.size < 3 * count:
            raise ScriptError(
                f"World.set_positions: count {count} must be in 0..{self.units.used} and the buffer hold 3 * count numbers"
            )
        np.copyto(self.positions[:count], buffer[: 3 * count].reshape(count, 3), where=self.alive[:count, None])

    def world_get_headings(self, buffer: np.ndarray) -> int:
        used = self.units.used
        if buffer.size < used:
            raise ScriptError(f"World.get_headings: the buffer holds {buffer.size} numbers, {used} needed")
        buffer[:used] = self.headings[:used]
        return used

    def world_set_headings(self, buffer: np.ndarray, count: int) -> None:
        if not 0 <= count <= self.units.used or buffer.size < count:
            raise ScriptError(
                f"World.set_headings: count {count} must be in 0..{self.units.used} and the buffer hold count numbers"
            )
        np.copyto(self.headings[:count], buffer[:count], where=self.alive[:count])

    # -- Unit ----------------------------------------------------------------------------------------------

    def unit_alive(self, handle: object) -> bool:
        return self.units.is_alive(handle)

    def unit_slot(self, slot: int) -> int:
        return slot

    def unit_rotation(self, slot: int) -> tuple[float, float, float, float]:
        half = 0.5 * self._head[slot]
        return 0.0, math.sin(half), 0.0, math.cos(half)

    def unit_bone_count(self, slot: int) -> int:
        return int(self.clips[self._clip[slot]].layout.parents.shape[0])

    def unit_bone_position(self, slot: int, bone: int) -> tuple[float, float, float]:
        bones = self.unit_bone_count(slot)
        if not 0 <= bone < bones:
            raise ScriptError(f"Unit.bone_position: bone {bone} is outside 0..{bones - 1}")
        rows = self.pools.bone_rows(self._clip[slot], self._local[slot])
        if rows is None:
            p = self.positions[slot]
            return float(p[0]), float(p[1]), float(p[2])
        t = self.pools.graph.world[rows[0] + bone, :, 3]
        return float(t[0]), float(t[1]), float(t[2])

    # -- AnimationPlayer -----------------------------------------------------------------------------------

    def animation_player_play(self, slot: int, clip: int, time: float) -> None:
        self._clip_index(clip, "AnimationPlayer.play")
        speed = self.pools.speed(self._clip[slot], self._local[slot])
        self.pools.release(self._clip[slot], self._local[slot])
        self._clip[slot] = clip
        self._local[slot] = self.pools.acquire(clip, slot, time, speed)

    def animation_player_clip(self, slot: int) -> int:
        return self._clip[slot]

    def animation_player_time(self, slot: int) -> float:
        return self.pools.time(self._clip[slot], self._local[slot])

    def animation_player_speed(self, slot: int) -> float:
        return self.pools.speed(self._clip[slot], self._local[slot])

    def animation_player_set_speed(self, slot: int, speed: float) -> None:
        self.pools.set_speed(self._clip[slot], self._local[slot], speed)

    # -- Vector3 and Quaternion ----------------------------------------------------------------------------

    def vector3_length(self, x: float, y: float, z: float) -> float:
        return math.sqrt(x * x + y * y + z * z)

    def vector3_distance(self, ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> float:
        return math.sqrt((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2)

    def vector3_normalize(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        n = math.sqrt(x * x + y * y + z * z)
        return (x / n, y / n, z / n) if n > 0.0 else (0.0, 0.0, 0.0)

    def vector3_cross(
        self, ax: float, ay: float, az: float, bx: float, by: float, bz: float
    ) -> tuple[float, float, float]:
        return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx

    def vector3_dot(self, ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> float:
        return ax * bx + ay * by + az * bz

    def quaternion_from_axis_angle(self, x: float, y: float, z: float, angle: float) -> tuple[float, ...]:
        x, y, z = self.vector3_normalize(x, y, z)
        s = math.sin(0.5 * angle)
        return x * s, y * s, z * s, math.cos(0.5 * angle)

    def quaternion_multiply(
        self, ax: float, ay: float, az: float, aw: float, bx: float, by: float, bz: float, bw: float
    ) -> tuple[float, float, float, float]:
        return (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        )

    def quaternion_rotate(
        self, qx: float, qy: float, qz: float, qw: float, x: float, y: float, z: float
    ) -> tuple[float, float, float]:
        # v + 2 w (q x v) + 2 q x (q x v), q the vector part
        cx, cy, cz = qy * z - qz * y, qz * x - qx * z, qx * y - qy * x
        dx, dy, dz = qy * cz - qz * cy, qz * cx - qx * cz, qx * cy - qy * cx
        return x + 2.0 * (qw * cx + dx), y + 2.0 * (qw * cy + dy), z + 2.0 * (qw * cz + dz)

    # -- Profiler and Events -------------------------------------------------------------------------------

    def profiler_begin_scope(self, name: str) -> None:
        scope = self.recorder.scope(name)
        scope.__enter__()
        self._scopes.append(scope)

    def profiler_end_scope(self) -> None:
        if not self._scopes:
            raise ScriptError("Profiler.end_scope: no scope is open")
        self._scopes.pop().__exit__(None, None, None)

    def profiler_counter(self, name: str, value: float) -> None:
        self.recorder.counter(name, value)

    def render_set_camera(self, ex: float, ey: float, ez: float, tx: float, ty: float, tz: float) -> None:
        if self.renderer:
            self.renderer.set_camera((ex, ey, ez), (tx, ty, tz))

    def render_draw_count(self) -> int:
        return self.renderer.draws if self.renderer else 0

    def events_send(self, name: str, slot: int, value: float) -> None:
        self.post_event(name, self.units.handle(slot), value)

    def events_pending(self) -> int:
        return len(self.events)
