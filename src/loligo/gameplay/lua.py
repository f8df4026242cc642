"""Lua handlers: one LuaJIT state per worker thread (``loligo.script``'s sandboxed state), each holding the
same script.

lupa releases the GIL while Lua runs, so states on different threads run at the same time. To keep them
from taking the GIL back for every component access, the engine's glue reads and writes the component arrays
and the command buffers in place through LuaJIT's FFI (raw pointers into the NumPy arrays); the FFI stays
with the glue, the script runs in the sandbox and sees its components, the queued commands and the game
folder. In debug mode the components are proxies that check every access against the event's entities.
"""

from __future__ import annotations

import json
import os
import re
import threading
from pathlib import Path
from typing import Any

import numpy as np
from lupa.luajit21 import LuaError

from loligo.gameplay.entities import Entities
from loligo.gameplay.events import EventType
from loligo.gameplay.handlers import HandlerError, Run
from loligo.script.lua_runtime import ScriptError, new_lua_state

# The glue, run once per state (before the script) with the schema filled in: it installs the components and
# the command functions as the script's globals and returns the function that runs a run of events.
_GLUE = r"""
local ffi, env, debug_mode, fields, addresses, global_addr, comp_ids = ...
local error, setmetatable, format, type, tostring = error, setmetatable, string.format, type, tostring
local structs = {}
for name, f in pairs(fields) do
  if #f > 0 then
    local decl = "typedef struct { double " .. table.concat(f, ", ") .. "; } loligo_" .. name .. "_t;"
    ffi.cdef(decl)
    structs[name] = true
  end
end
local is_global = ffi.cast("uint8_t*", global_addr)
local allowed = {}
local out, n, cap, k = nil, 0, 0, 0  -- the current run's command buffer and event position
local function breach(e, what)
  error(format("loligo-access|%d|%d|%s", k, e, what), 0)
end
local function check(e, write)
  if allowed[e] then return end
  if not write and is_global[e] ~= 0 then return end
  breach(e, write and "wrote" or "read")
end
local function readonly(row, name, e)
  return setmetatable({}, {
    __index = function(_, f) return row[f] end,
    __newindex = function() breach(e, "wrote " .. name .. " of") end,
  })
end
for name, addr in pairs(addresses) do
  local ptr = ffi.cast(structs[name] and ("loligo_" .. name .. "_t*") or "double*", addr)
  if debug_mode then
    env[name] = setmetatable({}, {
      __index = function(_, e)
        check(e, false)
        if structs[name] and not allowed[e] then return readonly(ptr[e], name, e) end
        return ptr[e]
      end,
      __newindex = function(_, e, v) check(e, true); ptr[e] = v end,
    })
  else
    env[name] = ptr
  end
end
local function push(kind, e, a, b, c)
  if n < cap then
    local r = out + n * 6
    r[0] = k; r[1] = kind; r[2] = e; r[3] = a; r[4] = b; r[5] = c
  end
  n = n + 1
end
env.add = function(e, component, amount, field)
  local id = comp_ids[component]
  if id == nil then error("add: unknown component " .. tostring(component), 2) end
  push(0, e, id, amount, field or 0)
end
env.spawn_effect = function(x, y, kind) push(1, -1, x, y, kind or 0) end
env.play_sound = function(sound) push(2, -1, sound, 0, 0) end
env.destroy = function(e) push(3, e, 0, 0, 0) end
env.is_global = function(e) return is_global[e] ~= 0 end
local function allow(e) if is_global[e] == 0 then allowed[e] = true end end
local run = {}
-- RUNNERS
return function(type_name, handler_name, rows_addr, count, index_addr, payload_addr, out_addr, start, capacity)
  local h = env[handler_name]
  if type(h) ~= "function" then error("the script defines no function " .. handler_name, 0) end
  out, n, cap = ffi.cast("double*", out_addr), start, capacity
  run[type_name](h, ffi.cast("int32_t*", rows_addr), count, ffi.cast("int32_t*", index_addr),
                 ffi.cast("double*", payload_addr))
  allowed = {}
  return n
end
"""


def _runner(kind: EventType) -> str:
    """The glue's loop over a run of ``kind`` events, with the handler's arguments spelled out (a call through
    ``unpack`` would keep LuaJIT from compiling the loop)."""
    slots, values = len(kind.slots), len(kind.payload)
    args = [f"index[r * {slots} + {s}]" for s in range(slots)] + [f"payload[r * {values} + {v}]" for v in range(values)]
    allow = " ".join(f"allow(index[r * {slots} + {s}])" for s in range(slots) if kind.joining[s])
    return (
        f"run[{json.dumps(kind.name)}] = function(h, rows, count, index, payload)\n"
        f"  for kk = 0, count - 1 do\n    local r = rows[kk]\n    k = kk\n"
        f"    if debug_mode then allowed = {{}}; {allow} end\n    h({', '.join(args)})\n  end\nend\n"
    )


_ACCESS = re.compile(r"loligo-access\|(\d+)\|(-?\d+)\|(.*)")


class LuaScript:
    """The ``.lua`` file at ``path`` (its folder is the game folder of the sandbox) whose global functions handle
    events; each thread that runs one gets its own state (made on first use) holding the script.
    ``entities``' components must not be reallocated afterwards (the table has a fixed capacity)."""

    def __init__(
        self, path: str | os.PathLike, entities: Entities, types: list[EventType], debug: bool = False
    ) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise HandlerError(f"{path}: no such Lua script")
        self.name = self.path.name
        self.entities = entities
        self.types = list(types)
        self.debug = debug
        self._local = threading.local()
        self.states = 0  # how many states were made (one per thread that ran the script)
        self._lock = threading.Lock()

    def _runner(self) -> Any:
        runner = getattr(self._local, "runner", None)
        if runner is None:
            state = new_lua_state(self.path.parent)
            lua_table = state.lua.table_from
            ents = self.entities
            fields = lua_table({n: lua_table(list(f)) for n, f in ents.fields.items()})
            addresses = lua_table({n: a.ctypes.data for n, a in ents.components.items()})
            comp_ids = lua_table({n: i for i, n in enumerate(ents.fields)})
            runners = "".join(_runner(t) for t in self.types)
            glue = state.lua.execute("return function(...) " + _GLUE.replace("-- RUNNERS\n", runners) + " end")
            runner = glue(state.ffi, state.lua.globals(), self.debug, fields, addresses, ents.is_global.ctypes.data,
                          comp_ids)  # fmt: skip
            try:
                script = state.load(self.path)
            except ScriptError as exc:
                raise HandlerError(str(exc)) from None
            ok, message = state.call(script)
            if not ok:
                raise HandlerError(str(message).split("\nstack traceback:", 1)[0])
            self._local.state, self._local.runner = state, runner
            with self._lock:
                self.states += 1
        return runner

    def run(self, run: Run, handler: str) -> int:
        runner = self._runner()
        rows = np.ascontiguousarray(run.rows, dtype=np.int32)
        index = np.ascontiguousarray(run.index, dtype=np.int32)
        try:
            return int(runner(run.kind.name, handler, rows.ctypes.data, len(rows), index.ctypes.data,
                              run.payload.ctypes.data, run.out.ctypes.data, run.n, len(run.out)))  # fmt: skip
        except LuaError as exc:
            message = str(exc).split("\nstack traceback:", 1)[0]
            found = _ACCESS.search(message)
            if found and run.debug:
                raise run.breach(int(found.group(1)), handler, int(found.group(2)), found.group(3)) from None
            raise HandlerError(f"handler {handler!r} on event {run.kind.name!r}: {message}") from None


class LuaHandler:
    """Handle events with the global function ``function_name`` of ``script``; it is called with the event's
    entity slots, then its payload values: ``function on_pickup(character, item) ... end``."""

    def __init__(self, script: LuaScript, function_name: str, max_commands: int = 4) -> None:
        self.script = script
        self.name = function_name
        self.max_commands = max_commands

    def run(self, run: Run) -> int:
        return self.script.run(run, self.name)
