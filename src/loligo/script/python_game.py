"""A game written in Python: the same callbacks as in Lua, the engine through ``loligo.script.api``.

Python cannot be sandboxed: a ``.py`` game is trusted code, run as a module of its own. Errors read as in
Lua: ``game.py:42: NameError: name 'x' is not defined`` and the traceback of the game's own frames.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from pathlib import Path

from loligo.script import api
from loligo.script.engine import Event, ScriptEngine
from loligo.script.lua_runtime import ScriptError


class PythonGame:
    """The Python script ``path`` bound to ``engine`` (one at a time: ``loligo.script.api`` is one module);
    ``print`` in the script goes to ``log``."""

    gc_step_kb = 0

    def __init__(self, path: Path, engine: ScriptEngine, log: Callable[[str], None] = print) -> None:
        self.path = Path(path)
        api.bind(engine)
        try:
            source = self.path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ScriptError(f"{self.path}: cannot read the game script: {exc}") from None
        self.env: dict[str, object] = {
            "__name__": "game",
            "__file__": str(self.path),
            "print": lambda *args, sep=" ", **_: log(sep.join(map(str, args))),  # to the loop's log, as in Lua
        }
        try:
            code = compile(source, self.path.name, "exec")
        except SyntaxError as exc:
            raise ScriptError(f"{self.path.name}:{exc.lineno}: {exc.msg}") from None
        message = self._guarded(exec, code, self.env)
        if message:
            raise ScriptError(message)

    def _guarded(self, func: object, *args: object) -> str | None:
        try:
            func(*args)
        except Exception as exc:  # the game's error, reported like Lua's: place, message, the game's frames
            frames = [f for f in traceback.extract_tb(exc.__traceback__) if f.filename == self.path.name]
            where = f"{self.path.name}:{frames[-1].lineno}: " if frames else ""
            kind = "" if isinstance(exc, ScriptError) else f"{type(exc).__name__}: "
            lines = "".join(traceback.format_list(frames))
            return f"{where}{kind}{exc}\ntraceback:\n{lines}".rstrip()
        return None

    def call(self, name: str, *args: object) -> str | None:
        func = self.env.get(name)
        if func is None:
            return None
        return self._guarded(func, *args)

    def event(self, event: Event) -> Event:
        return event

    def reload_if_changed(self) -> None:
        return None

    def collect_garbage(self) -> None:
        return None

    def close(self) -> None:
        api.unbind()
