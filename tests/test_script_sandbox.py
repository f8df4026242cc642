"""The sandboxed LuaJIT state: each way out of the game folder or the process is refused, with the script's line."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from loligo.errors import LoligoError
from loligo.script.lua_runtime import ScriptError, new_lua_state


@pytest.fixture
def game(tmp_path: Path) -> Path:
    folder = tmp_path / "game"
    (folder / "ai").mkdir(parents=True)
    (folder / "ai" / "steer.lua").write_text("return {speed = 2}\n")
    (folder / "notes.txt").write_text("inside\n")
    (tmp_path / "secret.txt").write_text("outside\n")
    (tmp_path / "evil.lua").write_text("return 'escaped'\n")
    return folder


def run(game: Path, body: str) -> tuple[bool, object]:
    """Run ``body`` as the function ``probe`` of the file ``game.lua`` (so errors name its line 2)."""
    (game / "game.lua").write_text(f"function probe()\n{body}\nend\n")
    state = new_lua_state(game)
    state.call(state.load("game.lua"))
    return state.call(state.lua.globals().probe)


def refused(game: Path, body: str, *words: str) -> str:
    ok, message = run(game, body)
    assert not ok
    first = str(message).splitlines()[0]
    assert first.startswith("game.lua:2: "), first
    for word in words:
        assert word in first
    assert "stack traceback:" in str(message)
    return first


@pytest.mark.parametrize("name", ["execute", "exit", "remove", "rename", "tmpname", "getenv"])
def test_os_process_and_file_functions_are_refused(game: Path, name: str) -> None:
    refused(game, f'os.{name}("ls")', f"os.{name} is not allowed")


def test_io_popen_is_refused(game: Path) -> None:
    refused(game, 'io.popen("echo hi")', "io.popen is not allowed")


@pytest.mark.parametrize("path", ["../secret.txt", "SECRET_ABSOLUTE", "ai/../../secret.txt"])
def test_io_open_outside_the_game_folder_is_refused(game: Path, path: str) -> None:
    path = str(game.parent / "secret.txt") if path == "SECRET_ABSOLUTE" else path
    refused(game, f'local f = io.open("{path}")', "io.open", "outside the game folder")


def test_a_symlink_out_of_the_game_folder_is_refused(game: Path) -> None:
    os.symlink(game.parent / "secret.txt", game / "link.txt")
    refused(game, 'local f = io.open("link.txt")', "outside the game folder")


def test_io_lines_outside_and_of_stdin_are_refused(game: Path) -> None:
    refused(game, 'for l in io.lines("../secret.txt") do end', "io.lines", "outside the game folder")
    refused(game, "for l in io.lines() do end", "standard input")


def test_io_open_inside_the_game_folder_reads_relative_to_it(game: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(game.parent)  # not the current directory: the game folder
    assert run(game, 'local f = io.open("notes.txt"); local s = f:read("*l"); f:close(); return s') == (True, "inside")


def test_loadfile_and_dofile_of_other_paths_are_refused(game: Path) -> None:
    refused(game, 'local f = loadfile("../evil.lua")', "loadfile", "outside the game folder")
    refused(game, f'local v = dofile("{game.parent / "evil.lua"}")', "dofile", "outside the game folder")
    assert run(game, 'return loadfile("ai/steer.lua")().speed') == (True, 2)


def test_binary_chunks_are_refused(game: Path) -> None:
    ok, message = run(game, "local f, err = load(string.dump(function() end)); return err")
    assert ok and "wrong mode" in message
    assert run(game, "local f = loadstring(string.dump(function() end)); return f")[1] is None


def test_debug_ffi_python_and_native_modules_are_gone(game: Path) -> None:
    assert run(game, "return debug == nil and python == nil and package == nil and module == nil") == (True, True)
    refused(game, 'require("ffi")', "module 'ffi' not found")
    refused(game, 'require("debug")', "module 'debug' not found")
    refused(game, 'require("jit.util")', "module 'jit.util' not found")


def test_require_reads_only_lua_files_of_the_game_folder(game: Path) -> None:
    assert run(game, 'return require("ai.steer").speed + require("ai.steer").speed') == (True, 4)
    refused(game, 'require("../evil")', "expected a module name")
    refused(game, 'require("evil")', "module 'evil' not found")


def test_python_objects_are_unreachable(game: Path) -> None:
    state = new_lua_state(game)
    state.lua.globals().engine_fn = len  # what a binding installs: callable, nothing more
    ok, message = state.call(state.lua.eval("function() return engine_fn.__self__ end"))
    assert not ok and "not reachable" in str(message)
    assert state.call(state.lua.eval("function(t) return engine_fn('abc') end")) == (True, 3)


def test_errors_name_the_file_and_line_with_a_traceback(game: Path) -> None:
    (game / "game.lua").write_text("local t = nil\nfunction bad()\n  return t.x\nend\n")
    state = new_lua_state(game)
    state.call(state.load("game.lua"))
    ok, message = state.call(state.lua.globals().bad)
    assert not ok
    assert message.startswith("game.lua:3: attempt to index upvalue 't' (a nil value)\nstack traceback:\n")
    assert "game.lua:3: in function" in message


def test_a_syntax_error_and_a_path_outside_raise_script_errors(game: Path) -> None:
    (game / "game.lua").write_text("function f(\n")
    with pytest.raises(ScriptError, match=r"^game.lua:2: .*expected"):
        new_lua_state(game).load("game.lua")
    with pytest.raises(ScriptError, match="outside the game folder"):
        new_lua_state(game).load(game.parent / "evil.lua")
    with pytest.raises(LoligoError, match="not a folder"):
        new_lua_state(game / "notes.txt")


def test_each_state_is_independent(game: Path) -> None:
    a, b = new_lua_state(game), new_lua_state(game)
    a.lua.execute("shared = 1")
    assert b.lua.eval("shared") is None


def test_one_state_per_thread_runs_the_same_script(game: Path) -> None:
    from concurrent.futures import ThreadPoolExecutor

    (game / "game.lua").write_text("function work(n) local s = 0; for i = 1, n do s = s + i % 7 end; return s end\n")

    def play(n: int) -> int:
        state = new_lua_state(game)  # states are not shared between threads
        state.call(state.load("game.lua"))
        return state.call(state.lua.globals().work, n)[1]

    with ThreadPoolExecutor(2) as pool:
        assert list(pool.map(play, [100_000, 100_001])) == [
            sum(i % 7 for i in range(1, n + 1)) for n in (100_000, 100_001)
        ]
