"""The engine behind the script interface: units borrow animation instances from per-clip pools."""

from __future__ import annotations

import numpy as np
from script_helpers import shipped_clips

from loligo.engine.scene_graph import placement_matrices
from loligo.script.engine import ScriptEngine


def pose_of(engine: ScriptEngine, slot: int) -> np.ndarray:
    pools = engine.pools
    i = pools.instance(engine._clip[slot], engine._local[slot])
    a, b = pools.player.bone_offsets[i], pools.player.bone_offsets[i + 1]
    return pools.player.rotations[a:b]


def expected_rotations(engine: ScriptEngine, slot: int) -> np.ndarray:
    clip = engine.clips[engine.animation_player_clip(slot)]
    return clip.sample(engine.animation_player_time(slot))[0]


def test_units_switch_clips_and_pools_grow_keeping_every_time() -> None:
    clips = list(shipped_clips())
    with ScriptEngine(clips) as engine:
        handles = [engine.world_spawn(i % 3, float(i), 0.0, 0.0, 0.1 * i) for i in range(20)]
        for _ in range(5):
            engine.advance(1 / 30)
        engine.animation_player_set_speed(3, 2.0)
        engine.animation_player_play(4, 2, 0.75)  # clip 1 -> 2: a free instance of pool 2, seeked
        for _ in range(3):
            engine.advance(1 / 30)
        assert engine.animation_player_clip(4) == 2
        assert abs(engine.animation_player_time(4) - (0.75 + 3 / 30)) < 1e-9
        assert abs(engine.animation_player_time(3) - (5 / 30 + 6 / 30)) < 1e-9
        before = {s: engine.animation_player_time(s) for s in range(20)}
        more = [engine.world_spawn(0, 0.0, 0.0, float(i), 0.0) for i in range(40)]  # pool 0 must grow
        assert not engine.pools.built
        engine.advance(0.0)
        for s in range(20):
            assert abs(engine.animation_player_time(s) - before[s]) < 1e-9
        for s in [0, 3, 4, 25]:
            np.testing.assert_allclose(np.abs(pose_of(engine, s)), np.abs(expected_rotations(engine, s)), atol=2e-4)
        assert len(handles) + len(more) == engine.world_unit_count() == 60


def test_world_matrices_follow_each_units_placement_and_free_instances_stay_out() -> None:
    clips = list(shipped_clips())
    with ScriptEngine(clips) as engine:
        a = engine.world_spawn(0, 1.0, 0.0, 2.0, 0.5)
        b = engine.world_spawn(0, 0.0, 0.0, 0.0, 0.0)
        engine.world_destroy(b & 0xFFFFFF)
        engine.advance(1 / 60)
        engine.positions[a & 0xFFFFFF] = (5.0, 0.0, -3.0)
        engine.advance(1 / 60)
        rows = engine.pools.bone_rows(0, engine._local[0])
        world = engine.pools.graph.world
        placement = placement_matrices(np.array([[5.0, 0.0, -3.0]]), np.array([0.5]))[0]
        root_local = engine.pools.player.translations[rows[0]]
        np.testing.assert_allclose(world[rows[0], :, 3], placement[:, :3] @ root_local + placement[:, 3], atol=1e-4)
        assert engine.unit_bone_position(a & 0xFFFFFF, 0) == tuple(float(v) for v in world[rows[0], :, 3])
        free = [i for i in range(len(engine.pools._owner_rows)) if engine.pools._owner_rows[i] < 0]
        offsets = engine.pools.player.bone_offsets
        assert free and all(not world[offsets[i] : offsets[i + 1]].any() for i in free)
