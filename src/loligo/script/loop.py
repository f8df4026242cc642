"""The game loop of ``loligo run``: a script's callbacks around the engine's frame.

Each frame: the events queued during the last frame go to ``on_event`` one by one, then ``update(dt)``, then
the engine advances (animation, scene graph), then the Lua collector's step, a hot reload if the file
changed, and the profiler's frame end. ``init()`` runs before the first frame, ``shutdown()`` after the last.
An error in a callback is reported once per frame it happens in (the first one, with how many followed) and
the game goes on; with ``strict`` it stops the game as a :class:`ScriptError`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from time import perf_counter

import numpy as np

from loligo.anim.runtime import CompressedClip
from loligo.errors import LoligoError
from loligo.script.engine import ScriptEngine
from loligo.script.lua_game import Log, LuaGame
from loligo.script.lua_runtime import ScriptError
from loligo.script.python_game import PythonGame

Reporter = Callable[[int, str], None]


class StrictStop(ScriptError):
    """A script error ended a ``strict`` game; the message is the error and its traceback."""


@dataclass
class FrameTimes:
    """Milliseconds per frame: the script's callbacks, the engine's systems, the Lua collector, the whole."""

    script: list[float] = field(default_factory=list)
    engine: list[float] = field(default_factory=list)
    gc: list[float] = field(default_factory=list)
    frame: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, float | None]:
        out: dict[str, float | None] = {"frames": len(self.frame)}
        for name in ("script", "engine", "gc", "frame"):
            values = np.array(getattr(self, name))
            out[f"{name}_ms_median"] = float(np.median(values)) if values.size else None
            out[f"{name}_ms_p99"] = float(np.percentile(values, 99)) if values.size else None
        return out


def open_game(path: Path, engine: ScriptEngine, gc_step_kb: int = 0, log: Log = print) -> LuaGame | PythonGame:
    """The game of a ``.lua`` or ``.py`` file, loaded and bound to ``engine``."""
    path = Path(path)
    if not path.is_file():
        raise LoligoError(f"{path}: no such game script")
    if path.suffix == ".lua":
        return LuaGame(path, engine, gc_step_kb, log)
    if path.suffix == ".py":
        return PythonGame(path, engine, log)
    raise LoligoError(f"{path}: expected a game script ending in .lua or .py")


class GameLoop:
    """Runs the game ``path`` on ``clips`` one frame at a time (:meth:`step`), or :meth:`run` for ``frames``."""

    def __init__(
        self,
        path: Path,
        clips: list[CompressedClip],
        clip_names: list[str] | None = None,
        dt: float = 1 / 60,
        strict: bool = False,
        gc_step_kb: int = 0,
        threads: int | None = 1,
        seed: int = 0,
        settings: dict[str, float] | None = None,
        render: tuple[str, tuple[int, int]] | None = None,
        report: Reporter | None = None,
        log: Log = print,
    ) -> None:
        self.dt, self.strict = dt, strict
        self.report = report or (lambda frame, message: None)
        self.engine = ScriptEngine(clips, clip_names, threads=threads, seed=seed, settings=settings, render=render)
        self.times = FrameTimes()
        self.errors = 0  # frames with an error
        try:
            self.game = open_game(path, self.engine, gc_step_kb, log)
            self._report(0, [self._callback("init")])
        except BaseException:
            self.close()
            raise

    def _callback(self, name: str, *args: object) -> str | None:
        message = self.game.call(name, *args)
        if message and self.strict:
            raise StrictStop(f"{name}: {message}")
        return message

    def step(self) -> None:
        """One frame."""
        engine = self.engine
        frame = engine.frames  # what World.frame() reads during this frame
        t0 = perf_counter()
        errors = []
        with engine.recorder.scope("Script::update"):
            for event in engine.take_events():
                errors.append(self._callback("on_event", self.game.event(event)))
            errors.append(self._callback("update", self.dt))
        t1 = perf_counter()
        engine.advance(self.dt)
        t2 = perf_counter()
        self.game.collect_garbage()
        t3 = perf_counter()
        reload_error = self.game.reload_if_changed()
        if reload_error and self.strict:
            raise StrictStop(reload_error)
        errors.append(reload_error)
        engine.end_frame()
        self._report(frame, errors)
        self.times.script.append((t1 - t0) * 1e3)
        self.times.engine.append((t2 - t1) * 1e3)
        self.times.gc.append((t3 - t2) * 1e3)
        self.times.frame.append((perf_counter() - t0) * 1e3)

    def _report(self, frame: int, errors: list[str | None]) -> None:
        errors = [e for e in errors if e]
        if errors:
            self.errors += 1
            more = f"\n({len(errors) - 1} more errors in this frame)" if len(errors) > 1 else ""
            self.report(frame, errors[0] + more)

    def run(
        self, frames: int, stop: Callable[[], bool] | None = None, on_frame: Callable[[], None] | None = None
    ) -> None:
        """``frames`` frames (0: until ``stop()`` is true), calling ``on_frame()`` after each; then ``shutdown()``."""
        try:
            n = 0
            while (frames == 0 or n < frames) and not (stop and stop()):
                self.step()
                n += 1
                if on_frame:
                    on_frame()
        finally:
            message = self.game.call("shutdown")
            if message:
                self.report(self.engine.frames, message)

    def close(self) -> None:
        game = getattr(self, "game", None)
        if isinstance(game, PythonGame):
            game.close()
        self.engine.close()

    def __enter__(self) -> GameLoop:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
