"""Render benchmark: the renderer's passes per frame on the crowd, on each thread count, against a plain
baseline in the same run (one context, a Python list of draws each holding its instance rows, ``sorted()``),
and the GL back-end (llvmpipe) frame time of the whole demo.

The front end is timed on the null back-end; frames of every thread count and of the baseline are
interleaved in blocks, so load from other processes affects them alike. The baseline's display list is checked
to equal the renderer's (same draws, same instance rows, same order). Medians are reported.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from time import perf_counter

import numpy as np

from loligo.anim.runtime import CompressedClip
from loligo.bench.crowd_bench import characters_for
from loligo.engine.crowd import populate
from loligo.engine.world import World
from loligo.render.context import BONE, COLOR, INSTANCE_FLOATS, SHAPE
from loligo.render.models import MATERIAL_IDS
from loligo.render.renderer import Renderer

TARGET_MS = 2.0  # gather + merge-n-sort + display-list build, 1000 characters, 2 threads
TARGET_SPEEDUP = 10.0  # over the baseline
COLUMNS = ("gather_ms", "merge_sort_ms", "build_ms", "submit_ms", "front_end_ms")


def baseline_frame(renderer: Renderer) -> tuple[float, float, float, np.ndarray, list[tuple[int, int, int]]]:
    """The plain renderer: a Python loop culls the units and appends one draw (a tuple with its own instance
    rows) per visible unit to one list, ``sorted()`` orders it, a loop groups runs into instanced draws.
    Returns the three passes' seconds, the packed instances and the draws ``(mesh, material, count)``."""
    scene, table, cam, layout = renderer.scene, renderer.table, renderer.camera, renderer.layout
    world, offsets = scene.graph.world, scene.graph.unit_offsets
    planes = cam.frustum_planes().tolist()
    eye, forward = np.asarray(cam.eye).tolist(), cam.forward.tolist()
    top = (1 << layout.bits("depth")) - 1
    layer, at_layer, at_depth = layout.layer("opaque"), layout.shift("layer"), layout.shift("depth")
    t0 = perf_counter()
    draws = []
    for u in range(len(scene.unit_model)):
        m = int(scene.unit_model[u])
        c = renderer.unit_centre[u]
        x, y, z = float(world[c, 0, 3]), float(world[c, 1, 3]), float(world[c, 2, 3])
        r = float(table.radius[m])
        if any(a * x + b * y + cc * z + d < -r for a, b, cc, d in planes):
            continue
        start, stop = int(table.shape_start[m]), int(table.shape_start[m + 1])
        rows = np.zeros((stop - start, INSTANCE_FLOATS), np.float32)
        rows[:, SHAPE] = np.arange(start, stop)
        rows[:, BONE] = offsets[u] + table.shape_bones[start:stop]
        rows[:, COLOR] = renderer.unit_color[u]
        distance = (x - eye[0]) * forward[0] + (y - eye[1]) * forward[1] + (z - eye[2]) * forward[2]
        t = (min(max(distance, cam.near), cam.far) - cam.near) / (cam.far - cam.near)
        depth = min(int(t * top + 0.5), top)
        key = (layer << at_layer) | (depth << at_depth) | int(table.material[m])
        draws.append((key, int(table.mesh[m]), int(table.material[m]), rows))
    t1 = perf_counter()
    ordered = sorted(draws, key=lambda d: d[0])
    t2 = perf_counter()
    runs: list[tuple[int, int, int]] = []
    for _, mesh, material, rows in ordered:
        if runs and runs[-1][:2] == (mesh, material):
            runs[-1] = (mesh, material, runs[-1][2] + len(rows))
        else:
            runs.append((mesh, material, len(rows)))
    packed = np.concatenate([d[3] for d in ordered]) if ordered else np.zeros((0, INSTANCE_FLOATS), np.float32)
    t3 = perf_counter()
    return t1 - t0, t2 - t1, t3 - t2, packed, runs


def _same_as_baseline(renderer: Renderer, packed: np.ndarray, runs: list[tuple[int, int, int]]) -> bool:
    """Whether the renderer's last display list holds the baseline's characters (its draws past the ground)."""
    display = renderer.last
    ops = display.ops[display.ops["kind"] == 0]
    ground = MATERIAL_IDS["ground"]
    mine = [(int(o["mesh"]), int(o["material"]), int(o["count"])) for o in ops if o["material"] != ground]
    return mine == runs and np.array_equal(display.instances[1:], packed)


def _medians(rows: list[tuple[float, ...]]) -> list[float]:
    return [float(np.median([r[i] for r in rows])) * 1000.0 for i in range(len(rows[0]))]


def run_crowd_case(clips: list[CompressedClip], characters: int, frames: int, block: int,
                   thread_counts: Sequence[int], on_step: Callable[[], None] | None = None) -> dict:  # fmt: skip
    """Front-end times per thread count and the baseline's, for one crowd size."""
    worlds = {t: World(clips, t) for t in thread_counts}
    renderers: dict[int, Renderer] = {}
    times: dict[object, list] = {t: [] for t in thread_counts} | {"baseline": []}
    try:
        for t, world in worlds.items():
            populate(world, characters)
            world.frame(0.5)
            renderers[t] = Renderer(world, "null")
            renderers[t].render_frame()  # loads the compiled kernels, frames the camera
        first = renderers[thread_counts[0]]
        baseline_frame(first)
        done = 0
        while done < frames:
            n = min(block, frames - done)
            for t, renderer in renderers.items():
                for _ in range(n):
                    renderer.render_frame()
                    rt = renderer.times
                    times[t].append((rt.gather, rt.merge_sort, rt.build, rt.submit, rt.front_end))
            for _ in range(n):
                g, s, b, packed, runs = baseline_frame(first)
                times["baseline"].append((g, s, b, 0.0, g + s + b))
            if on_step:
                on_step()
            done += n
        first.render_frame()
        matches = _same_as_baseline(first, *baseline_frame(first)[3:])
        bones, draws = worlds[thread_counts[0]].num_bones, first.last.draws
        instances = len(first.last.instances)
    finally:
        for r in renderers.values():
            r.close()
        for w in worlds.values():
            w.close()
    base = _medians(times["baseline"])
    rows = [{"threads": "baseline", **dict(zip(COLUMNS, base, strict=True)), "speedup": 1.0}]
    for t in thread_counts:
        med = _medians(times[t])
        rows.append({"threads": t, **dict(zip(COLUMNS, med, strict=True)), "speedup": base[4] / med[4]})
    return {"characters": characters, "bones": bones, "instances": instances, "draws": draws, "runs": rows,
            "outputs_match": matches}  # fmt: skip


def run_gl(clips: list[CompressedClip], characters: int, frames: int, size: tuple[int, int], threads: int) -> dict:
    """The whole demo frame (animation, scene graph, render on the GL back-end) and its GPU part, medians."""
    with World(clips, threads) as world:
        populate(world, characters)
        world.frame(0.5)
        with Renderer(world, "gl", size) as renderer:
            renderer.render_frame()  # compiles the shaders
            whole, gpu, submit = [], [], []
            for _ in range(frames):
                began = perf_counter()
                world.frame(1 / 60)
                renderer.render_frame()
                whole.append(perf_counter() - began)
                gpu.append(renderer.times.gpu)
                submit.append(renderer.times.submit)
    median = float(np.median(whole))
    return {"size": list(size), "threads": threads, "characters": characters, "frames": frames,
            "frame_ms": median * 1000.0, "fps": 1.0 / median, "submit_ms": float(np.median(submit)) * 1000.0,
            "gpu_ms": float(np.median(gpu)) * 1000.0}  # fmt: skip


def run(clips: list[CompressedClip], characters: int = 1000, bones: int = 90_000, frames: int = 100, block: int = 10,
        thread_counts: Sequence[int] = (1, 2), gl_frames: int = 5, size: tuple[int, int] = (640, 360),
        on_step: Callable[[], None] | None = None) -> dict:  # fmt: skip
    """Both crowds (``characters``, and the crowd of about ``bones`` bones), then the GL demo frame rate
    (``gl_frames`` frames, 0: skipped). ``meets_target``: the 2-thread front end of the first crowd is under
    ``TARGET_MS`` and ``TARGET_SPEEDUP`` times faster than the baseline."""
    cases = [run_crowd_case(clips, characters, frames, block, thread_counts, on_step),
             run_crowd_case(clips, characters_for(clips, bones), frames, block, thread_counts, on_step)]  # fmt: skip
    gl = run_gl(clips, characters, gl_frames, size, max(thread_counts)) if gl_frames else None
    two = [r for r in cases[0]["runs"] if r["threads"] == 2]
    meets = bool(two) and two[0]["front_end_ms"] < TARGET_MS and two[0]["speedup"] >= TARGET_SPEEDUP
    return {"cpu_count": os.cpu_count(), "load_average": list(os.getloadavg()), "frames": frames,
            "target_ms": TARGET_MS, "target_speedup": TARGET_SPEEDUP, "crowds": cases, "gl": gl, "meets_target": meets}  # fmt: skip


def steps(frames: int, block: int) -> int:
    """How many times :func:`run` calls ``on_step``."""
    return 2 * math.ceil(frames / block)
