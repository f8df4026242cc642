"""A small real multi-threaded frame loop shaped like the engine's, to try the profiler before the crowd exists.

Each frame: ``Application::update`` runs ``MyGame::update``, then ``AnimationPlayer::update`` fans out
``animation_player_kernel`` jobs and ``SceneGraphManager::update`` fans out ``scene_graph_kernel`` jobs to a
pool of worker threads. The jobs multiply NumPy matrices (NumPy releases the GIL, so workers overlap).
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from loligo.profiler.recorder import Recorder
from loligo.profiler.recorder import recorder as process_recorder


class Workload:
    """The data of the fake scene: ``characters`` x ``bones`` 4x4 matrices, processed in ``jobs`` chunks."""

    def __init__(self, characters: int = 200, bones: int = 90, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.bones = characters * bones
        self.local = rng.normal(size=(self.bones, 4, 4))
        self.blend = rng.normal(size=(4, 4))
        self.world = np.empty_like(self.local)
        self.model = np.empty_like(self.local)

    def animate(self, chunk: slice, recorder: Recorder) -> None:
        with recorder.scope("animation_player_kernel"):
            np.matmul(self.local[chunk], self.blend, out=self.world[chunk])
            with recorder.scope("normalize"):
                self.world[chunk] /= np.linalg.norm(self.world[chunk], axis=(1, 2), keepdims=True)

    def transform(self, chunk: slice, recorder: Recorder) -> None:
        with recorder.scope("scene_graph_kernel"):
            np.matmul(self.world[chunk], self.local[chunk], out=self.model[chunk])


def _chunks(n: int, jobs: int) -> list[slice]:
    edges = np.linspace(0, n, jobs + 1).astype(int)
    return [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def run_workload(
    frames: int | None,
    workers: int = 2,
    characters: int = 200,
    fps: float | None = None,
    stop: threading.Event | None = None,
    recorder: Recorder = process_recorder,
) -> int:
    """Run ``frames`` frames (None: until ``stop`` is set), ending each with ``recorder.frame_end()``.

    ``fps`` caps the frame rate (None: as fast as possible). Returns the number of frames run.
    """
    scene = Workload(characters)
    animation_chunks = _chunks(scene.bones, 10)
    scene_graph_chunks = _chunks(scene.bones, 5)
    done = 0
    with ThreadPoolExecutor(workers, thread_name_prefix="worker") as pool:
        while (frames is None or done < frames) and not (stop and stop.is_set()):
            began = time.perf_counter()
            with recorder.scope("Application::update"):
                with recorder.scope("MyGame::update"):
                    scene.blend = scene.blend @ scene.blend.T
                    scene.blend /= np.linalg.norm(scene.blend)
                with recorder.scope("AnimationPlayer::update"):
                    for job in [pool.submit(scene.animate, c, recorder) for c in animation_chunks]:
                        job.result()
                with recorder.scope("SceneGraphManager::update"):
                    for job in [pool.submit(scene.transform, c, recorder) for c in scene_graph_chunks]:
                        job.result()
            recorder.counter("bones", scene.bones)
            recorder.frame_end()
            done += 1
            if fps:
                time.sleep(max(0.0, 1.0 / fps - (time.perf_counter() - began)))
    return done
