"""The scene graph's world matrices against forward kinematics of real clips (Clip.to_object_space)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA

import loligo
from loligo.anim.clip import Clip
from loligo.engine.scene_graph import SceneGraph, placement_matrices, to_4x4
from loligo.errors import LoligoError
from loligo.io import load_clips
from loligo.jobs import JobSystem


@pytest.fixture(scope="module")
def decoded() -> list[Clip]:
    """Two real clips with different skeletons, compressed and decoded as the player would see them."""
    clips = [load_clips(DATA / "acl" / "127_14.acl.sjson")[0], load_clips(DATA / "bvh" / "12_01.bvh", unit=0.056444)[0]]
    return [loligo.compress(c).decompress() for c in clips]


def _stack(poses: list[tuple[Clip, int]]) -> tuple[np.ndarray, ...]:
    """Global rows of several units (clip, sample): parents, unit offsets, local rotations/translations/scales."""
    offsets = np.cumsum([0] + [c.num_bones for c, _ in poses])
    parents = np.concatenate(
        [
            np.where(c.skeleton.parents < 0, -1, c.skeleton.parents + o)
            for (c, _), o in zip(poses, offsets, strict=False)
        ]
    )
    rot, tr, sc = (np.concatenate([getattr(c, a)[s] for c, s in poses]).astype(np.float32)
                   for a in ("rotations", "translations", "scales"))  # fmt: skip
    return parents, offsets, rot, tr, sc


def _object_space(clip: Clip, sample: int) -> np.ndarray:
    return clip.to_object_space()[sample]


@pytest.mark.parametrize("threads", [1, 2])
def test_world_matrices_match_forward_kinematics_of_the_decoded_clips(decoded: list[Clip], threads: int) -> None:
    a, b = decoded
    poses = [(a, 0), (b, 100), (a, a.num_samples - 1), (b, 7), (a, 13)]
    parents, offsets, rot, tr, sc = _stack(poses)
    rng = np.random.default_rng(1)
    placements = placement_matrices(rng.uniform(-20, 20, size=(len(poses), 3)), rng.uniform(-np.pi, np.pi, len(poses)))
    with JobSystem(threads) as jobs:
        graph = SceneGraph(parents, offsets, placements, jobs, kernel_jobs=3)
        graph.update(rot, tr, sc)
    assert graph.world.dtype == np.float32 and graph.world.shape == (len(parents), 3, 4)
    for u, (clip, sample) in enumerate(poses):
        expected = to_4x4(placements[u]).astype(np.float64) @ _object_space(clip, sample)
        got = to_4x4(graph.world[offsets[u] : offsets[u + 1]])
        # float32 through chains of ~20 bones, up to 35 m from the origin (float32 steps there: 4e-6 m)
        np.testing.assert_allclose(got, expected, atol=5e-5)
        np.testing.assert_allclose(got[:, :3, :3], expected[:, :3, :3], atol=1e-5)


def test_negative_and_non_uniform_scale_compose_like_the_reference() -> None:
    clip = load_clips(DATA / "acl" / "09_02_with_scale.acl.sjson")[0]
    assert not np.allclose(clip.scales, 1.0)
    samples = [0, clip.num_samples // 2, clip.num_samples - 1]
    parents, offsets, rot, tr, sc = _stack([(clip, s) for s in samples])
    with JobSystem(2) as jobs:
        graph = SceneGraph(parents, offsets, placement_matrices(np.zeros((3, 3)), np.zeros(3)), jobs)
        graph.update(rot, tr, sc)
    for u, s in enumerate(samples):
        np.testing.assert_allclose(
            to_4x4(graph.world[offsets[u] : offsets[u + 1]]), _object_space(clip, s), atol=1e-4, rtol=1e-5
        )


def test_thread_counts_and_job_counts_give_identical_bits(decoded: list[Clip]) -> None:
    a, b = decoded
    poses = [(a if i % 3 else b, (7 * i) % 30) for i in range(40)]
    parents, offsets, rot, tr, sc = _stack(poses)
    placements = placement_matrices(np.arange(120.0).reshape(40, 3), np.linspace(0, 3, 40))
    results = []
    for threads, kernel_jobs in ((1, 1), (2, 10), (2, 40)):
        with JobSystem(threads) as jobs:
            graph = SceneGraph(parents, offsets, placements, jobs, kernel_jobs)
            graph.update(rot, tr, sc)
            results.append(graph.world.copy())
    assert all(np.array_equal(results[0], r) for r in results[1:])


def test_bad_hierarchies_and_shapes_are_refused() -> None:
    with JobSystem(1) as jobs:
        eye = placement_matrices(np.zeros((2, 3)), np.zeros(2))
        with pytest.raises(LoligoError, match="bone row 3 has parent 1"):
            SceneGraph(np.array([-1, 0, -1, 1]), np.array([0, 2, 4]), eye, jobs)  # parent in another unit
        with pytest.raises(LoligoError, match="bone row 1 has parent 1"):
            SceneGraph(np.array([-1, 1]), np.array([0, 2]), eye[:1], jobs)
        with pytest.raises(LoligoError, match="unit offsets must run from 0 to the bone count 3"):
            SceneGraph(np.array([-1, 0, 1]), np.array([0, 2]), eye[:1], jobs)
        with pytest.raises(LoligoError, match=r"placements have shape \(2, 3, 4\), expected \(1, 3, 4\)"):
            SceneGraph(np.array([-1, 0]), np.array([0, 2]), eye, jobs)
        graph = SceneGraph(np.array([-1, 0]), np.array([0, 2]), eye[:1], jobs)
        with pytest.raises(LoligoError, match=r"float32 \(3, 4\), expected float32 \(2, 4\)"):
            graph.update(np.zeros((3, 4), np.float32), np.zeros((2, 3), np.float32), np.ones((2, 3), np.float32))
        with pytest.raises(LoligoError, match=r"float64 \(2, 3\), expected float32 \(2, 3\)"):
            graph.update(np.zeros((2, 4), np.float32), np.zeros((2, 3)), np.ones((2, 3), np.float32))
