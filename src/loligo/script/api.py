"""The declaration bound to Python: what a ``game.py`` imports (``from loligo.script.api import World, Unit``).

Each declared module is an object here whose functions are the checked calls of the running game's engine
(``loligo.script.calls``), installed by :func:`bind` when ``loligo run`` starts the game; the signatures are
the Lua ones (a ``Vector3`` is three numbers in, a tuple of three out), so a game reads the same in both
languages. A ``Buffer`` is a 1-D float64 NumPy array (``World.buffer(n)``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from loligo.script import declaration as decl
from loligo.script.calls import checked_calls
from loligo.script.engine import Event, ScriptEngine
from loligo.script.lua_runtime import ScriptError


class ScriptModule:
    """One declared module: its functions become attributes when a game is bound."""

    def __init__(self, module: decl.Module) -> None:
        self.__doc__ = module.doc
        self._module = module
        self.unbind()

    def unbind(self) -> None:
        for f in self._module.functions:
            setattr(self, f.name, _unbound(f.qualified))

    def __repr__(self) -> str:
        return f"<loligo.script module {self._module.name}>"


def _unbound(name: str) -> Callable:
    def call(*args: object) -> None:
        raise ScriptError(f"{name}: no game is running (loligo run binds the engine)")

    return call


def _new_buffer(size: object) -> np.ndarray:
    if type(size) is not int or size < 0:
        raise ScriptError(f"World.buffer: argument 'size' expected integer >= 0, got {size!r}")
    return np.zeros(size)


MODULES = {m.name: ScriptModule(m) for m in decl.MODULES}
World = MODULES["World"]
Unit = MODULES["Unit"]
AnimationPlayer = MODULES["AnimationPlayer"]
Vector3 = MODULES["Vector3"]
Quaternion = MODULES["Quaternion"]
Profiler = MODULES["Profiler"]
Events = MODULES["Events"]
Render = MODULES["Render"]


def bind(engine: ScriptEngine) -> None:
    """Point every module's functions at ``engine``."""
    calls = checked_calls(engine)
    for f in decl.functions():
        setattr(MODULES[f.module], f.name, _new_buffer if f.native else calls[f.qualified])


def unbind() -> None:
    for module in MODULES.values():
        module.unbind()


__all__ = [
    "AnimationPlayer",
    "Event",
    "Events",
    "Profiler",
    "Quaternion",
    "Render",
    "Unit",
    "Vector3",
    "World",
    "bind",
]
