"""Entities with generational ids and their components as NumPy arrays (one row per entity slot).

An id is ``generation << 32 | index``: destroying an entity bumps its slot's generation, so an id kept from
before (in an event emitted earlier, in a script) is recognised as stale instead of reaching the slot's next
occupant, as Defold's and BitSquid's handles do.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from loligo.errors import LoligoError

INDEX_BITS = 32
INDEX_MASK = (1 << INDEX_BITS) - 1


class EntityError(LoligoError, ValueError):
    """A stale or unknown entity id, a full table, or an unknown component."""


def index_of(ids: np.ndarray | int) -> np.ndarray | int:
    """The slot index of each id (no validity check)."""
    return ids & INDEX_MASK


class Entities:
    """A fixed-capacity table of entities. ``components`` maps a component name to its field names: ``()`` is
    one float64 per entity (``health``), ``("x", "y")`` a row of two (``position``). Every component is a
    float64 array ``(capacity,)`` or ``(capacity, fields)`` in :attr:`components`, zero for a new entity.

    An entity made with ``is_global=True`` (effects, sound, the score board, a player made global) never joins
    an island: handlers may read it and change it only through queued commands."""

    def __init__(self, capacity: int, components: Mapping[str, Sequence[str]]) -> None:
        if capacity < 1 or capacity > INDEX_MASK:
            raise EntityError(f"entity capacity {capacity}: expected 1 to {INDEX_MASK}")
        self.capacity = capacity
        self.fields = {name: tuple(fields) for name, fields in components.items()}
        self.components = {
            name: np.zeros((capacity, len(f)) if f else capacity, dtype=np.float64) for name, f in self.fields.items()
        }
        self.generation = np.ones(capacity, dtype=np.int64)
        self.alive = np.zeros(capacity, dtype=np.bool_)
        self.is_global = np.zeros(capacity, dtype=np.bool_)
        self._free = list(range(capacity - 1, -1, -1))  # pop() hands out the lowest index first

    def component_id(self, name: str) -> int:
        """The number that names component ``name`` in commands (its position in the schema)."""
        try:
            return list(self.fields).index(name)
        except ValueError:
            raise EntityError(f"unknown component {name!r}: expected one of {', '.join(self.fields)}") from None

    @property
    def count(self) -> int:
        return int(self.alive.sum())

    def create(self, is_global: bool = False, **values: float | Sequence[float]) -> int:
        """A new entity's id; keyword arguments set its components (``position=(1.0, 2.0)``)."""
        if not self._free:
            raise EntityError(f"entity table full: all {self.capacity} slots are in use")
        index = self._free.pop()
        self.alive[index] = True
        self.is_global[index] = is_global
        for array in self.components.values():
            array[index] = 0.0
        for name, value in values.items():
            if name not in self.components:
                self.component_id(name)  # raises the one-line error
            self.components[name][index] = value
        return int(self.generation[index]) << INDEX_BITS | index

    def create_many(self, count: int, is_global: bool = False) -> np.ndarray:
        """``count`` new entities' ids (int64), in increasing slot order; their components are zero."""
        return np.array([self.create(is_global) for _ in range(count)], dtype=np.int64).reshape(count)

    def destroy(self, entity: int) -> None:
        """Free the entity's slot; its id (and every copy of it) becomes stale."""
        index = self.index(entity)
        self.alive[index] = False
        self.generation[index] += 1
        self._free.append(index)

    def valid(self, ids: np.ndarray) -> np.ndarray:
        """True for each id that names a live entity of the current generation."""
        ids = np.asarray(ids, dtype=np.int64)
        index = ids & INDEX_MASK
        inside = (ids >= 0) & (index < self.capacity)
        safe = np.where(inside, index, 0)
        return inside & self.alive[safe] & (self.generation[safe] == ids >> INDEX_BITS)

    def index(self, entity: int) -> int:
        """The slot of a live entity; a stale or unknown id is an :class:`EntityError`."""
        if not self.valid(np.array([entity]))[0]:
            raise EntityError(f"entity {describe(entity)} is not alive (destroyed, or never made)")
        return int(entity) & INDEX_MASK

    def id_of(self, index: int) -> int:
        """The current id of slot ``index``."""
        return int(self.generation[index]) << INDEX_BITS | int(index)

    def ids_of(self, index: np.ndarray) -> np.ndarray:
        """The current ids of slots ``index`` (any shape)."""
        index = np.asarray(index, dtype=np.int64)
        return self.generation[index] << INDEX_BITS | index

    def snapshot(self) -> dict[str, np.ndarray]:
        """Copies of every component and of the live/global flags (what tests compare between runs)."""
        state = {name: array.copy() for name, array in self.components.items()}
        state["alive"] = self.alive.copy()
        state["generation"] = self.generation.copy()
        return state


def describe(entity: int) -> str:
    """``#index.generation``: how messages name an entity."""
    return f"#{int(entity) & INDEX_MASK}.{int(entity) >> INDEX_BITS}"
