"""The crowd scene: who stands where playing what, what a run measures, and the crowd benchmark's figures."""

from __future__ import annotations

import numpy as np
import pytest

from loligo.anim.runtime import CompressedClip
from loligo.bench import crowd_bench
from loligo.data import compiled_clips
from loligo.engine import World
from loligo.engine.crowd import SPACING, SPEEDS, populate, run_crowd


@pytest.fixture(scope="module")
def clips(tmp_path_factory: pytest.TempPathFactory) -> list[CompressedClip]:
    return compiled_clips(tmp_path_factory.mktemp("cache"))


def _crowd(clips: list[CompressedClip], characters: int, seed: int) -> World:
    world = World(clips, 1)
    populate(world, characters, seed)
    return world


def test_a_crowd_spreads_over_every_clip_time_speed_and_a_grid(clips: list[CompressedClip]) -> None:
    with _crowd(clips, 300, seed=5) as world:
        batch = world.player.batch
        assert world.num_units == 300
        assert set(batch.clip_indices.tolist()) == {0, 1, 2}
        durations = np.array([clips[c].duration for c in batch.clip_indices])
        assert np.all((batch.times >= 0) & (batch.times <= durations)) and np.ptp(batch.times / durations) > 0.9
        assert np.all((batch.speeds >= SPEEDS[0]) & (batch.speeds <= SPEEDS[1]))
        origins = world.scene_graph.placements[:, :, 3]
        gaps = np.linalg.norm(origins[:, None] - origins[None], axis=-1) + np.eye(300) * 1e9
        assert gaps.min() == pytest.approx(SPACING)  # nobody stands inside a neighbour
        same = _crowd(clips, 300, seed=5)
        other = _crowd(clips, 300, seed=6)
        with same, other:
            assert np.array_equal(same.player.batch.times, batch.times)
            assert not np.array_equal(other.player.batch.times, batch.times)


def test_a_run_times_every_frame_and_both_systems(clips: list[CompressedClip]) -> None:
    seen = []
    run = run_crowd(clips, characters=25, frames=6, threads=2, on_frame=seen.append)
    assert run.frames == 6 and len(seen) == 6 and run.threads == 2 and run.characters == 25
    assert np.allclose(run.frame_ms, [t.total * 1000 for t in seen])
    assert np.all(run.animation_ms + run.scene_graph_ms <= run.frame_ms)
    with _crowd(clips, 25, seed=0) as world:
        assert run.bones == world.num_bones
    summary = run.summary()
    assert summary["frame_ms_median"] == pytest.approx(np.median(run.frame_ms))
    assert summary["frame_ms_p95"] == pytest.approx(np.percentile(run.frame_ms, 95))


def test_crowd_benchmark_reports_each_thread_count_on_one_crowd(clips: list[CompressedClip]) -> None:
    steps = []
    result = crowd_bench.run(
        clips, bones=4000, frames=6, block=4, thread_counts=(1, 2), on_step=lambda: steps.append(1)
    )
    assert len(steps) == 4  # two blocks (4 + 2 frames) per thread count
    assert result["characters"] == crowd_bench.characters_for(clips, 4000)
    assert abs(result["bones"] - 4000) < 0.2 * 4000
    assert [r["threads"] for r in result["runs"]] == [1, 2] and result["runs"][0]["speedup"] == 1.0
    for row in result["runs"]:
        assert row["systems_ms_median"] > 0 and row["frame_ms_p95"] >= row["frame_ms_median"]
        assert row["bones_per_second"] == pytest.approx(result["bones"] / (row["systems_ms_median"] / 1000))
    assert result["meets_target"] == (result["runs"][1]["systems_ms_median"] < crowd_bench.TARGET_MS)
