"""The engine loop on the shipped clips: player poses, world matrices, thread counts and the profiler scopes."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

from loligo import profiler
from loligo.anim.clip import Clip
from loligo.anim.runtime import CompressedClip
from loligo.data import compiled_clips
from loligo.engine import World
from loligo.engine.scene_graph import placement_matrices, to_4x4

DT = 1.0 / 60.0
# (clip, position, heading, start time, speed): every shipped clip, loops within the run, slow and fast
UNITS = [
    (0, (0.0, 0.0, 0.0), 0.0, 0.0, 1.0),
    (1, (3.0, 0.0, -2.0), 1.0, 1.1, 1.0),
    (2, (-4.0, 0.5, 6.0), -2.5, 2.0, 0.8),
    (1, (10.0, 0.0, 10.0), 3.0, 0.3, 1.25),
    (0, (-7.0, 0.0, 1.0), 0.5, 7.5, 1.2),
    (2, (1.0, 0.0, 9.0), 2.0, 4.3, 1.0),
]


@pytest.fixture(scope="module")
def clips(tmp_path_factory: pytest.TempPathFactory) -> list[CompressedClip]:
    return compiled_clips(tmp_path_factory.mktemp("cache"))


def _world(clips: list[CompressedClip], threads: int, kernel_jobs: int = 4) -> World:
    world = World(clips, threads, kernel_jobs)
    for clip, position, heading, time, speed in UNITS:
        world.spawn(clip, position, heading, time, speed)
    return world


def _expected_time(clip: CompressedClip, start: float, speed: float, frames: int) -> float:
    return (start + speed * DT * frames) % clip.duration


def test_units_play_their_clips_and_stand_where_placed(clips: list[CompressedClip]) -> None:
    frames = 40
    with _world(clips, threads=2) as world:
        assert world.num_units == len(UNITS)
        assert world.num_bones == sum(len(clips[u[0]].bone_names) for u in UNITS)
        for _ in range(frames):
            times = world.frame(DT)
            assert 0 <= times.animation <= times.total and 0 <= times.scene_graph <= times.total
        offsets = world.player.bone_offsets
        for u, (c, position, heading, start, speed) in enumerate(UNITS):
            clip = clips[c]
            rot, tr, sc = clip.sample(_expected_time(clip, start, speed, frames))
            rows = slice(offsets[u], offsets[u + 1])
            np.testing.assert_allclose(world.player.rotations[rows], rot, atol=2e-6)
            np.testing.assert_allclose(world.player.translations[rows], tr, atol=2e-6)
            np.testing.assert_allclose(world.player.scales[rows], sc, atol=2e-6)
            pose = Clip(clip.skeleton, clip.sample_rate, rot[None], tr[None], sc[None])
            placement = to_4x4(placement_matrices(np.array([position]), np.array([heading])))[0]
            expected = placement @ pose.to_object_space()[0]
            np.testing.assert_allclose(to_4x4(world.unit_world(u)), expected, atol=5e-5)


def test_one_and_two_threads_give_the_same_frames(clips: list[CompressedClip]) -> None:
    results = []
    for threads, kernel_jobs in ((1, 1), (2, 10), (2, 3)):
        with _world(clips, threads, kernel_jobs) as world:
            for _ in range(25):
                world.frame(DT)
            results.append((world.player.rotations.copy(), world.scene_graph.world.copy()))
    for rot, mats in results[1:]:
        assert np.array_equal(rot, results[0][0]) and np.array_equal(mats, results[0][1])


def test_a_frame_is_the_two_systems_with_their_kernel_jobs_inside(clips: list[CompressedClip], tmp_path: Path) -> None:
    frames: list[profiler.Frame] = []
    with _world(clips, threads=2, kernel_jobs=3) as world:
        world.frame(DT)  # outside the session: nothing recorded
        with profiler.session():
            profiler.add_sink(frames.append)
            try:
                for _ in range(3):
                    world.frame(DT)
            finally:
                profiler.remove_sink(frames.append)
    assert [f.index for f in frames] == [0, 1, 2]
    for frame in frames:
        scopes = [s for t in frame.threads for s in t.scopes]
        by_name = {}
        for name, start, end, _core in scopes:
            by_name.setdefault(name, []).append((start, end))
        (player,) = by_name["AnimationPlayer::update"]
        (graph,) = by_name["SceneGraphManager::update"]
        assert player[1] <= graph[0]  # the player, then the scene graph
        # Three jobs each (6 units over kernel_jobs=3), each inside its system's time span.
        for kernel, (start, end) in (("animation_player_kernel", player), ("scene_graph_kernel", graph)):
            assert len(by_name[kernel]) == 3
            assert all(start <= a <= b <= end for a, b in by_name[kernel])
        counters = [c for t in frame.threads for c in t.counters]
        assert [(c[0], c[2]) for c in counters] == [("bones", float(world.num_bones))]


def test_a_refused_job_count_leaves_no_worker_thread_behind(clips: list[CompressedClip]) -> None:
    before = set(threading.enumerate())
    with pytest.raises(ValueError, match="kernel_jobs must be at least 1, got 0"):
        World(clips, threads=2, kernel_jobs=0)
    assert all(not t.is_alive() for t in set(threading.enumerate()) - before)
