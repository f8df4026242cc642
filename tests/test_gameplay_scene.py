"""The pickup scene: parallel runs (Numba and Lua handlers) give the serial run's world state exactly, the
player-island remedies change the islands but not the result, and no entity is in two jobs of a frame."""

from __future__ import annotations

import numpy as np
import pytest

from loligo.gameplay.scene import PickupScene
from loligo.jobs import JobSystem

DT = 1.0 / 60.0


def _run(threads: int, handlers: str, seed: int, player: str = "none", frames: int = 40, characters: int = 300,
         debug: bool = False, trace: bool = False):  # fmt: skip
    with JobSystem(threads) as jobs:
        scene = PickupScene(characters, jobs, handlers, player, seed, think_interval=0.1, debug=debug, trace=trace)
        frames_run = [scene.frame(DT) for _ in range(frames)]
        return scene, frames_run


def _assert_same_state(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("handlers", ["numba", "lua"])
@pytest.mark.parametrize("seed", range(4))
def test_a_parallel_run_gives_exactly_the_serial_world_state(handlers: str, seed: int) -> None:
    serial, frames = _run(1, handlers, seed)
    parallel, _ = _run(2, handlers, seed)
    assert sum(f.stats.events for f in frames) > 1000  # think, collide, pickup and respawn all happened
    state = serial.state()
    assert state["score"][0] == state["inventory"].sum() > 0 and len(state["effects"]) == state["score"][0]
    _assert_same_state(state, parallel.state())


def test_the_numba_and_lua_handlers_follow_the_same_rules() -> None:
    numba, _ = _run(2, "numba", 7, frames=20)
    lua, _ = _run(2, "lua", 7, frames=20)
    a, b = numba.state(), lua.state()
    assert a["score"][0] == b["score"][0] > 0
    np.testing.assert_allclose(a["position"], b["position"], atol=1e-9)  # cos/sin tables may differ in the last bit


def test_debug_mode_runs_the_scene_without_a_breach_and_gives_the_same_state() -> None:
    for handlers in ("numba", "lua"):
        checked, _ = _run(2, handlers, 3, frames=10, characters=120, debug=True)
        plain, _ = _run(2, handlers, 3, frames=10, characters=120)
        _assert_same_state(checked.state(), plain.state())


def test_the_player_island_and_its_remedies() -> None:
    runs = {mode: _run(2, "numba", 5, mode, frames=20) for mode in ("island", "global", "commutes")}
    shares = {mode: np.median([f.stats.largest_share for f in frames]) for mode, (_, frames) in runs.items()}
    assert shares["island"] > 0.5  # the aura reaches most of the crowd: one island holds most events
    assert shares["global"] < 0.05 and shares["commutes"] < 0.05
    states = {mode: scene.state() for mode, (scene, _) in runs.items()}
    for state in states.values():  # other islands, so the same effects and sounds in another order
        state["effects"] = state["effects"][np.lexsort(state["effects"].T)]
        state["sounds"] = np.sort(state["sounds"])
    player = runs["island"][0].player
    for mode in ("global", "commutes"):
        charge = states[mode].pop("charge")
        np.testing.assert_allclose(charge, states["island"]["charge"], rtol=1e-12)  # the adds come in another order
        assert charge[player] > 0
        _assert_same_state(states[mode], {k: v for k, v in states["island"].items() if k != "charge"})


def test_no_entity_is_in_two_jobs_of_a_frame() -> None:
    with JobSystem(2) as jobs:
        scene = PickupScene(400, jobs, "numba", "commutes", seed=2, think_interval=0.1, trace=True)
        for _ in range(15):
            scene.frame(DT)
            trace = scene.gameplay.last_trace
            owner: dict[int, int] = {}
            for j, events in enumerate(trace.jobs):
                touched = trace.index[events][trace.joins[events]]
                for entity in np.unique(touched).tolist():
                    assert owner.setdefault(entity, j) == j
            assert scene.player not in owner  # a commuting slot joins nothing
            assert len(trace.jobs) > 1
