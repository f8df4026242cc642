"""Crowd benchmark: frame time of the animation player plus the scene graph at about 90 000 bones per frame.

One :class:`World` per thread count is built on the same crowd; their frames are interleaved in blocks in one
run, so load from other processes affects every thread count alike. Medians are reported.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

import numpy as np

from loligo.anim.runtime import CompressedClip
from loligo.engine.crowd import populate
from loligo.engine.world import World

TARGET_MS = 3.0  # animation + scene graph per frame with 2 threads (the target)


def characters_for(clips: list[CompressedClip], bones: int) -> int:
    """Characters whose expected bone count (clips drawn uniformly) is ``bones``."""
    mean = np.mean([len(c.bone_names) for c in clips])
    return max(1, round(bones / mean))


def run(
    clips: list[CompressedClip],
    bones: int = 90_000,
    frames: int = 200,
    block: int = 20,
    thread_counts: Sequence[int] = (1, 2),
    dt: float = 1.0 / 60.0,
    on_step: Callable[[], None] | None = None,
) -> dict:
    """Time ``frames`` frames per thread count, interleaved ``block`` frames at a time.

    Returns ``{"characters", "bones", "frames", "cpu_count", "target_ms", "runs": [{"threads",
    "frame_ms_median", "frame_ms_p95", "animation_player_ms_median", "scene_graph_ms_median", "systems_ms_median",
    "speedup", "bones_per_second"}, ...], "meets_target"}``; ``speedup`` is the first thread count's median
    systems time over this one's; ``meets_target`` is whether the 2-thread systems time (animation + scene graph)
    is under ``TARGET_MS``. ``on_step`` is called after each block (``ceil(frames / block) * len(thread_counts)``).
    """
    characters = characters_for(clips, bones)
    worlds = {t: World(clips, t) for t in thread_counts}
    times: dict[int, list] = {t: [] for t in thread_counts}
    try:
        for world in worlds.values():
            populate(world, characters)
            world.frame(0.0)  # loads the compiled kernels, builds the scene graph
        done = 0
        while done < frames:
            n = min(block, frames - done)
            for t, world in worlds.items():
                times[t].extend(world.frame(dt) for _ in range(n))
                if on_step:
                    on_step()
            done += n
        num_bones = next(iter(worlds.values())).num_bones
    finally:
        for world in worlds.values():
            world.close()
    runs = []
    for t in thread_counts:
        ms = np.array([(f.total, f.animation, f.scene_graph) for f in times[t]]) * 1000.0
        systems = ms[:, 1] + ms[:, 2]
        runs.append(
            {
                "threads": t,
                "frame_ms_median": float(np.median(ms[:, 0])),
                "frame_ms_p95": float(np.percentile(ms[:, 0], 95)),
                "animation_player_ms_median": float(np.median(ms[:, 1])),
                "scene_graph_ms_median": float(np.median(ms[:, 2])),
                "systems_ms_median": float(np.median(systems)),
                "bones_per_second": num_bones / (float(np.median(systems)) / 1000.0),
            }
        )
    base = runs[0]["systems_ms_median"]
    for row in runs:
        row["speedup"] = base / row["systems_ms_median"]
    two = [r for r in runs if r["threads"] == 2]
    return {
        "characters": characters,
        "bones": num_bones,
        "frames": frames,
        "cpu_count": os.cpu_count(),
        "target_ms": TARGET_MS,
        "runs": runs,
        "meets_target": bool(two) and two[0]["systems_ms_median"] < TARGET_MS,
    }
