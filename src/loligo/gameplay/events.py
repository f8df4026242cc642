"""Events: typed records (entity slots and a float payload) in one NumPy buffer per type, numbered in emission
order across all types so that a frame's events have one deterministic order."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from loligo.errors import LoligoError


class EventError(LoligoError, ValueError):
    """An event emitted with the wrong number of entities or payload values, or of an unknown type."""


@dataclass(frozen=True)
class EventType:
    """``slots`` name the entities an event concerns (``("character", "item")``), ``payload`` its float values.

    ``commutes`` names slots whose entity the handler reaches only through additive queued commands (``add``):
    such a slot does not join the event's entities into one island, which splits an island that every event of
    this type would otherwise share (the "player island")."""

    name: str
    slots: tuple[str, ...]
    payload: tuple[str, ...] = ()
    commutes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.slots:
            raise EventError(f"event type {self.name!r}: expected at least one entity slot")
        unknown = set(self.commutes) - set(self.slots)
        if unknown:
            raise EventError(f"event type {self.name!r}: commutes names {sorted(unknown)}, not among its slots")

    @cached_property
    def joining(self) -> np.ndarray:
        """For each slot, whether its entity joins the event's island."""
        return np.array([s not in self.commutes for s in self.slots], dtype=np.bool_)


class EventBuffer:
    """The events of one type emitted this frame: ``ids (n, slots)`` int64 entity ids, ``payload (n, values)``
    float64 and ``seq (n,)``, the frame-wide emission number. Grows by doubling."""

    def __init__(self, kind: EventType, capacity: int = 256) -> None:
        self.type = kind
        self.count = 0
        self.ids = np.zeros((capacity, len(kind.slots)), dtype=np.int64)
        self.payload = np.zeros((capacity, len(kind.payload)), dtype=np.float64)
        self.seq = np.zeros(capacity, dtype=np.int64)

    def _reserve(self, extra: int) -> None:
        need = self.count + extra
        if need <= len(self.seq):
            return
        size = max(need, 2 * len(self.seq))
        for name in ("ids", "payload", "seq"):
            old = getattr(self, name)
            new = np.zeros((size, *old.shape[1:]), dtype=old.dtype)
            new[: self.count] = old[: self.count]
            setattr(self, name, new)

    def append(self, ids: np.ndarray, payload: np.ndarray, first_seq: int) -> None:
        n = len(ids)
        self._reserve(n)
        self.ids[self.count : self.count + n] = ids
        self.payload[self.count : self.count + n] = payload
        self.seq[self.count : self.count + n] = np.arange(first_seq, first_seq + n)
        self.count += n

    def clear(self) -> None:
        self.count = 0


class EventQueue:
    """One :class:`EventBuffer` per registered type; ``emit`` appends one event, ``emit_many`` a batch (what a
    vectorised or Numba system produces), each event numbered by the queue's running sequence."""

    def __init__(self, types: Sequence[EventType]) -> None:
        names = [t.name for t in types]
        if len(set(names)) != len(names):
            raise EventError(f"event types named twice: {sorted({n for n in names if names.count(n) > 1})}")
        self.types = list(types)
        self.buffers = {t.name: EventBuffer(t) for t in types}
        self.next_seq = 0

    def buffer(self, name: str) -> EventBuffer:
        try:
            return self.buffers[name]
        except KeyError:
            raise EventError(f"unknown event type {name!r}: expected one of {', '.join(self.buffers)}") from None

    def emit(self, name: str, *entities: int, payload: Sequence[float] = ()) -> None:
        """Emit one event of type ``name`` concerning ``entities`` (ids, one per slot)."""
        self.emit_many(name, np.array([entities], dtype=np.int64), np.array([payload], dtype=np.float64))

    def emit_many(self, name: str, ids: np.ndarray, payload: np.ndarray | None = None) -> None:
        """Emit ``len(ids)`` events: ``ids (n, slots)`` int64, ``payload (n, values)`` (None: no values)."""
        buffer = self.buffer(name)
        kind = buffer.type
        ids = np.asarray(ids, dtype=np.int64)
        if ids.size == 0:
            ids = ids.reshape(0, len(kind.slots))
        n = len(ids)
        if payload is None:
            payload = np.zeros((n, len(kind.payload)))
        payload = np.asarray(payload, dtype=np.float64)
        if ids.ndim != 2 or ids.shape[1] != len(kind.slots) or payload.shape != (n, len(kind.payload)):
            raise EventError(
                f"event {name!r}: expected ids ({n}, {len(kind.slots)}) and payload ({n}, {len(kind.payload)}), "
                f"got {ids.shape} and {payload.shape}"
            )
        if n:
            buffer.append(ids, payload, self.next_seq)
            self.next_seq += n

    @property
    def count(self) -> int:
        return sum(b.count for b in self.buffers.values())

    def clear(self) -> None:
        for buffer in self.buffers.values():
            buffer.clear()
        self.next_seq = 0
