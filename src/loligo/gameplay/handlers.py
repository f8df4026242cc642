"""Event handlers in Numba (``nogil`` kernels over a run of events: parallel), Python (convenient; the GIL
serialises them) and Lua (``loligo.gameplay.lua``: one LuaJIT state per worker thread, parallel).

A handler may touch the entities of its event, except those in commuting slots and global entities, which
it may only read (global ones) and change through queued commands. In debug mode a breach is an
:class:`AccessError` naming the event type, the handler and the entity.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from loligo.errors import LoligoError
from loligo.gameplay import commands
from loligo.gameplay.entities import Entities, describe
from loligo.gameplay.events import EventType


class AccessError(LoligoError, RuntimeError):
    """A handler touched an entity outside its event (debug mode)."""


class HandlerError(LoligoError, RuntimeError):
    """A handler broke a rule the dispatcher can always check (too many commands, an unknown component)."""


@dataclass
class Run:
    """Consecutive events of one type in a job: ``rows`` of the type's buffer, in order. ``index`` is the
    buffer's entity slots ``(events, slots)`` int32, ``payload`` its values; commands go to ``out`` from row
    ``n`` on, with column 0 the event's position in ``rows``."""

    kind: EventType
    rows: np.ndarray
    index: np.ndarray
    payload: np.ndarray
    out: np.ndarray
    n: int
    entities: Entities
    debug: bool

    def allowed(self, k: int) -> set[int]:
        """The entity slots event ``k`` may change directly: its joining slots' non-global entities."""
        row = self.index[self.rows[k]]
        joining = self.kind.joining
        return {int(e) for s, e in enumerate(row) if joining[s] and not self.entities.is_global[e]}

    def breach(self, k: int, handler: str, entity: int, what: str) -> AccessError:
        row = self.index[self.rows[k]]
        names = ", ".join(
            f"{slot}={describe(self.entities.id_of(e))}" for slot, e in zip(self.kind.slots, row, strict=True)
        )
        return AccessError(
            f"event {self.kind.name!r} ({names}), handler {handler!r}: {what} entity "
            f"{describe(self.entities.id_of(entity))}, which the event may not touch directly "
            "(not one of its entities, global, or in a commuting slot: use a queued command)"
        )


class Handler(Protocol):
    name: str
    max_commands: int

    def run(self, run: Run) -> int:
        """Handle every event of ``run``; returns the command count."""
        ...


class NumbaHandler:
    """``kernel(rows, index, payload, out, n, *arrays) -> n``: a Numba ``@njit(nogil=True)`` function that
    handles events ``rows[0 .. len(rows) - 1]`` (entity slots ``index[rows[k], slot]``, values
    ``payload[rows[k]]``) and returns the command count after pushing commands with ``loligo.gameplay.commands``
    (``n = commands.add(out, n, k, ...)``). ``arrays`` are the named components in order (``"is_global"``
    gives the global flags). Debug mode runs it one event at a time and reports a changed row outside the event."""

    def __init__(self, kernel: Callable[..., int], components: Sequence[str], max_commands: int = 4) -> None:
        self.kernel = kernel
        self.name = getattr(kernel, "__name__", repr(kernel))
        self.components = tuple(components)
        self.max_commands = max_commands

    def run(self, run: Run) -> int:
        arrays = [run.entities.is_global if c == "is_global" else run.entities.components[c] for c in self.components]
        if not run.debug:
            return self.kernel(run.rows, run.index, run.payload, run.out, run.n, *arrays)
        n = run.n
        for k in range(len(run.rows)):
            before = [a.copy() for a in arrays]
            start = n
            n = self.kernel(run.rows[k : k + 1], run.index, run.payload, run.out, n, *arrays)
            run.out[start : min(n, len(run.out)), 0] += k
            allowed = run.allowed(k)
            for name, old, new in zip(self.components, before, arrays, strict=True):
                changed = old != new
                if changed.ndim > 1:
                    changed = changed.any(axis=1)
                for entity in np.flatnonzero(changed):
                    if int(entity) not in allowed:
                        raise run.breach(k, self.name, int(entity), f"changed {name} of")
        return n


class Access:
    """What a Python handler reaches: components by name, the queued commands, and the event's own entities
    (checked in debug mode)."""

    def __init__(self, run: Run, handler: str) -> None:
        self._run = run
        self._handler = handler
        self._components = run.entities.components
        self.k = 0
        self._allowed: set[int] | None = None

    def _check(self, entity: int, write: bool) -> None:
        if not self._run.debug:
            return
        if self._allowed is None:
            self._allowed = self._run.allowed(self.k)
        if entity in self._allowed or (not write and self._run.entities.is_global[entity]):
            return
        raise self._run.breach(self.k, self._handler, entity, "wrote" if write else "read")

    def get(self, component: str, entity: int) -> Any:
        self._check(entity, False)
        return self._components[component][entity]

    def set(self, component: str, entity: int, value: Any) -> None:
        self._check(entity, True)
        self._components[component][entity] = value

    def is_global(self, entity: int) -> bool:
        return bool(self._run.entities.is_global[entity])

    def _push(self, kind: int, entity: int, a: float, b: float, c: float) -> None:
        self._run.n = commands.push(self._run.out, self._run.n, self.k, kind, entity, a, b, c)

    def add(self, entity: int, component: str, amount: float, field: int = 0) -> None:
        self._push(commands.ADD, entity, self._run.entities.component_id(component), amount, field)

    def spawn_effect(self, x: float, y: float, kind: int = 0) -> None:
        self._push(commands.SPAWN_EFFECT, -1, x, y, kind)

    def play_sound(self, sound: int) -> None:
        self._push(commands.PLAY_SOUND, -1, sound, 0.0, 0.0)

    def destroy(self, entity: int) -> None:
        self._push(commands.DESTROY, entity, 0.0, 0.0, 0.0)


class PythonHandler:
    """``fn(access, *entities, *payload)`` per event: entity slots first, then the payload values."""

    def __init__(self, fn: Callable[..., None], max_commands: int = 4) -> None:
        self.fn = fn
        self.name = getattr(fn, "__name__", repr(fn))
        self.max_commands = max_commands

    def run(self, run: Run) -> int:
        access = Access(run, self.name)
        for k, row in enumerate(run.rows):
            access.k = k
            access._allowed = None
            self.fn(access, *run.index[row].tolist(), *run.payload[row].tolist())
        return run.n
