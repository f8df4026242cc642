"""A sandboxed LuaJIT 2.1 state (PyPI ``lupa``) for game scripts: one per thread that runs Lua.

:func:`new_lua_state` builds the state a game script runs in. The sandbox takes away everything that reaches
outside the game folder or the process: ``os.execute`` and the other process and file functions of ``os``,
``io.popen``, ``io.open``/``io.lines`` of paths outside the game folder, ``loadfile``/``dofile`` of other paths,
binary chunks (``load`` reads text only), ``debug``, ``ffi``, native modules, and ``require`` of anything but a
``.lua`` file of the game folder. Each refusal is a Lua error naming the function, raised at the script's line.
Python objects are unreachable from Lua (no ``python`` module, every attribute access refused), so a script
reaches the engine only through the functions a binding installs.

Scripts are loaded with their path inside the game folder as chunk name, so an error reads
``game.lua:42: attempt to index a nil value``; :meth:`LuaState.call` runs a function under ``xpcall`` and
returns the error with its Lua traceback instead of raising.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import lupa.luajit21 as lupa

from loligo.errors import LoligoError

# Runs once in a fresh state: takes the dangerous functions away, keeping private references where the
# sandbox's own replacements need them. ``resolve(path)`` (Python) gives the absolute path of a file inside
# the game folder or nil; ``read(path)`` its text.
_SANDBOX = r"""
local resolve, read, game_dir = ...
local real_load, type, error, tostring = load, type, error, tostring
local traceback, getinfo = debug.traceback, debug.getinfo
local ffi = require("ffi")
local real_open, real_lines = io.open, io.lines

-- "file:line: " of the script's call: the first Lua frame on the stack that is not the sandbox's or a
-- binding's (their chunk names start with "=").
local function where()
  for level = 3, 30 do
    local info = getinfo(level, "Sl")
    if info == nil then break end
    if info.source:sub(1, 1) ~= "=" and info.currentline > 0 then
      return info.short_src .. ":" .. info.currentline .. ": "
    end
  end
  return ""
end

local function fail(message) error(where() .. message, 0) end

local function refuse(name)
  return function() fail("sandbox: " .. name .. " is not allowed in a game script") end
end

local function inside(fname, path)
  if type(path) ~= "string" then fail(fname .. ": expected a file name (string), got " .. type(path)) end
  local full = resolve(path)
  if full == nil then fail("sandbox: " .. fname .. " of '" .. path .. "' refused: outside the game folder") end
  return full
end

local function load_text(chunk, name, mode, env)
  local f, err = real_load(chunk, name, "t", env)  -- never "b": bytecode can break out of the VM
  return f, err
end

-- The chunk name of a game file is its path inside the game folder: errors read "game.lua:42: ...".
local function load_game_file(fname, path)
  local full = inside(fname, path)
  local text = read(full)
  if text == nil then return nil, path .. ": cannot read the file" end
  local rel = full:sub(#game_dir + 2)
  return real_load(text, "@" .. rel, "t")
end

for _, name in ipairs({"execute", "exit", "remove", "rename", "tmpname", "getenv", "setlocale"}) do
  os[name] = refuse("os." .. name)
end
io.popen = refuse("io.popen")
io.tmpfile = refuse("io.tmpfile")
io.input = refuse("io.input")
io.output = refuse("io.output")
io.open = function(path, mode) return real_open(inside("io.open", path), mode) end
io.lines = function(path, ...)
  if path == nil then fail("sandbox: io.lines of the standard input is not allowed in a game script") end
  return real_lines(inside("io.lines", path), ...)
end

load = load_text
loadstring = function(s, name) return load_text(s, name) end
loadfile = function(path) return load_game_file("loadfile", path) end
dofile = function(path)
  local f, err = load_game_file("dofile", path)
  if f == nil then fail(err) end
  return f()
end

-- require: the standard libraries already loaded, else a .lua file of the game folder, nothing native.
local loaded = package.loaded
for _, name in ipairs({"debug", "ffi", "jit.util", "jit.profile", "jit.opt"}) do
  loaded[name] = nil
end
require = function(name)
  if type(name) ~= "string" or not name:match("^[%w_]+[%w_%.]*$") or name:find("%.%.") then
    fail("require: expected a module name like 'ai' or 'ai.steer', got " .. tostring(name))
  end
  if loaded[name] ~= nil then return loaded[name] end
  local path = name:gsub("%.", "/") .. ".lua"
  if resolve(path) == nil then
    fail("sandbox: require of '" .. name .. "' refused: only .lua files of the game folder can be required")
  end
  local f, err = load_game_file("require", path)
  if f == nil then fail("require: module '" .. name .. "' not found (" .. err .. ")") end
  local result = f(name)
  if result == nil then result = true end
  loaded[name] = result
  return result
end
debug = nil
module = nil
package = nil
python = nil
collectgarbage("collect")

-- A Python exception (an engine function refused its arguments) carries no place: add the script's.
local function handler(e)
  if type(e) ~= "string" then e = where() .. tostring(e) end
  return traceback(e, 1)
end
local function call(f, ...) return xpcall(f, handler, ...) end
return ffi, call, load_game_file
"""


def _refuse_attributes(obj: object, name: str, is_setting: bool) -> str:
    raise AttributeError("Python attributes are not reachable from a game script")


@dataclass
class LuaState:
    """A sandboxed LuaJIT state for the game folder ``game_dir``. ``lua`` is the lupa runtime (its
    ``globals()`` are the script's globals); ``ffi`` is LuaJIT's FFI library, which only bindings see."""

    lua: lupa.LuaRuntime
    game_dir: Path
    ffi: Any
    _call: Any
    _load_file: Any

    def load(self, path: str | os.PathLike) -> Any:
        """Compile a ``.lua`` file of the game folder (``path`` absolute or relative to it) with its path
        there as chunk name; a syntax error or a path outside the folder raises :class:`ScriptError`."""
        ok, func, err = (self._call(self._load_file, "load", str(path)) + (None, None))[:3]
        if not ok:  # refused: outside the folder
            raise ScriptError(_first_line(func))
        if func is None:  # a syntax error or an unreadable file
            raise ScriptError(str(err))
        return func

    def run_chunk(self, source: str, name: str, *args: object) -> Any:
        """Run engine-side Lua ``source`` (chunk name ``=name``: its frames are never the script's place in a
        message) with ``args``; returns its results."""
        return _run_chunk(self.lua, source, name, *args)

    def call(self, func: Any, *args: object) -> tuple[bool, Any]:
        """Call a Lua function under ``xpcall``: ``(True, first result)`` or ``(False, "file:line: message``
        and the Lua traceback``)``."""
        result = self._call(func, *args)
        if not isinstance(result, tuple):
            return bool(result), None
        return bool(result[0]), result[1] if len(result) > 1 else None


class ScriptError(LoligoError):
    """A game script failed: a syntax or runtime error, a refused sandbox call, a bad engine call."""


def _first_line(message: object) -> str:
    # The traceback follows the message; a load error is the message only.
    return str(message).split("\nstack traceback:", 1)[0]


def _resolver(root: Path) -> tuple[Any, Any]:
    def resolve(path: str) -> str | None:
        try:
            full = (root / path).resolve()  # an absolute path replaces root; symlinks are followed
        except (OSError, ValueError):
            return None
        return str(full) if full == root or root in full.parents else None

    def read(path: str) -> str | None:
        try:
            return Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return None

    return resolve, read


def _run_chunk(lua: lupa.LuaRuntime, source: str, name: str, *args: object) -> Any:
    compiled = lua.eval("load")(source, "=" + name)
    func, err = compiled if isinstance(compiled, tuple) else (compiled, None)
    if func is None:  # a syntax error in the engine's own Lua
        raise RuntimeError(f"engine Lua chunk {name}: {err}")
    return func(*args)


def new_lua_state(game_dir: str | os.PathLike) -> LuaState:
    """A fresh LuaJIT state with the sandbox applied for the game folder ``game_dir``."""
    root = Path(game_dir).resolve()
    if not root.is_dir():
        raise LoligoError(f"{game_dir}: not a folder (a game script's folder was expected)")
    lua = lupa.LuaRuntime(
        register_eval=False, register_builtins=False, unpack_returned_tuples=True, attribute_filter=_refuse_attributes
    )
    resolve, read = _resolver(root)
    ffi, call, load_file = _run_chunk(lua, _SANDBOX, "sandbox", resolve, read, str(root))
    return LuaState(lua, root, ffi, call, load_file)
