"""Run-time playback benchmark: a crowd of instances of the shared ACL clips, about 90 000 animated bones, each
instance at its own random time and speed, played by :class:`BatchPlayer` on 1 and 2 threads, seeking at random,
and the same frames through a plain NumPy player and through ``scipy.spatial.transform.Slerp`` on the raw samples.

All figures come from one run, the variants interleaved and the best of several repeats kept, so that load from
other processes affects them alike; the load average is reported. Numba's first compile is measured in a child
process with an empty cache folder and kept out of every timing.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from loligo.anim.clip import Clip
from loligo.anim.offline import compress
from loligo.anim.runtime.batch import BatchPlayer
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.cursor import WINDOW
from loligo.bench.compression_bench import shared_clip
from loligo.bench.shared import shared_dir
from loligo.jobs import JobSystem

TARGETS = {"ns_per_bone_1_thread": 25.0, "ms_per_frame_2_threads": 1.5, "speedup_vs_numpy": 10.0}
FRAME = 1.0 / 60.0  # seconds per frame


@dataclass
class Scene:
    """The crowd: ``clips`` (raw) and ``compressed`` (the same, compressed), and per instance its clip, start
    time (s) and speed."""

    clips: list[Clip]
    compressed: list[CompressedClip]
    clip: np.ndarray
    time: np.ndarray
    speed: np.ndarray

    @property
    def bones(self) -> int:
        return int(sum(self.clips[c].num_bones for c in self.clip))

    def player(self) -> BatchPlayer:
        p = BatchPlayer(self.compressed)
        for c, t, s in zip(self.clip, self.time, self.speed, strict=True):
            p.add(int(c), time=float(t), speed=float(s), loop=True)
        return p


def shared_acl_clips() -> list[Clip]:
    """The shared ACL clips with more than one sample (metres)."""
    folder = shared_dir() / "data" / "acl"
    names = sorted(p.name[: -len(".acl.sjson")] for p in folder.glob("*.acl.sjson")
                   if "track_list" not in p.name and p.name != "format_reference.acl.sjson")  # fmt: skip
    clips = [shared_clip(shared_dir() / "data", "acl", n) for n in names]
    return [c for c in clips if c.num_samples > 1]


def make_scene(bones: int, seed: int = 0) -> Scene:
    """Instances of the shared ACL clips, picked at random, until ``bones`` animated bones; random times and
    speeds in 0.5..1.5."""
    clips = shared_acl_clips()
    packed = [compress(c) for c in clips]
    rng = np.random.default_rng(seed)
    chosen: list[int] = []
    total = 0
    while total < bones:
        c = int(rng.integers(len(clips)))
        chosen.append(c)
        total += clips[c].num_bones
    clip = np.array(chosen, np.int64)
    duration = np.array([clips[c].duration for c in clip])
    return Scene(clips, packed, clip, rng.uniform(0, 1, len(clip)) * duration, rng.uniform(0.5, 1.5, len(clip)))


class NumpyPlayer:
    """The same frames in plain NumPy: every raw sample a curve point, the 4-point Hermite segment of the post
    (implicit tangents, one-sided at the ends), rotations brought into one hemisphere and normalised."""

    def __init__(self, scene: Scene) -> None:
        self.groups = []
        for c, clip in enumerate(scene.clips):
            idx = np.flatnonzero(scene.clip == c)
            if len(idx):
                data = [clip.rotations.astype(np.float32), clip.translations.astype(np.float32),
                        clip.scales.astype(np.float32)]  # fmt: skip
                self.groups.append((clip, idx, data))
        self.time = scene.time.copy()
        self.speed = scene.speed

    def advance(self, dt: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        out = []
        for clip, idx, data in self.groups:
            t = (self.time[idx] + dt * self.speed[idx]) % clip.duration
            self.time[idx] = t
            x = t * clip.sample_rate
            last = clip.num_samples - 1
            i0 = np.minimum(np.floor(x).astype(np.int64), last - 1)
            u = (x - i0)[:, None, None].astype(np.float32)
            im, i1, ip = np.maximum(i0 - 1, 0), i0 + 1, np.minimum(i0 + 2, last)
            h00, h10, h01, h11 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2
            pose = []
            for s, d in enumerate(data):
                dm, d0, d1, dp = d[im], d[i0], d[i1], d[ip]
                if s == 0:
                    dm = dm * np.sign(np.sum(dm * d0, axis=-1, keepdims=True) + 1e-30)
                    d1 = d1 * np.sign(np.sum(d1 * d0, axis=-1, keepdims=True) + 1e-30)
                    dp = dp * np.sign(np.sum(dp * d1, axis=-1, keepdims=True) + 1e-30)
                m0 = (d1 - dm) / (i1 - im)[:, None, None]
                m1 = (dp - d0) / (ip - i0)[:, None, None]
                v = h00 * d0 + h10 * m0 + h01 * d1 + h11 * m1
                if s == 0:
                    v /= np.linalg.norm(v, axis=-1, keepdims=True)
                pose.append(v)
            out.append(tuple(pose))
        return out


class SlerpPlayer:
    """The same frames with ``scipy.spatial.transform.Slerp`` per bone on the raw rotations (linear
    interpolation of translations and scales)."""

    def __init__(self, scene: Scene) -> None:
        from scipy.spatial.transform import Rotation, Slerp

        self.groups = []
        for c, clip in enumerate(scene.clips):
            idx = np.flatnonzero(scene.clip == c)
            if len(idx):
                times = np.arange(clip.num_samples) / clip.sample_rate
                slerps = [Slerp(times, Rotation.from_quat(clip.rotations[:, b])) for b in range(clip.num_bones)]
                self.groups.append((clip, idx, slerps))
        self.time = scene.time.copy()
        self.speed = scene.speed

    def advance(self, dt: float) -> list:
        out = []
        for clip, idx, slerps in self.groups:
            t = (self.time[idx] + dt * self.speed[idx]) % clip.duration
            self.time[idx] = t
            rot = np.stack([s(t).as_quat() for s in slerps], axis=1)
            x = t * clip.sample_rate
            i0 = np.minimum(np.floor(x).astype(np.int64), clip.num_samples - 2)
            u = (x - i0)[:, None, None]
            tr = clip.translations[i0] * (1 - u) + clip.translations[i0 + 1] * u
            sc = clip.scales[i0] * (1 - u) + clip.scales[i0 + 1] * u
            out.append((rot, tr, sc))
        return out


def _best(fn: Callable[[], None], repeats: int, on_step: Callable[[], None] | None) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
        if on_step:
            on_step()
    return best


_COMPILE_PROBE = """
import time, numpy as np
t0 = time.perf_counter()
from loligo.anim.runtime.batch import BatchPlayer, sample_many
from loligo.anim.runtime.compressed_clip import CompressedClip
clip = CompressedClip.from_bytes(open({path!r}, "rb").read())
imported = time.perf_counter()
p = BatchPlayer([clip]); p.add(0, time=0.3); p.advance(1 / 60); p.seek(0, 0.1)
print(time.perf_counter() - imported)
"""


def compile_seconds(clip: CompressedClip) -> float:
    """Seconds of the first advance and seek in a fresh process with an empty Numba cache (the compile)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "clip.lanim")
        clip.save(path)
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "cache"))
        done = subprocess.run([sys.executable, "-c", _COMPILE_PROBE.format(path=path)], env=env, check=True,
                              capture_output=True, text=True, timeout=600)  # fmt: skip
        return float(done.stdout.strip().splitlines()[-1])


def run(
    bones: int = 90_000,
    frames: int = 10,
    repeats: int = 7,
    seed: int = 0,
    measure_compile: bool = True,
    on_step: Callable[[], None] | None = None,
) -> dict:
    """Measure the crowd; returns the figures (see ``docs/runtime.md``). ``on_step`` is called after each
    timed repeat (a progress bar)."""
    load_before = os.getloadavg()[0]
    scene = make_scene(bones, seed)
    player = scene.player()
    player.advance(0.0)  # builds the state; compiles (or loads the cache) outside any timing
    n, total_bones = player.num_instances, player.num_bones

    def sequential() -> None:
        for _ in range(frames):
            player.advance(FRAME)

    # Clip data touched: the stream bits the cursors read over some frames, per instance and frame.
    bits_before = player.stream_bits_read
    sequential()
    stream_bytes = (player.stream_bits_read - bits_before) / 8 / n / frames
    with JobSystem(threads=2) as jobs:
        grain = -(-n // 2)  # one chunk per thread: each call of the kernel costs a dispatch under the GIL

        def two_threads() -> None:
            for _ in range(frames):
                jobs.parallel_for(n, lambda a, b: player.advance(FRAME, a, b), grain=grain, name="runtime bench")

        two_threads()
        # Interleaved, so that load from other processes falls on both alike.
        seq_1 = seq_2 = float("inf")
        for _ in range(repeats):
            seq_1 = min(seq_1, _best(sequential, 1, on_step) / frames)
            seq_2 = min(seq_2, _best(two_threads, 1, on_step) / frames)

    rng = np.random.default_rng(seed + 1)
    durations = np.array([scene.clips[c].duration for c in scene.clip])
    seek_sets = [rng.uniform(0, 1, n) * durations for _ in range(repeats)]
    seeks = iter(seek_sets * 2)
    seek = _best(lambda: player.seek_many(next(seeks)), repeats, on_step)

    numpy_player = NumpyPlayer(scene)
    numpy_player.advance(FRAME)
    numpy_frame = _best(lambda: numpy_player.advance(FRAME), max(2, repeats // 2), on_step)
    slerp_player = SlerpPlayer(scene)
    slerp_frame = _best(lambda: slerp_player.advance(FRAME), 2, on_step)

    tracks = np.array([c.layout.num_tracks for c in scene.compressed])[scene.clip]
    window_bytes = float(np.mean(tracks)) * (WINDOW * (8 + 4 * 8) + 3 * 8)
    result = {
        "bones": total_bones,
        "instances": n,
        "clips": len(scene.clips),
        "frames_per_repeat": frames,
        "repeats": repeats,
        "cpu_count": os.cpu_count(),
        "load_average_before": load_before,
        "load_average_after": os.getloadavg()[0],
        "ns_per_bone_1_thread": seq_1 / total_bones * 1e9,
        "ms_per_frame_1_thread": seq_1 * 1e3,
        "ms_per_frame_2_threads": seq_2 * 1e3,
        "ns_per_bone_2_threads": seq_2 / total_bones * 1e9,
        "speedup_2_threads": seq_1 / seq_2,
        "ns_per_bone_seek": seek / total_bones * 1e9,
        "numpy_baseline_ns_per_bone": numpy_frame / total_bones * 1e9,
        "slerp_baseline_ns_per_bone": slerp_frame / total_bones * 1e9,
        "speedup_vs_numpy": numpy_frame / seq_1,
        "speedup_vs_slerp": slerp_frame / seq_1,
        "stream_bytes_per_frame_per_instance": stream_bytes,
        "window_bytes_per_frame_per_instance": window_bytes,
        "state_bytes_per_instance": player.state_bytes / n,
        "pose_bytes_per_instance": sum(a.nbytes for a in (player.rotations, player.translations, player.scales)) / n,
        "compile_seconds": compile_seconds(scene.compressed[0]) if measure_compile else None,
    }
    result["targets_met"] = {
        "ns_per_bone_1_thread": result["ns_per_bone_1_thread"] < TARGETS["ns_per_bone_1_thread"],
        "ms_per_frame_2_threads": result["ms_per_frame_2_threads"] < TARGETS["ms_per_frame_2_threads"],
        "speedup_vs_numpy": result["speedup_vs_numpy"] >= TARGETS["speedup_vs_numpy"],
    }
    return result


def steps(repeats: int) -> int:
    """How many times :func:`run` calls ``on_step``."""
    return 3 * repeats + max(2, repeats // 2) + 2
