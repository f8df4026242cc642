"""Games as scripts: the crowd game in Lua and in Python, callbacks, errors per frame, --strict, hot reload, GC."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from script_helpers import CROWD_GAME, game_loop

from loligo.script.loop import StrictStop


def final_state(path: Path, frames: int, **options: object) -> dict:
    with game_loop(path, settings={"characters": 40}, dt=0.1, **options) as loop:
        loop.run(frames)
        e = loop.engine
        slots = [s for s in range(e.units.used) if e.units.generations[s] % 2]
        return {
            "positions": e.positions[slots].copy(),
            "headings": e.headings[slots].copy(),
            "clips": [e.animation_player_clip(s) for s in slots],
            "times": [e.animation_player_time(s) for s in slots],
            "speeds": [e.animation_player_speed(s) for s in slots],
            "generations": [e.units.generations[s] for s in slots],
        }


@pytest.fixture(scope="module")
def lua_crowd() -> dict:
    return final_state(CROWD_GAME / "game.lua", 240)


def test_the_crowd_game_leaves_the_same_world_in_lua_and_in_python(lua_crowd: dict) -> None:
    py = final_state(CROWD_GAME / "game.py", 240)
    assert lua_crowd["clips"] == py["clips"] and lua_crowd["generations"] == py["generations"]
    np.testing.assert_allclose(lua_crowd["positions"], py["positions"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(lua_crowd["headings"], py["headings"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(lua_crowd["times"], py["times"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(lua_crowd["speeds"], py["speeds"], rtol=0, atol=1e-9)


def test_the_crowd_game_uses_events_clip_switches_and_new_units(lua_crowd: dict) -> None:
    assert len(lua_crowd["clips"]) == 40
    assert len(set(lua_crowd["clips"])) == 3  # every gait's clip is playing
    assert max(lua_crowd["generations"]) >= 3  # characters left after three arrivals and new ones came
    assert np.abs(lua_crowd["positions"][:, [0, 2]]).max() <= 20.0 + 1e-9


def test_the_numpy_version_plays_the_same_game() -> None:
    lua = final_state(CROWD_GAME / "game.lua", 60)
    vec = final_state(CROWD_GAME / "game_numpy.py", 60)
    assert lua["clips"] == vec["clips"]
    np.testing.assert_allclose(lua["positions"], vec["positions"], rtol=0, atol=1e-9)


def test_callbacks_run_in_order_with_events_of_the_last_frame(tmp_path: Path) -> None:
    (tmp_path / "game.lua").write_text("""
log = {}
function init() u = World.spawn(0, 0, 0, 0, 0); log[#log + 1] = "init" end
function update(dt)
  log[#log + 1] = "update " .. World.frame()
  if World.frame() == 0 then Events.send("hello", u, 7); Events.send("again", u, 8) end
end
function on_event(e) log[#log + 1] = e.name .. " " .. e.value .. " " .. tostring(e.unit == u) end
function shutdown() log[#log + 1] = "shutdown" end
""")
    with game_loop(tmp_path / "game.lua") as loop:
        loop.run(3)
        log = list(loop.game.env.log.values())
    assert log == ["init", "update 0", "hello 7 true", "again 8 true", "update 1", "update 2", "shutdown"]


def test_an_error_is_reported_once_per_frame_and_the_game_goes_on(tmp_path: Path) -> None:
    (tmp_path / "game.lua").write_text(
        "frames = 0\nfunction update(dt)\n  frames = frames + 1\n  if frames % 2 == 0 then local t = nil; t.x = 1 end\nend\n"
    )
    reports: list = []
    with game_loop(tmp_path / "game.lua", reports) as loop:
        loop.run(6)
        assert loop.game.env.frames == 6 and loop.errors == 3
    assert [f for f, _ in reports] == [1, 3, 5]  # World.frame() of each failing frame, once each
    assert reports[0][1].startswith("game.lua:4: attempt to index local 't' (a nil value)\nstack traceback:")


def test_strict_stops_at_the_first_error(tmp_path: Path) -> None:
    (tmp_path / "game.lua").write_text("function update(dt)\n  error('boom')\nend\n")
    with (
        game_loop(tmp_path / "game.lua", strict=True) as loop,
        pytest.raises(StrictStop, match="update: game.lua:2: boom"),
    ):
        loop.run(5)


def test_errors_in_a_python_game_name_the_file_and_line(tmp_path: Path) -> None:
    (tmp_path / "game.py").write_text("def update(dt):\n    return undefined_name\n")
    reports: list = []
    with game_loop(tmp_path / "game.py", reports) as loop:
        loop.step()
    assert reports[0][1].startswith("game.py:2: NameError: name 'undefined_name' is not defined\ntraceback:")


def edit(path: Path, text: str) -> None:
    stamp = path.stat().st_mtime_ns
    path.write_text(text)
    os.utime(path, ns=(stamp + 10**9, stamp + 10**9))  # a new modification time even on coarse clocks


def test_hot_reload_keeps_persistent_tables_and_a_bad_edit_keeps_the_old_code(tmp_path: Path) -> None:
    game = tmp_path / "game.lua"
    game.write_text("""
local state = persistent("state", {count = 0})
scratch = "old"
function update(dt) state.count = state.count + 1; mode = "v1" end
""")
    reports: list = []
    with game_loop(game, reports) as loop:
        loop.run(3)
        edit(
            game,
            """
local state = persistent("state", {count = 1000})
function update(dt) state.count = state.count + 10; mode = "v2"; kept = state.count; seen = scratch end
""",
        )
        loop.step()  # runs v1, then reloads between frames
        loop.step()
        assert (loop.game.env.mode, loop.game.env.kept, loop.game.env.seen) == ("v2", 14, None)
        edit(game, "function update(dt) mode = 'v3' \n")
        loop.step()
        loop.step()
        assert (loop.game.env.mode, loop.game.env.kept) == ("v2", 34)  # the old code still runs
    assert len(reports) == 1
    assert reports[0][1].startswith("reload refused, the old code keeps running: game.lua:2: 'end' expected")


def test_the_gc_budget_keeps_memory_bounded_and_collects_only_between_frames(tmp_path: Path) -> None:
    game = tmp_path / "game.lua"
    game.write_text("""
function update(dt)
  before = collectgarbage("count")
  local keep = {}
  for i = 1, 2000 do keep[i] = {i, i, i} end  -- about 150 KB of garbage a frame (kept: not sunk by the JIT)
  during = collectgarbage("count") - before
end
""")
    with game_loop(game, gc_step_kb=400) as loop:
        memory = []
        for _ in range(200):
            loop.step()
            memory.append(loop.game.memory_kb())
        grew = loop.game.env.during
    assert grew > 50  # nothing was collected while the script ran: the collector is stopped during update
    assert max(memory[100:]) < 4 * max(memory[:20])  # and the per-frame steps keep up with the garbage
    assert max(memory) < 8 * 1024


def test_render_draws_the_scripts_world_and_takes_its_camera(tmp_path: Path) -> None:
    (tmp_path / "game.lua").write_text("""
function init() for i = 1, 6 do World.spawn(i % 3, i, 0, 0, 0) end end
function update(dt)
  if World.frame() == 1 then Render.set_camera(0, 3, 12, 0, 1, 0) end
  draws = Render.draw_count()
end
""")
    with game_loop(tmp_path / "game.lua", render=("null", (320, 180))) as loop:
        loop.run(3)
        renderer = loop.engine.renderer.renderer
        assert loop.game.env.draws == renderer.last.draws >= 2  # the ground and the characters
        assert renderer.camera.eye == (0, 3, 12) and renderer.scene.graph is loop.engine.pools.graph
    with game_loop(tmp_path / "game.lua") as loop:  # headless: the calls do nothing
        loop.run(2)
        assert loop.game.env.draws == 0


def test_profiler_scopes_and_counters_from_a_script_reach_the_trace(tmp_path: Path) -> None:
    from loligo import profiler
    from loligo.profiler.chrome_trace import load_chrome_trace

    (tmp_path / "game.lua").write_text("""
function update(dt)
  Profiler.begin_scope("ai")
  Profiler.counter("thinkers", 42)
  Profiler.end_scope()
  Profiler.begin_scope("left open")  -- closed by the loop at the frame's end
end
""")
    trace = tmp_path / "trace.json"
    with profiler.session(trace_path=trace), game_loop(tmp_path / "game.lua") as loop:
        loop.run(3)
    events = load_chrome_trace(trace)
    scopes = [e["name"] for e in events if e["ph"] == "X"]
    assert scopes.count("ai") == 3 and scopes.count("left open") == 3 and scopes.count("Script::update") == 3
    assert [e["args"] for e in events if e["ph"] == "C" and e["name"] == "thinkers"][0] == {"value": 42.0}
