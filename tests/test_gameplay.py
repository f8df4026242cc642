"""The gameplay frame: handlers in Numba, Lua and Python, queued commands in their documented order,
debug-mode access checks, stale events, and the profiler's island jobs."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from loligo import profiler
from loligo.gameplay import (
    AccessError,
    Entities,
    EntityError,
    EventType,
    Gameplay,
    HandlerError,
    NumbaHandler,
    PythonHandler,
)
from loligo.gameplay import commands as cmd
from loligo.gameplay.lua import LuaHandler, LuaScript
from loligo.jobs import JobError, JobSystem

SCHEMA = {"health": (), "position": ("x", "y"), "score": ()}
TYPES = [EventType("hit", ("a", "b"), ("damage",)), EventType("mark", ("who",), ("tag",))]


@njit(nogil=True, cache=True)
def _hit(rows, index, payload, out, n, health):
    for k in range(len(rows)):
        r = rows[k]
        health[index[r, 1]] -= payload[r, 0]
        n = cmd.spawn_effect(out, n, k, payload[r, 0], 0.0, 0)
        n = cmd.spawn_effect(out, n, k, payload[r, 0], 1.0, 0)
    return n


@njit(nogil=True, cache=True)
def _mark(rows, index, payload, out, n, score):
    for k in range(len(rows)):
        r = rows[k]
        n = cmd.add(out, n, k, index[r, 0], 2, payload[r, 0], 0)
        n = cmd.spawn_effect(out, n, k, payload[r, 0], 2.0, 1)
    return n


@njit(nogil=True, cache=True)
def _hit_bystander(rows, index, payload, out, n, health):
    for k in range(len(rows)):
        health[index[rows[k], 1] + 1] -= 1.0  # the entity after b: not in the event
    return n


def _world(threads: int, debug: bool = False):
    entities = Entities(64, SCHEMA)
    ids = entities.create_many(40)
    entities.components["health"][:] = 100.0
    jobs = JobSystem(threads)
    return entities, ids, jobs, Gameplay(entities, TYPES, jobs, debug=debug, jobs_per_thread=3)


def test_commands_apply_in_island_then_event_then_push_order_on_any_thread_count() -> None:
    logs = []
    for threads in (1, 2):
        entities, ids, jobs, game = _world(threads)
        with jobs:
            game.on("hit", NumbaHandler(_hit, ("health",), max_commands=2))
            game.on("mark", NumbaHandler(_mark, ("score",), max_commands=2))
            # islands: {0,1,2} (events 0, 2, 4), {5, 6} (events 1, 5), {9} (event 3)
            game.events.emit("hit", ids[0], ids[1], payload=[10.0])
            game.events.emit("hit", ids[5], ids[6], payload=[11.0])
            game.events.emit("mark", ids[2], payload=[12.0])
            game.events.emit("mark", ids[9], payload=[13.0])
            game.events.emit("hit", ids[1], ids[2], payload=[14.0])
            game.events.emit("mark", ids[6], payload=[15.0])
            stats = game.process()
        assert (stats.events, stats.islands, stats.largest, stats.commands) == (6, 3, 3, 12)
        effects = game.log.all_effects()
        logs.append(effects)
        # rank 0 = the three-event island, then the two-event one, then the single; within: event, then push
        assert effects[:, 0].tolist() == [10, 10, 12, 14, 14, 11, 11, 15, 13]
        assert effects[:, 1].tolist() == [0, 1, 2, 0, 1, 0, 1, 2, 2]
        health = entities.components["health"]
        assert health[[1, 2, 6]].tolist() == [90.0, 86.0, 89.0]
        assert entities.components["score"][[2, 9, 6]].tolist() == [12.0, 13.0, 15.0]
        assert game.events.count == 0
    np.testing.assert_array_equal(logs[0], logs[1])


def test_a_global_entity_joins_no_island_and_is_changed_only_through_commands() -> None:
    entities = Entities(8, SCHEMA)
    board = entities.create(is_global=True)
    a, b = entities.create(), entities.create()
    with JobSystem(1) as jobs:
        game = Gameplay(entities, TYPES, jobs, trace=True)
        game.on("mark", NumbaHandler(_mark, ("score",), max_commands=2))
        game.on("hit", NumbaHandler(_hit, ("health",), max_commands=2))
        game.events.emit("hit", a, board, payload=[1.0])
        game.events.emit("hit", b, board, payload=[2.0])
        game.events.emit("mark", board, payload=[3.0])
        stats = game.process()
    assert stats.islands == 3  # the board joins nothing: three islands of one event
    assert entities.index(board) not in game.last_trace.islands.entities.tolist()
    assert entities.components["score"][entities.index(board)] == 3.0


def test_stale_events_are_dropped_and_ids_carry_their_generation() -> None:
    entities, ids, jobs, game = _world(1)
    with jobs:
        game.on("hit", NumbaHandler(_hit, ("health",), max_commands=2))
        game.events.emit("hit", ids[0], ids[1], payload=[5.0])
        game.events.emit("hit", ids[2], ids[3], payload=[5.0])
        entities.destroy(ids[3])
        reborn = entities.create()
        assert entities.index(reborn) == ids[3] & 0xFFFFFFFF and reborn != ids[3]
        stats = game.process()
    assert (stats.events, stats.stale) == (1, 1)
    assert entities.components["health"][entities.index(reborn)] == 0.0  # the new occupant was not hit
    with pytest.raises(EntityError, match=r"entity #3\.1 is not alive"):
        entities.index(ids[3])


def test_out_of_event_access_is_caught_in_debug_mode_naming_type_handler_and_entity() -> None:
    entities, ids, jobs, game = _world(2, debug=True)
    with jobs:
        game.on("hit", NumbaHandler(_hit_bystander, ("health",)))
        game.events.emit("hit", ids[3], ids[4], payload=[1.0])
        with pytest.raises(AccessError) as caught:
            game.process()
    message = str(caught.value)
    assert "event 'hit' (a=#3.1, b=#4.1)" in message and "'_hit_bystander'" in message
    assert "changed health of entity #5.1" in message


def test_python_handlers_read_globals_but_not_strangers() -> None:
    entities = Entities(8, SCHEMA)
    board = entities.create(is_global=True)
    a, b, stranger = entities.create(), entities.create(), entities.create()
    seen = []

    def on_hit(access, x, y, damage):
        seen.append(access.get("score", entities.index(board)))  # reading a global entity is allowed
        access.set("health", y, access.get("health", y) - damage)
        access.add(entities.index(board), "score", damage)
        if damage > 1:
            access.get("health", entities.index(stranger))

    with JobSystem(1) as jobs:
        game = Gameplay(entities, TYPES, jobs, debug=True)
        game.on("hit", PythonHandler(on_hit))
        game.events.emit("hit", a, b, payload=[1.0])
        game.process()
        assert entities.components["score"][0] == 1.0 and seen == [0.0]
        game.events.emit("hit", a, b, payload=[2.0])
        with pytest.raises(AccessError, match=r"handler 'on_hit': read entity #3\.1"):
            game.process()


LUA = """
function on_hit(a, b, damage)
  health[b] = health[b] - damage
  local p = position[a]
  p.x = p.x + 1
  spawn_effect(damage, 0, 0)
  add(0, "score", damage)
end
function on_mark(who, tag)
  if tag > 1 then health[who + 1] = 0 end
  if tag < 0 then add(who, "nothing", 1) end
  play_sound(tag)
end
"""


def _lua_world(tmp_path, threads: int, debug: bool):
    entities = Entities(64, SCHEMA)
    board = entities.create(is_global=True)
    ids = entities.create_many(40)
    entities.components["health"][:] = 100.0
    jobs = JobSystem(threads)
    game = Gameplay(entities, TYPES, jobs, debug=debug)
    (tmp_path / "test.lua").write_text(LUA)
    script = LuaScript(tmp_path / "test.lua", entities, TYPES, debug=debug)
    game.on("hit", LuaHandler(script, "on_hit", max_commands=2))
    game.on("mark", LuaHandler(script, "on_mark", max_commands=1))
    return entities, board, ids, jobs, game, script


@pytest.mark.parametrize("debug", [False, True])
def test_lua_handlers_run_on_one_state_per_worker_thread(tmp_path, debug: bool) -> None:
    entities, board, ids, jobs, game, script = _lua_world(tmp_path, 2, debug)
    with jobs:
        for _frame in range(20):
            for i in range(0, 38, 2):
                game.events.emit("hit", ids[i], ids[i + 1], payload=[1.0])
            game.process()
    health = entities.components["health"]
    assert health[entities.ids_of(np.arange(2, 40, 2)) & 0xFFFFFFFF].tolist() == [80.0] * 19
    assert entities.components["position"][1:39:2, 0].tolist() == [20.0] * 19
    assert entities.components["score"][0] == 20 * 19
    assert len(game.log.all_effects()) == 20 * 19
    assert 1 <= script.states <= 2


def test_lua_access_breaches_and_bad_commands_are_one_line_errors(tmp_path) -> None:
    entities, board, ids, jobs, game, _ = _lua_world(tmp_path, 1, debug=True)
    with jobs:
        game.events.emit("mark", ids[4], payload=[2.0])
        with pytest.raises(AccessError, match=r"event 'mark' \(who=#5\.1\), handler 'on_mark': wrote entity #6\.1"):
            game.process()
        game.events.emit("hit", ids[4], board, payload=[2.0])  # a global entity is read-only
        with pytest.raises(AccessError, match=r"handler 'on_hit': wrote entity #0\.1"):
            game.process()
        game.events.emit("mark", ids[4], payload=[-1.0])
        with pytest.raises(
            HandlerError, match=r"handler 'on_mark' on event 'mark': test.lua:11: add: unknown component"
        ):
            game.process()
    (tmp_path / "broken.lua").write_text("function on_hit(\n")
    with pytest.raises(HandlerError, match=r"broken.lua:2: .*"):
        LuaScript(tmp_path / "broken.lua", entities, TYPES)._runner()
    (tmp_path / "escape.lua").write_text("local ffi = require('ffi')\n")
    with pytest.raises(HandlerError, match=r"escape.lua:1: require: module 'ffi' not found"):
        LuaScript(tmp_path / "escape.lua", entities, TYPES)._runner()


def test_handler_rules_checked_in_release_mode_too() -> None:
    entities, ids, jobs, game = _world(2)
    with jobs:
        game.events.emit("mark", ids[0], payload=[1.0])
        with pytest.raises(HandlerError, match="no handler is registered"):
            game.process()
        game.events.clear()
        game.on("mark", NumbaHandler(_mark, ("score",), max_commands=1))
        game.events.emit("mark", ids[0], payload=[1.0])
        with pytest.raises(JobError, match=r"handler '_mark' pushed 2 commands for 1 'mark' events"):
            game.process()


def test_each_island_job_is_a_profiler_scope_and_the_islands_are_counters() -> None:
    recorder = profiler.Recorder()
    recorder.enable()
    entities = Entities(64, SCHEMA)
    ids = entities.create_many(40)
    with JobSystem(2) as jobs:
        game = Gameplay(entities, TYPES, jobs, recorder=recorder)
        game.on("hit", NumbaHandler(_hit, ("health",), max_commands=2))
        for i in range(0, 40, 2):
            game.events.emit("hit", ids[i], ids[i + 1], payload=[1.0])
        game.events.emit("hit", ids[0], ids[2], payload=[1.0])
        stats = game.process()
    frame = recorder.frame_end()
    names = [s[0] for t in frame.threads for s in t.scopes]
    assert names.count("Gameplay::islands") == names.count("Gameplay::events") == 1
    assert sorted(n for n in names if n.startswith("gameplay_islands[")) == [f"gameplay_islands[{j}]" for j in range(4)]
    counters = {c[0]: c[2] for t in frame.threads for c in t.counters}
    assert counters == {"islands": 19, "largest_island_share": 3 / 21}
    assert stats.islands == 19 and len(stats.job_seconds) == len(stats.job_cpu_seconds) == 4
    assert 0 < stats.efficiency <= 1.0 and stats.serial_cpu_seconds > 0


def test_the_parallel_bound_is_amdahl_and_the_largest_job() -> None:
    from loligo.gameplay import FrameStats

    stats = FrameStats(job_cpu_seconds=[3.0, 1.0], serial_cpu_seconds=1.0)
    assert stats.parallel_bound(1) == 1.0
    assert stats.parallel_bound(2) == 5.0 / 4.0  # the 3-second job (one island) sets the pace
    assert FrameStats(job_cpu_seconds=[1.0] * 4).parallel_bound(2) == 2.0
    assert stats.parallel_bound(2, serial_cpu_seconds=3.0) == 8.0 / 7.0  # serial systems outside the events
