"""The declaration bound to Lua: one global table per module (``World``, ``Unit``...) in a sandboxed state.

Functions are the checked calls (``loligo.script.calls``) themselves: Lua passes numbers straight through
lupa, a ``Vector3`` as three numbers and results come back as several values on the Lua stack, so no Lua or
Python object is made per call. ``Buffer`` functions get a small generated Lua wrapper: a buffer is an FFI
``double[?]`` (made by ``World.buffer(n)``, indexed from 0), handed to the engine as a NumPy view of the
same memory for the length of the call.
"""

from __future__ import annotations

import ctypes

import numpy as np

from loligo.script import declaration as decl
from loligo.script.calls import checked_calls
from loligo.script.engine import ScriptEngine
from loligo.script.lua_runtime import LuaState

_PRELUDE = r"""
local ffi, as_array, calls = ...
local buffer_t = ffi.typeof("double[?]")
local sizeof, cast, istype, tonumber, type, error = ffi.sizeof, ffi.cast, ffi.istype, tonumber, type, error
local function view(buffer, fname, pname)
  if not istype(buffer_t, buffer) then
    error(fname .. ": argument '" .. pname .. "' expected Buffer (from World.buffer), got " .. type(buffer), 3)
  end
  return as_array(tonumber(cast("uintptr_t", buffer)), sizeof(buffer) / 8)
end
local function new_buffer(fname, size)
  if type(size) ~= "number" or size < 0 or size % 1 ~= 0 then
    error(fname .. ": argument 'size' expected integer >= 0, got " .. tostring(size), 3)
  end
  return buffer_t(size)
end
"""


def _as_array(address: int, size: int) -> np.ndarray:
    return np.ctypeslib.as_array((ctypes.c_double * int(size)).from_address(address))


def _wrapper(f: decl.Function) -> str:
    """Lua source of a function with Buffer arguments or results: views in, the checked call behind."""
    if f.impl is None:  # a buffer constructor
        return f"{f.module}.{f.name} = function(size) return new_buffer({f.qualified!r}, size) end"
    names = [p.name for p in f.params]
    args = [f"view({p.name}, {f.qualified!r}, {p.name!r})" if p.type is decl.BUFFER else p.name for p in f.params]
    call = f'calls["{f.qualified}"]'
    return f"{f.module}.{f.name} = function({', '.join(names)}) return {call}({', '.join(args)}) end"


def lua_source() -> str:
    """The Lua part of the binding, generated from the declaration."""
    lines = [_PRELUDE]
    for m in decl.MODULES:
        lines.append(f"{m.name} = {{}}")
    for f in decl.functions():
        if f.impl is None or any(p.type is decl.BUFFER for p in f.params):
            lines.append(_wrapper(f))
        else:
            lines.append(f'{f.module}.{f.name} = calls["{f.qualified}"]')
    lines.append("return function(name, unit, value) return {name = name, unit = unit, value = value} end")
    return "\n".join(lines) + "\n"


def bind_lua(state: LuaState, engine: ScriptEngine) -> object:
    """Install the modules in ``state``'s globals, calling ``engine``; returns the Lua function that makes an
    event table ``(name, unit, value)`` for ``on_event``."""
    calls = state.lua.table_from(checked_calls(engine))
    return state.run_chunk(lua_source(), "binding", state.ffi, _as_array, calls)
