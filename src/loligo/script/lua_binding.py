"""The declaration bound to Lua: one global table per module (``World``, ``Unit``...) in a sandboxed state.

Functions are the checked calls (``loligo.script.calls``) themselves: Lua passes numbers straight through
lupa, a ``Vector3`` as three numbers and results come back as several values on the Lua stack, so no Lua or
Python object is made per call. Field functions (``Unit.position``...) never leave LuaJIT: generated Lua reads
and writes the engine's arrays through FFI pointers, checking the handle against the generations array. ``Buffer`` functions get a small generated Lua wrapper: a buffer is an FFI
``double*`` into memory the engine allocated (a NumPy array, released when Lua collects the pointer), indexed
from 0 up to its size - 1 (the FFI does not check the bounds); a bulk call hands the engine its address.
"""

from __future__ import annotations

from array import array

from loligo.script import declaration as decl
from loligo.script.calls import checked_calls, spread_names
from loligo.script.engine import ScriptEngine
from loligo.script.lua_runtime import LuaState

_PRELUDE = r"""
local ffi, calls, new_memory, release_memory, generations, capacity, fields = ...
local double_p = ffi.typeof("double*")
local cast, istype, gc, tonumber, type, error = ffi.cast, ffi.istype, ffi.gc, tonumber, type, error
local gens = cast("uint32_t*", generations)
-- The slot of a live handle (as loligo.script.handles checks it, here without leaving LuaJIT).
local function slot(h, fname, pname)
  if type(h) ~= "number" then error(fname .. ": argument '" .. pname .. "' expected Unit, got " .. type(h), 3) end
  local s = h % 16777216
  if h < 0 or s % 1 ~= 0 or s >= capacity or gens[s] ~= (h - s) / 16777216 or gens[s] % 2 == 0 then
    error(fname .. ": argument '" .. pname .. "' is a stale unit handle (the unit was destroyed)", 3)
  end
  return s
end
local function number(v, fname, pname, expected)
  if type(v) ~= "number" then
    error(fname .. ": argument '" .. pname .. "' expected " .. expected .. ", got " .. (v == nil and "nothing" or type(v)), 3)
  end
end
-- A buffer's address for the engine (which checks that it is one of its buffers).
local function address(buffer, fname, pname)
  if not istype(double_p, buffer) then
    error(fname .. ": argument '" .. pname .. "' expected Buffer (from World.buffer), got " .. type(buffer), 3)
  end
  return tonumber(cast("uintptr_t", buffer))
end
local function new_buffer(fname, size)
  if type(size) ~= "number" or size < 0 or size % 1 ~= 0 then
    error(fname .. ": argument 'size' expected integer >= 0, got " .. tostring(size), 3)
  end
  local at = new_memory(size)
  return gc(cast(double_p, at), function() release_memory(at) end)
end
"""


def _wrapper(f: decl.Function) -> str:
    """Lua source of a function with Buffer arguments or results: addresses in, the checked call behind."""
    if f.native:  # a buffer constructor
        return f"{f.module}.{f.name} = function(size) return new_buffer({f.qualified!r}, size) end"
    names = [p.name for p in f.params]
    args = [f"address({p.name}, {f.qualified!r}, {p.name!r})" if p.type is decl.BUFFER else p.name for p in f.params]
    call = f'calls["{f.qualified}"]'
    return f"{f.module}.{f.name} = function({', '.join(names)}) return {call}({', '.join(args)}) end"


def _field(f: decl.Function) -> str:
    """Lua source of a field read or write: the unit's numbers in the engine's array, through the FFI."""
    width = (f.returns or (f.params[1].type,))[0].width
    cells = [f"{f.field}[i + {k}]" for k in range(width)]
    head = [f"local {f.field} = cast(double_p, fields[{f.field!r}])"]
    unit = f.params[0].name
    body = f"local i = slot({unit}, {f.qualified!r}, {unit!r}) * {width}"
    if f.returns:
        return "\n".join(head + [f"{f.qualified} = function({unit}) {body}; return {', '.join(cells)} end"])
    value = f.params[1]
    names = spread_names(value)
    expected = f"{value.type.name} ({value.type.doc})" if value.type.width > 1 else value.type.name
    checks = "; ".join(f"number({n}, {f.qualified!r}, {value.name!r}, {expected!r})" for n in names)
    assign = f"{', '.join(cells)} = {', '.join(names)}"
    return "\n".join(head + [f"{f.qualified} = function({unit}, {', '.join(names)}) {checks}; {body}; {assign} end"])


def lua_source() -> str:
    """The Lua part of the binding, generated from the declaration."""
    lines = [_PRELUDE]
    for m in decl.MODULES:
        lines.append(f"{m.name} = {{}}")
    for f in decl.functions():
        if f.field is not None:
            lines.append(_field(f))
        elif f.native or any(p.type is decl.BUFFER for p in f.params):
            lines.append(_wrapper(f))
        else:
            lines.append(f'{f.module}.{f.name} = calls["{f.qualified}"]')
    lines.append("return function(name, unit, value) return {name = name, unit = unit, value = value} end")
    return "\n".join(lines) + "\n"


def bind_lua(state: LuaState, engine: ScriptEngine) -> object:
    """Install the modules in ``state``'s globals, calling ``engine``; returns the Lua function that makes an
    event table ``(name, unit, value)`` for ``on_event``."""
    calls = state.lua.table_from(checked_calls(engine))
    fields = {f.field: _address(getattr(engine, f.field)) for f in decl.functions() if f.field}
    units = engine.units
    return state.run_chunk(
        lua_source(), "binding", state.ffi, calls, engine.new_lua_buffer, engine.release_lua_buffer,
        _address(units.generations), units.capacity, state.lua.table_from(fields),
    )  # fmt: skip


def _address(data: array) -> int:
    """Where an ``array``'s numbers are (it never grows, so the address holds for the engine's life)."""
    return data.buffer_info()[0]
