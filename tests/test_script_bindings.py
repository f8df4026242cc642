"""The declaration's functions from Lua and from Python: types, handles, vectors, buffers, errors with places."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from script_helpers import game_loop

from loligo.script import api
from loligo.script import declaration as decl
from loligo.script.engine import ScriptEngine
from loligo.script.lua_binding import lua_source
from loligo.script.lua_runtime import ScriptError

LUA_PROBE = """
function check(code)  -- runs `code` and returns its error's first line (or "ok")
  local f = loadstring(code, "=probe")
  local ok, err = pcall(f)
  return ok and "ok" or tostring(err)
end
"""


def lua_loop(tmp_path: Path, body: str, reports: list | None = None, **options: object):
    game = tmp_path / "game.lua"
    game.write_text(body)
    return game_loop(game, reports, **options)


def py_loop(tmp_path: Path, body: str, reports: list | None = None, **options: object):
    game = tmp_path / "game.py"
    game.write_text(body)
    return game_loop(game, reports, **options)


def test_every_declared_function_is_bound_in_both_languages_and_implemented(tmp_path: Path) -> None:
    with lua_loop(tmp_path, "") as loop:
        lua = loop.game.state.lua
        for f in decl.functions():
            assert lua.eval(f"type({f.qualified})") == "function" or lua.eval(f"type({f.qualified})") == "userdata"
            assert callable(getattr(api.MODULES[f.module], f.name))
            if f.impl is not None:
                assert callable(getattr(ScriptEngine, f.impl)), f.qualified
    assert set(api.MODULES) == {m.name for m in decl.MODULES}
    assert "World.get_positions = function(buffer)" in lua_source()  # generated, not written by hand


def test_vectors_cross_as_numbers_and_come_back_as_several_values(tmp_path: Path) -> None:
    script = """
function init()
  u = World.spawn(0, 1.5, 0, -2, 0.25)
  Unit.set_position(u, 3, 4, 5)
  px, py, pz = Unit.position(u)
  qx, qy, qz, qw = Quaternion.from_axis_angle(0, 2, 0, 1.0)
  rx, ry, rz = Quaternion.rotate(qx, qy, qz, qw, 1, 0, 0)
  len = Vector3.length(Vector3.normalize(3, 0, 4))
end
"""
    with lua_loop(tmp_path, script) as loop:
        env = loop.game.env
        assert (env.px, env.py, env.pz) == (3, 4, 5)
        assert (env.qx, env.qz) == (0, 0) and env.qy == pytest.approx(np.sin(0.5))
        assert (env.rx, env.rz) == pytest.approx((np.cos(1.0), -np.sin(1.0)))
        assert env.len == pytest.approx(1.0)
    with py_loop(tmp_path, "from loligo.script.api import World, Unit\nu = None\n"
                 "def init():\n    global u\n    u = World.spawn(0, 1.5, 0, -2, 0.25)\n") as loop:  # fmt: skip
        assert api.Unit.position(loop.game.env["u"]) == (1.5, 0.0, -2.0)
        assert api.Unit.rotation(loop.game.env["u"]) == pytest.approx((0, np.sin(0.125), 0, np.cos(0.125)))


def test_a_stale_handle_is_an_error_naming_the_function_at_the_scripts_line(tmp_path: Path) -> None:
    script = "function init()\n  u = World.spawn(0, 0, 0, 0, 0)\n  World.destroy(u)\nend\nfunction update(dt)\n  local x = Unit.position(u)\nend\n"
    reports: list = []
    with lua_loop(tmp_path, script, reports) as loop:
        assert loop.game.env.u is not None
        loop.step()
        loop.step()
    assert [f for f, _ in reports] == [0, 1]  # once per frame, and the game went on
    first = reports[0][1].splitlines()[0]
    assert first == "game.lua:6: Unit.position: argument 'unit' is a stale unit handle (the unit was destroyed)"
    assert "stack traceback:" in reports[0][1] and "game.lua:6: in function" in reports[0][1]


def test_a_reused_slot_does_not_revive_old_handles(tmp_path: Path) -> None:
    script = (
        "function init()\n  a = World.spawn(0, 0, 0, 0, 0)\n  World.destroy(a)\n  b = World.spawn(1, 5, 0, 0, 0)\nend\n"
    )
    with lua_loop(tmp_path, script) as loop:
        a, b = loop.game.env.a, loop.game.env.b
        assert a != b and a % 2**24 == b % 2**24  # the same slot, another generation
        assert loop.game.state.lua.eval(f"Unit.alive({a})") is False
        assert loop.game.state.lua.eval(f"Unit.alive({b})") is True
        assert loop.game.state.lua.eval("Unit.alive('x')") is False


@pytest.mark.parametrize(
    ("call", "expected"),
    [
        ("World.spawn('walk', 0, 0, 0, 0)", "World.spawn: argument 'clip' expected integer, got string"),
        ("World.spawn(0.5, 0, 0, 0, 0)", "World.spawn: argument 'clip' expected integer, got number"),
        ("World.spawn(0, 0, 0)", "World.spawn: argument 'position' expected Vector3 (x, y, z), got nothing"),
        ("World.spawn(0, 0, {}, 0, 0)", "World.spawn: argument 'position' expected Vector3 (x, y, z), got table"),
        ("World.spawn(9, 0, 0, 0, 0)", "World.spawn: clip 9 is outside 0..2"),
        ("Unit.position(true)", "Unit.position: argument 'unit' expected Unit, got boolean"),
        ("Unit.position(12345)", "Unit.position: argument 'unit' is a stale unit handle (the unit was destroyed)"),
        ("Unit.heading(2 * 2^24)", "Unit.heading: argument 'unit' is a stale unit handle (the unit was destroyed)"),
        ("Unit.set_position(World.spawn(0, 0, 0, 0, 0), 'a', 0, 0)",
         "Unit.set_position: argument 'position' expected Vector3 (x, y, z), got string"),
        ("Unit.set_heading(World.spawn(0, 0, 0, 0, 0))", "Unit.set_heading: argument 'heading' expected number, got nothing"),
        ("World.nop(1)", "World.nop: takes 0 arguments, got 1"),
        ("Events.send(3, 0, 0)", "Events.send: argument 'name' expected string, got number"),
        ("World.get_positions({})", "World.get_positions: argument 'buffer' expected Buffer (from World.buffer), got table"),
        ("World.buffer(-1)", "World.buffer: argument 'size' expected integer >= 0, got -1"),
        ("Profiler.end_scope()", "Profiler.end_scope: no scope is open"),
    ],
)  # fmt: skip
def test_wrong_arguments_name_function_argument_and_expected_type(tmp_path: Path, call: str, expected: str) -> None:
    with lua_loop(tmp_path, LUA_PROBE) as loop:
        ok, message = loop.game.state.call(loop.game.state.lua.eval("function() " + call + " end"))
        assert not ok
        assert message.splitlines()[0].endswith(expected)


def test_wrong_arguments_from_python_read_the_same(tmp_path: Path) -> None:
    reports: list = []
    script = "from loligo.script.api import World, Unit\n\ndef update(dt):\n    World.spawn(0, 0, 'z', 0, 0)\n"
    with py_loop(tmp_path, script, reports) as loop:
        loop.step()
    first = reports[0][1].splitlines()[0]
    assert first == "game.py:4: World.spawn: argument 'position' expected Vector3 (x, y, z), got string"


def test_bulk_positions_through_an_ffi_buffer_and_a_numpy_array(tmp_path: Path) -> None:
    script = """
function init()
  for i = 1, 5 do World.spawn(i % 3, i, 0, -i, 0) end
  buf = World.buffer(15)
  n = World.get_positions(buf)
  for s = 0, n - 1 do buf[3 * s + 1] = 10 * s end
  World.set_positions(buf, n)
end
"""
    with lua_loop(tmp_path, script) as loop:
        assert loop.game.env.n == 5
        np.testing.assert_array_equal(loop.engine.positions[:5], [[i, 10 * (i - 1), -i] for i in range(1, 6)])
    script = "from loligo.script.api import World\n\ndef init():\n    global u\n    u = World.spawn(0, 1, 2, 3, 0)\n"
    with py_loop(tmp_path, script) as loop:
        buf = api.World.buffer(3)
        assert api.World.get_positions(buf) == 1 and buf.tolist() == [1, 2, 3]
        api.World.set_positions(np.array([4.0, 5.0, 6.0]), 1)
        assert api.Unit.position(loop.game.env["u"]) == (4, 5, 6)
        api.Unit.set_position(loop.game.env["u"], buf[0], np.float32(2.5), np.int64(7))  # NumPy scalars are numbers
        assert api.Unit.position(loop.game.env["u"]) == (1, 2.5, 7)
        with pytest.raises(ScriptError, match="argument 'position' expected Vector3 .x, y, z., got boolean"):
            api.Unit.set_position(loop.game.env["u"], True, 0, 0)


def test_python_api_outside_a_game_is_an_error() -> None:
    api.unbind()
    with pytest.raises(ScriptError, match="World.nop: no game is running"):
        api.World.nop()


def test_lua_buffers_are_engine_memory_released_when_lua_collects_them(tmp_path: Path) -> None:
    script = "function init()\n  for i = 1, 200 do local b = World.buffer(1000); b[999] = i end\n  collectgarbage('collect')\nend\n"
    with lua_loop(tmp_path, script) as loop:
        assert len(loop.engine.buffers) < 10
        kept = loop.game.state.lua.eval("World.buffer(4)")
        loop.game.state.lua.globals().kept = kept
        assert (
            loop.game.state.call(
                loop.game.state.lua.eval("function() kept[3] = 2.5; return World.get_positions(kept) end")
            )[1]
            == 0
        )
        assert [a.tolist() for a in loop.engine.buffers.values() if a.size == 4] == [[0.0, 0.0, 0.0, 2.5]]


def test_handles_forged_with_a_free_slots_generation_are_refused_in_python(tmp_path: Path) -> None:
    script = "from loligo.script.api import World\n\ndef init():\n    World.destroy(World.spawn(0, 0, 0, 0, 0))\n"
    with py_loop(tmp_path, script):
        forged = 2 << 24  # slot 0 at its current (free) generation
        assert not api.Unit.alive(forged)
        with pytest.raises(ScriptError, match="Unit.position: argument 'unit' is a stale unit handle"):
            api.Unit.position(forged)
