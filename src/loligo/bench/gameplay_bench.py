"""Gameplay benchmark: the island build for 10 000 and 100 000 events, and the pickup scene's frame time on
each thread count with Numba and Lua handlers, without a player and with the "player island" and its remedies.

Each scene runs on its own job system; the thread counts' frames are interleaved in blocks within one run, so
that load from other processes affects them alike; medians are reported, speed-ups against the first thread
count of the same scene and handlers.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence

import numpy as np

from loligo.gameplay.islands import IslandBuilder
from loligo.gameplay.scene import SAMPLES, PickupScene
from loligo.jobs import JobSystem

TARGET_BUILD_MS = 1.0  # island build for 10 000 events (the target)
HEAVY = 128  # headings a "heavy" steering script scores (16 in the demo's scene)
# (name, player mode, heavy steering): the demo's scene, then heavier scripts with and without the player island
SCENARIOS = (("pickup", "none", False), ("pickup, heavy steering", "none", True), ("player island", "island", True),
             ("player global", "global", True), ("player commutes", "commutes", True))  # fmt: skip


def crowd_events(events: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A crowd-like event graph: pairs of neighbours among ``events`` entities on a line (each event joins an
    entity to one within 8 places), so islands come in all sizes as in a crowd's bumps."""
    rng = np.random.default_rng(seed)
    a = rng.integers(0, events, events)
    b = np.clip(a + rng.integers(1, 9, events), 0, events - 1)
    index = np.stack([a, b], axis=1).astype(np.int32)
    return index, np.ones_like(index, dtype=np.bool_)


def time_build(events: int, repeats: int) -> dict:
    """Median wall and CPU (thread) milliseconds of one build over ``repeats``, and the islands it found."""
    index, joins = crowd_events(events)
    builder = IslandBuilder(events)
    islands = builder.build(index, joins)  # compiled code loaded outside the timing
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.thread_time()
        builder.build(index, joins)
        cpu.append(time.thread_time() - c)
        wall.append(time.perf_counter() - w)
    return {"events": events, "wall_ms": float(np.median(wall) * 1000), "cpu_ms": float(np.median(cpu) * 1000),
            "islands": islands.count, "largest_share": islands.largest_share}  # fmt: skip


def _scene_row(name: str, handlers: str, threads: int, frames: list, characters: int) -> dict:
    ms = np.array([f.seconds for f in frames]) * 1000.0
    events_ms = np.array([f.stats.seconds for f in frames]) * 1000.0
    return {
        "scene": name, "handlers": handlers, "threads": threads, "characters": characters,
        "frame_ms": float(np.median(ms)), "events_ms": float(np.median(events_ms)),
        "events": float(np.median([f.stats.events for f in frames])),
        "islands": float(np.median([f.stats.islands for f in frames])),
        "largest_share": float(np.median([f.stats.largest_share for f in frames])),
        "efficiency": float(np.median([f.stats.efficiency for f in frames])),
        "bound": float(np.median([f.parallel_bound(threads) for f in frames])),
        "largest_job_ms": float(np.median([max(f.stats.job_cpu_seconds, default=0.0) for f in frames]) * 1000),
        "serial_ms": float(np.median([f.stats.serial_cpu_seconds + f.serial_cpu_seconds for f in frames]) * 1000),
    }  # fmt: skip


def time_scenes(characters: int, frames: int, block: int, thread_counts: Sequence[int], handlers: Sequence[str],
                think_interval: float, heavy: int, on_step: Callable[[], None] | None) -> list[dict]:  # fmt: skip
    """One scene per (scenario, handlers, thread count), frames interleaved between thread counts."""
    rows = []
    for name, player, is_heavy in SCENARIOS:
        samples = heavy if is_heavy else SAMPLES
        for kind in handlers:
            systems = {t: JobSystem(t) for t in thread_counts}
            try:
                scenes = {t: PickupScene(characters, systems[t], kind, player, think_interval=think_interval,
                                         steering_samples=samples) for t in thread_counts}  # fmt: skip
                for scene in scenes.values():
                    for _ in range(3):
                        scene.frame(1 / 60)  # loads compiled code, makes the Lua states
                timed: dict[int, list] = {t: [] for t in thread_counts}
                while len(timed[thread_counts[0]]) < frames:
                    n = min(block, frames - len(timed[thread_counts[0]]))
                    for t, scene in scenes.items():
                        timed[t].extend(scene.frame(1 / 60) for _ in range(n))
                    if on_step:
                        on_step()
            finally:
                for system in systems.values():
                    system.close()
            base = None
            for t in thread_counts:
                row = _scene_row(name, kind, t, timed[t], characters)
                row["steering_samples"] = samples
                base = base or row["frame_ms"]
                row["speedup"] = base / row["frame_ms"]
                rows.append(row)
    return rows


def run(characters: int = 1000, frames: int = 120, block: int = 20, thread_counts: Sequence[int] = (1, 2),
        handlers: Sequence[str] = ("numba", "lua"), think_interval: float = 0.0, heavy: int = HEAVY, build_events: Sequence[int] = (10_000, 100_000), repeats: int = 50,
        on_step: Callable[[], None] | None = None) -> dict:  # fmt: skip
    """The whole benchmark as one JSON-ready object: ``build`` rows (events, wall_ms, cpu_ms, islands,
    largest_share), ``scenes`` rows (scene, handlers, threads, frame_ms, events_ms, events, islands,
    largest_share, efficiency, bound, largest_job_ms, serial_ms, speedup, steering_samples; ``bound`` is the
    speed-up the thread count could give on free cores, from CPU times; ``largest_job_ms`` the CPU time of the
    frame's longest island job, ``serial_ms`` that of the serial parts: systems, island build, commands, movement), ``meets_target`` (10 000 events built under ``TARGET_BUILD_MS`` of CPU
    time) and the machine's load average when it started."""
    load = os.getloadavg()[0]
    build = [time_build(n, repeats) for n in build_events]
    scenes = time_scenes(characters, frames, block, thread_counts, handlers, think_interval, heavy, on_step)
    ten = [b for b in build if b["events"] == 10_000]
    return {
        "cpu_count": os.cpu_count(), "load_average": load, "think_interval": think_interval,
        "target_build_ms": TARGET_BUILD_MS, "build": build, "scenes": scenes,
        "meets_target": bool(ten and ten[0]["cpu_ms"] < TARGET_BUILD_MS),
    }  # fmt: skip
