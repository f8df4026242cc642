"""Checked entry points into the engine, generated from the declaration: what both bindings call.

For each declared function one small Python function is generated (as source, so it is as cheap as a
hand-written one): it checks every argument's type, turns unit handles into slots (a stale handle is an error
naming the function and the argument), and calls the engine method with vectors spread over numbers. A wrong
call raises :class:`ScriptError` ``"Unit.set_position: argument 'position' expected Vector3 (x, y, z), got
string"``; the Lua binding puts the script's ``file:line:`` in front.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from loligo.script import declaration as decl
from loligo.script.engine import ScriptEngine
from loligo.script.handles import type_name
from loligo.script.lua_runtime import ScriptError

# The check of one spread value ``{v}``: true when the value is refused. The exact types first (what Lua
# passes, and most Python), then NumPy scalars.
_NOT_NUMBER = "(type({v}) is not float and type({v}) is not int and not _is_number({v}))"
_REFUSED = {
    decl.NUMBER.name: _NOT_NUMBER,
    decl.INTEGER.name: "(type({v}) is not int and not isinstance({v}, _np.integer))",
    decl.BOOLEAN.name: "type({v}) is not bool",
    decl.STRING.name: "type({v}) is not str",
    decl.VECTOR3.name: _NOT_NUMBER,
    decl.QUATERNION.name: _NOT_NUMBER,
}
_MISSING = object()


def spread_names(param: decl.Param) -> list[str]:
    """The names a parameter spreads over: ``position`` -> ``position_x, position_y, position_z``."""
    if param.type.width == 1:
        return [param.name]
    return [f"{param.name}_{axis}" for axis in "xyzw"[: param.type.width]]


def _expected(t: decl.Type) -> str:
    return f"{t.name} ({t.doc})" if t.width > 1 else t.name


def _is_number(value: object) -> bool:
    return isinstance(value, (np.floating, np.integer))


def _buffer_of(buffers: dict[int, np.ndarray]) -> Callable:
    """A buffer argument's array: a 1-D float64 NumPy array itself, or the one of a Lua buffer's address."""

    def buffer(value: object, function: str, param: str) -> np.ndarray:
        if type(value) is int and value in buffers:
            return buffers[value]
        if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.ndim == 1:
            return value
        _bad(function, param, "Buffer (from World.buffer)", value)

    return buffer


def _bad(function: str, param: str, expected: str, value: object) -> None:
    got = "nothing" if value is _MISSING else type_name(value)
    raise ScriptError(f"{function}: argument '{param}' expected {expected}, got {got}")


def _too_many(function: str, count: int, extra: tuple) -> None:
    raise ScriptError(f"{function}: takes {count} arguments, got {count + len(extra)}")


def _source(f: decl.Function) -> str:
    names = [n for p in f.params for n in spread_names(p)]
    lines = [f"def {f.module}_{f.name}({''.join(n + '=_MISSING, ' for n in names)}*extra):"]
    lines.append(f"    if extra: _too_many({f.qualified!r}, {len(names)}, extra)")
    call = []
    for p in f.params:
        convert = {decl.UNIT: "_slot", decl.BUFFER: "_buffer"}.get(p.type)
        if convert:
            lines.append(f"    {p.name} = {convert}({p.name}, {f.qualified!r}, {p.name!r})")
            call.append(p.name)
            continue
        for n in spread_names(p):
            if p.type is not decl.ANY_UNIT:
                test = _REFUSED[p.type.name].format(v=n)
                lines.append(f"    if {test}: _bad({f.qualified!r}, {p.name!r}, {_expected(p.type)!r}, {n})")
            call.append(n)
    if f.field is None:
        lines.append(f"    return _impl_{f.module}_{f.name}({', '.join(call)})")
        return "\n".join(lines)
    width = (f.returns or (f.params[1].type,))[0].width
    lines.append(f"    i = {call[0]} * {width}")
    cells = [f"_field{f.field}[i + {k}]" for k in range(width)]
    if f.returns:  # a read
        lines.append(f"    return {', '.join(cells)}")
    else:
        lines.append(f"    {', '.join(cells)} = {', '.join(call[1:])}")
    return "\n".join(lines)


def checked_calls(engine: ScriptEngine) -> dict[str, Callable]:
    """``{"Unit.position": function, ...}`` for every declared function but the native ones."""
    namespace: dict[str, object] = {
        "_MISSING": _MISSING,
        "_bad": _bad,
        "_too_many": _too_many,
        "_buffer": _buffer_of(engine.buffers),
        "_is_number": _is_number,
        "_np": np,
        "_slot": engine.units.slot,
    }
    sources = []
    for f in decl.functions():
        if f.impl is not None:
            namespace[f"_impl_{f.module}_{f.name}"] = getattr(engine, f.impl)
        elif f.field is not None:
            namespace[f"_field{f.field}"] = getattr(engine, f.field)
        if not f.native:
            sources.append(_source(f))
    exec(compile("\n\n".join(sources), "<loligo.script calls>", "exec"), namespace)
    return {f.qualified: namespace[f"{f.module}_{f.name}"] for f in decl.functions() if not f.native}
