"""`loligo.dataset.PoseDataset`: batches of windows from a compressed library of real CMU clips, equal to the
runtime's own sampling, deterministic with a seed, filtered by the catalogue."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from conftest import DATA
from distributed import Client

from loligo.dataset import PoseDataset
from loligo.errors import LoligoError
from loligo.library.run import LOOPBACK_ANY_PORT, compress_library, plan
from loligo.library.tree import Settings
from loligo.math.transform import compose_matrices, forward_kinematics

CLIPS = ["127_14", "49_15", "102_09", "140_05"]  # one hierarchy, 6 to 190 samples at 24 fps


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    root = tmp_path_factory.mktemp("dataset")
    src, dst = root / "src", root / "lib"
    (src / "acl").mkdir(parents=True)
    for name in CLIPS:
        shutil.copyfile(DATA / "acl" / f"{name}.acl.sjson", src / "acl" / f"{name}.acl.sjson")
    shutil.copyfile(DATA / "bvh" / "12_01.bvh", src / "12_01.bvh")  # another hierarchy
    # Threads in this process: the library code is the same, without the start-up of worker processes.
    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=LOOPBACK_ANY_PORT) as client:
        summary = compress_library(plan(src, dst, Settings()), client)
    assert summary.done == len(CLIPS) + 1
    return dst


def test_windows_equal_the_runtime_sample_and_forward_kinematics(library):
    local = PoseDataset(library, where="format = 'acl'", window=5, batch_size=32, seed=3, threads=2)
    obj = PoseDataset(library, where="format = 'acl'", window=5, batch_size=32, seed=3, threads=2, space="object")
    a, o = next(local.random_batches(1)), next(obj.random_batches(1))
    assert a.rotations.shape == (32, 5, local.num_bones, 4) and a.rotations.dtype == np.float32
    assert o.matrices.shape == (32, 5, local.num_bones, 3, 4) and np.array_equal(a.time, o.time)
    assert np.all(np.diff(a.clip) >= 0)  # sorted by clip
    for i in (0, 13, 31):
        cc = local.compressed[a.clip[i]]
        for k in (0, 4):
            rot, tr, sc = cc.sample(a.time[i, k])
            np.testing.assert_allclose(a.rotations[i, k], rot, atol=1e-6)
            np.testing.assert_allclose(a.translations[i, k], tr, atol=1e-6)
            world = forward_kinematics(compose_matrices(rot, tr, sc), cc.layout.parents)
            np.testing.assert_allclose(o.matrices[i, k], world[:, :3, :], atol=1e-5)
            np.testing.assert_allclose(o.positions[i, k], world[:, :3, 3], atol=1e-5)
    # Consecutive frames at the clip's rate.
    rates = np.array([local.clips[c].rate for c in a.clip])
    np.testing.assert_allclose(np.diff(a.time, axis=1), 1 / rates[:, None] * np.ones((1, 4)))
    local.close()
    obj.close()


def test_the_same_seed_gives_the_same_batches_on_any_thread_count(library):
    one = PoseDataset(library, where="format = 'acl'", window=3, batch_size=64, seed=7, threads=1)
    two = PoseDataset(library, where="format = 'acl'", window=3, batch_size=64, seed=7, threads=2)
    other = PoseDataset(library, where="format = 'acl'", window=3, batch_size=64, seed=8, threads=2)
    for x, y in zip(one.random_batches(3), two.random_batches(3), strict=True):
        assert np.array_equal(x.clip, y.clip) and np.array_equal(x.rotations, y.rotations)
    assert not np.array_equal(next(one.random_batches(1)).time, next(other.random_batches(1)).time)
    assert not np.array_equal(next(one.random_batches(1, epoch=1)).time, next(one.random_batches(1)).time)
    for d in (one, two, other):
        d.close()


def test_sequential_batches_visit_every_window_once(library):
    ds = PoseDataset(library, where="format = 'acl' AND samples >= :n", params={"n": 10}, window=4, batch_size=50)
    assert sorted(r.source for r in ds.clips) == sorted(f"acl/{c}.acl.sjson" for c in CLIPS if c != "140_05")
    batches = list(ds.sequential_batches())
    starts = np.concatenate([np.round(b.time[:, 0] * 24).astype(int) for b in batches])
    clips = np.concatenate([b.clip for b in batches])
    expected = [(c, s) for c, rec in enumerate(ds.clips) for s in range(rec.samples - 3)]
    assert sorted(zip(clips.tolist(), starts.tolist(), strict=True)) == expected
    assert ds.num_windows == len(expected) and len(batches[-1].clip) <= 50
    ds.close()


def test_resampled_windows_and_bad_requests(library):
    ds = PoseDataset(library, where="source = '12_01.bvh'", window=2, batch_size=8, rate=30.0)
    b = next(ds.random_batches(1))
    np.testing.assert_allclose(np.diff(b.time, axis=1), 1 / 30)
    with pytest.raises(LoligoError, match="another hierarchy"):
        PoseDataset(library)
    with pytest.raises(LoligoError, match="no clip matches"):
        PoseDataset(library, where="bones > 1000")
    with pytest.raises(LoligoError, match="bad filter"):
        PoseDataset(library, where="nonsense ==")
    with pytest.raises(LoligoError, match="space must be"):
        PoseDataset(library, space="world")
    with pytest.raises(LoligoError, match="positions need"):
        _ = b.positions
    ds.close()


def test_bench_dataset_reads_the_same_windows_from_raw_npz_memory_maps(library, tmp_path):
    from loligo.bench import dataset_bench

    ds = PoseDataset(library, where="format = 'acl'", window=4, batch_size=16, seed=1)
    clips, starts = ds.draw(np.random.default_rng(0))
    raw = dataset_bench.RawReader(dataset_bench.write_raw(ds, tmp_path), window=4)
    assert isinstance(raw.arrays[0][0], np.memmap)
    ours, theirs = ds.poses(clips, starts), raw.poses(np.sort(clips), starts[np.argsort(clips, kind="stable")])
    np.testing.assert_allclose(ours.translations, theirs[1], atol=1e-3)  # metres: within the compression error
    assert np.abs(np.abs(np.sum(ours.rotations * theirs[0], axis=-1)) - 1).max() < 1e-4
    ds.close()
    result = dataset_bench.run(library, "format = 'acl'", window=4, batch_size=16, batches=2, repeats=1)
    assert result["clips"] == len(CLIPS) and result["raw_npz_bytes"] > result["lanim_bytes"]
    assert result["raw_poses_per_s"] > 0 and result["local_poses_per_s_2_threads"] > 0
    assert set(result["targets_met"]) == {"disk_ratio", "speed_vs_raw_2_threads"}
