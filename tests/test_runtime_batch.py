"""The crowd player matches single-instance playback, on any range split and on two threads at once, and
allocates nothing per frame; ``sample_many`` equals ``CompressedClip.sample`` at every time."""

from __future__ import annotations

import numpy as np
import pytest
from runtime_clips import allocations, assert_pose, compressed

from loligo.anim.runtime.batch import BatchPlayer, sample_many
from loligo.anim.runtime.playback import Playback
from loligo.jobs import JobSystem

CROWD_CASES = [
    ("104_30", "default", 1e-4),
    ("76_07", "default", 1e-4),
    ("09_02_with_scale", "default", 1e-4),
    ("12_01", "default", 1e-2),
    ("12_01", "bitsquid", 1e-2),
]


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    folder = tmp_path_factory.mktemp("crowd")
    return [compressed(folder, case) for case in CROWD_CASES]


def crowd(clips, n: int, seed: int = 0) -> tuple[BatchPlayer, list[Playback]]:
    """A batch player and the same instances as single players."""
    rng = np.random.default_rng(seed)
    batch = BatchPlayer(clips)
    singles = []
    for _ in range(n):
        c = int(rng.integers(len(clips)))
        t = float(rng.uniform(0, clips[c].duration))
        speed, loop = float(rng.uniform(-0.5, 2.0)), bool(rng.random() < 0.8)
        batch.add(c, time=t, speed=speed, loop=loop)
        singles.append(Playback(clips[c], time=t, speed=speed, loop=loop))
    return batch, singles


def assert_same(batch: BatchPlayer, singles: list[Playback]) -> None:
    off = batch.bone_offsets
    for i, p in enumerate(singles):
        rows = slice(off[i], off[i + 1])
        assert batch.times[i] == p.time
        for got, want in zip((batch.rotations, batch.translations, batch.scales), p.pose(), strict=True):
            np.testing.assert_array_equal(got[rows], want)


def test_batch_matches_single_players_over_frames_and_seeks(clips):
    batch, singles = crowd(clips, 40)
    assert_same(batch, singles)
    rng = np.random.default_rng(1)
    for frame in range(60):
        dt = float(rng.choice([1 / 24, 1 / 60, 0.4, 0.0]))
        batch.advance(dt)
        for p in singles:
            p.advance(dt)
        if frame % 10 == 9:
            i = int(rng.integers(len(singles)))
            t = float(rng.uniform(-1, 12))
            batch.seek(i, t)
            singles[i].seek(t)
        assert_same(batch, singles)


def test_any_split_into_ranges_gives_the_same_poses(clips):
    whole, _ = crowd(clips, 30, seed=2)
    split, _ = crowd(clips, 30, seed=2)
    for frame in range(20):
        whole.advance(0.05)
        cut = (7 * frame) % 31
        split.advance(0.05, cut, 30)
        split.advance(0.05, 0, cut)
    np.testing.assert_array_equal(whole.rotations, split.rotations)
    np.testing.assert_array_equal(whole.translations, split.translations)
    np.testing.assert_array_equal(whole.times, split.times)


def test_two_threads_on_disjoint_ranges_give_the_same_poses(clips):
    one, _ = crowd(clips, 200, seed=3)
    two, _ = crowd(clips, 200, seed=3)
    with JobSystem(threads=2) as jobs:
        for _ in range(30):
            one.advance(1 / 30)
            jobs.parallel_for(two.num_instances, lambda a, b: two.advance(1 / 30, a, b), grain=25, name="crowd")
    np.testing.assert_array_equal(one.rotations, two.rotations)
    np.testing.assert_array_equal(one.scales, two.scales)


def test_layout_of_the_crowd_arrays(clips):
    batch, singles = crowd(clips, 12, seed=4)
    bones = [len(p.clip.bone_names) for p in singles]
    assert batch.num_instances == 12
    assert batch.num_bones == sum(bones)
    np.testing.assert_array_equal(batch.bone_offsets, np.concatenate(([0], np.cumsum(bones))))
    assert batch.parents.dtype == np.int32 and batch.rotations.dtype == np.float32
    assert batch.rotations.shape == (sum(bones), 4) and batch.scales.shape == (sum(bones), 3)
    for i, p in enumerate(singles):
        rows = batch.parents[batch.bone_offsets[i] : batch.bone_offsets[i + 1]]
        local = np.where(rows >= 0, rows - batch.bone_offsets[i], -1)
        np.testing.assert_array_equal(local, p.clip.layout.parents)
        assert np.all(rows < np.arange(batch.bone_offsets[i], batch.bone_offsets[i + 1]))  # parents first
    # Adding after the first use keeps every instance where it was.
    batch.advance(0.3)
    times = batch.times.copy()
    batch.add(0, time=1.0)
    np.testing.assert_array_equal(batch.times[:12], times)
    assert batch.num_instances == 13 and batch.times[12] == 1.0


def test_bad_ranges_and_indices_are_refused(clips):
    batch, _ = crowd(clips, 5)
    with pytest.raises(IndexError):
        batch.advance(0.1, 3, 9)
    with pytest.raises(IndexError):
        batch.add(len(clips))
    with pytest.raises(ValueError, match="times"):
        batch.seek_many(np.zeros(2), 0, 5)
    with pytest.raises(ValueError):
        batch.times[0] = 3.0  # a read-only view


def test_crowd_frames_allocate_nothing(clips):
    batch, _ = crowd(clips, 100, seed=5)
    batch.advance(0.0)

    def frames() -> int:
        for _ in range(1000):
            batch.advance(1 / 60)
        return 1000

    kept, peak, nrt = allocations(frames, lambda: batch.advance(0.0, 0, 0))
    assert kept < 256 and peak < 256 and nrt == 0


def test_sample_many_equals_sample_at_every_time(clips):
    rng = np.random.default_rng(6)
    for clip in clips:
        times = np.concatenate((rng.uniform(-0.2, clip.duration + 0.2, 40), [clip.duration, 0.0, 0.0]))
        rot, tr, sc = sample_many(clip, times, dtype=np.float64)
        assert rot.shape == (len(times), len(clip.bone_names), 4)
        for m, t in enumerate(times):
            assert_pose((rot[m], tr[m], sc[m]), clip.sample(t), f"{clip.name} at {t:.4f} s")
        rot32, _, _ = sample_many(clip, times)
        assert rot32.dtype == np.float32
        np.testing.assert_allclose(rot32, rot, atol=1e-6)
    empty = sample_many(clips[0], np.zeros(0))
    assert empty[0].shape == (0, len(clips[0].bone_names), 4)


def test_a_player_built_with_its_instances_equals_one_added_to_instance_by_instance(clips):
    added, _ = crowd(clips, 25, seed=7)
    built = BatchPlayer.build(
        clips, added.clip_indices, times=added.times, speeds=added.speeds.copy(), loops=added.loops.copy()
    )
    for player in (added, built):
        player.advance(0.7)
        player.seek(3, 0.2)
    for got, want in zip((built.rotations, built.translations, built.scales, built.parents, built.bone_offsets),
                         (added.rotations, added.translations, added.scales, added.parents, added.bone_offsets),
                         strict=True):  # fmt: skip
        np.testing.assert_array_equal(got, want)
    assert BatchPlayer.build(clips, []).num_instances == 0
    with pytest.raises(IndexError):
        BatchPlayer.build(clips, [0, len(clips)])
