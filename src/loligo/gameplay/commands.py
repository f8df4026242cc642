"""Queued global commands: what a handler does to the world outside its event (an effect, a sound, points for
the score board, an additive change to a global or commuting entity, destroying an entity).

A handler appends rows to its job's buffer; after every island has run, the rows of all jobs are applied in
the order (island rank, event, push order), so the frame's result never depends on which worker ran what.
A row is ``(event, kind, entity, a, b, c)`` float64:

- ``ADD``: ``components[a][entity, c] += b`` (``c`` is the field, 0 for a one-value component)
- ``SPAWN_EFFECT``: an effect of kind ``c`` at ``(a, b)`` metres
- ``PLAY_SOUND``: sound ``a``
- ``DESTROY``: destroy ``entity`` (already destroyed: nothing)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from loligo.gameplay.entities import Entities

ADD, SPAWN_EFFECT, PLAY_SOUND, DESTROY = 0, 1, 2, 3
KINDS = ("add", "spawn_effect", "play_sound", "destroy")
WIDTH = 6


@njit(nogil=True, cache=True)
def push(out: np.ndarray, n: int, k: int, kind: int, entity: int, a: float, b: float, c: float) -> int:
    """Append one command for the run's event ``k``; returns the new count (past the buffer's end the count
    still grows, and the dispatcher reports the handler that pushed too many)."""
    if n < out.shape[0]:
        out[n, 0] = k
        out[n, 1] = kind
        out[n, 2] = entity
        out[n, 3] = a
        out[n, 4] = b
        out[n, 5] = c
    return n + 1


@njit(nogil=True, cache=True)
def add(out: np.ndarray, n: int, k: int, entity: int, component: int, amount: float, field: int = 0) -> int:
    """Queue ``components[component][entity, field] += amount`` (``component``: ``Entities.component_id``)."""
    return push(out, n, k, ADD, entity, component, amount, field)


@njit(nogil=True, cache=True)
def spawn_effect(out: np.ndarray, n: int, k: int, x: float, y: float, kind: int) -> int:
    return push(out, n, k, SPAWN_EFFECT, -1, x, y, kind)


@njit(nogil=True, cache=True)
def play_sound(out: np.ndarray, n: int, k: int, sound: int) -> int:
    return push(out, n, k, PLAY_SOUND, -1, sound, 0.0, 0.0)


@njit(nogil=True, cache=True)
def destroy(out: np.ndarray, n: int, k: int, entity: int) -> int:
    return push(out, n, k, DESTROY, entity, 0.0, 0.0, 0.0)


@dataclass
class GlobalLog:
    """What the queued commands produced so far: effects ``(x, y, kind)`` and sounds, in application order."""

    effects: list[np.ndarray] = field(default_factory=list)
    sounds: list[np.ndarray] = field(default_factory=list)

    def all_effects(self) -> np.ndarray:
        return np.concatenate(self.effects) if self.effects else np.zeros((0, 3))

    def all_sounds(self) -> np.ndarray:
        return np.concatenate(self.sounds) if self.sounds else np.zeros(0)


def apply(rows: np.ndarray, rank: np.ndarray, entities: Entities, log: GlobalLog) -> None:
    """Apply ``rows`` (column 0 already the frame's event number) in the order (island ``rank`` of the event,
    event, position in ``rows``)."""
    if not len(rows):
        return
    event = rows[:, 0].astype(np.int64)
    rows = rows[np.lexsort((np.arange(len(rows)), event, rank[event]))]
    kind = rows[:, 1].astype(np.int64)
    adds = rows[kind == ADD]
    names = list(entities.components)
    for component in np.unique(adds[:, 3]).astype(np.int64):
        mine = adds[adds[:, 3] == component]
        target = entities.components[names[component]]
        index = mine[:, 2].astype(np.int64)
        if target.ndim == 1:
            np.add.at(target, index, mine[:, 4])  # unbuffered, in row order: repeated entities add up in order
        else:
            np.add.at(target, (index, mine[:, 5].astype(np.int64)), mine[:, 4])
    log.effects.append(rows[kind == SPAWN_EFFECT][:, 3:6].copy())
    log.sounds.append(rows[kind == PLAY_SOUND][:, 3].copy())
    for index in rows[kind == DESTROY][:, 2].astype(np.int64):
        if entities.alive[index]:
            entities.destroy(entities.id_of(index))
