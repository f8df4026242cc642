"""A game written in Lua: its callbacks, hot reload with persistent tables, and the garbage collector's budget.

The script runs in its own environment (a table whose misses read the sandboxed globals and the engine
modules), so a reload starts from fresh globals; what must survive a reload lives in tables the script gets
from ``persistent(name, default)``: the first call keeps ``default`` under ``name``, later calls (after a
reload too) return that same table. A reload whose file does not compile, or whose top level fails, keeps the
old code running and reports the error.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from loligo.script.engine import Event, ScriptEngine
from loligo.script.lua_binding import bind_lua
from loligo.script.lua_runtime import LuaState, ScriptError, new_lua_state

_HOST = r"""
local log = ...
local select, tostring, concat = select, tostring, table.concat
function print(...)  -- to the game loop's log, not the process's stdout
  local parts = {}
  for i = 1, select("#", ...) do parts[i] = tostring((select(i, ...))) end
  log(concat(parts, "\t"))
end
local registry = {}
function persistent(name, default)
  if type(name) ~= "string" then error("persistent: argument 'name' expected string, got " .. type(name), 2) end
  if registry[name] == nil then
    if type(default) ~= "table" then error("persistent: argument 'default' expected table, got " .. type(default), 2) end
    registry[name] = default
  end
  return registry[name]
end
local setmetatable, setfenv, collectgarbage = setmetatable, setfenv, collectgarbage
local base = _G
local function new_env(chunk)
  local env = setmetatable({}, {__index = base})
  setfenv(chunk, env)
  return env
end
-- The budget: the collector does `kb` kilobytes' worth of work here and none while the script runs.
local function gc_step(kb)
  collectgarbage("step", kb)
  collectgarbage("stop")
end
return new_env, gc_step
"""

Log = Callable[[str], None]


class LuaGame:
    """The Lua script ``path`` (its folder is the game folder) bound to ``engine``. ``gc_step_kb``: the
    collector's work per frame in kilobytes (0: LuaJIT's own incremental collector, run as memory grows).
    ``print`` in the script goes to ``log``."""

    def __init__(self, path: Path, engine: ScriptEngine, gc_step_kb: int = 0, log: Log = print) -> None:
        self.path = Path(path)
        self.state: LuaState = new_lua_state(self.path.parent)
        self._make_event = bind_lua(self.state, engine)
        self._new_env, self._gc_step = self.state.run_chunk(_HOST, "host", log)
        self.gc_step_kb = gc_step_kb
        if gc_step_kb:
            self.state.lua.eval("collectgarbage")("stop")
        self._stamp = self._file_stamp()
        self.env = self._load()

    def _file_stamp(self) -> tuple[int, int]:
        st = os.stat(self.path)
        return st.st_mtime_ns, st.st_size

    def _load(self) -> Any:
        chunk = self.state.load(self.path.name)
        env = self._new_env(chunk)
        ok, message = self.state.call(chunk)
        if not ok:
            raise ScriptError(str(message))
        return env

    def reload_if_changed(self) -> str | None:
        """Reload the script if its file changed; the error message if the new code was refused."""
        try:
            stamp = self._file_stamp()
        except OSError as exc:
            return f"{self.path.name}: cannot read the file for a reload: {exc.strerror}"
        if stamp == self._stamp:
            return None
        self._stamp = stamp
        try:
            self.env = self._load()
        except ScriptError as exc:
            return f"reload refused, the old code keeps running: {exc}"
        return None

    def call(self, name: str, *args: object) -> str | None:
        """Call the callback ``name`` if the script defines it; the error message and traceback if it failed."""
        func = self.env[name]
        if func is None:
            return None
        ok, message = self.state.call(func, *args)
        return None if ok else str(message)

    def event(self, event: Event) -> object:
        return self._make_event(event.name, event.unit, event.value)

    def collect_garbage(self) -> None:
        if self.gc_step_kb:
            self._gc_step(self.gc_step_kb)

    def memory_kb(self) -> float:
        return float(self.state.lua.eval("collectgarbage('count')"))
