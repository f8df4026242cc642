"""Handles: how a script names an engine object without holding it (index + generation, as Defold's ids).

A handle is one number, ``generation * 2**24 + slot``: exact in a Lua number (a double) and a Python int.
Destroying an object bumps its slot's generation, so every handle to it goes stale; a stale or made-up handle
is refused with the function's name instead of reaching another object that reuses the slot.
"""

from __future__ import annotations

from array import array

import lupa.luajit21 as lupa

from loligo.script.lua_runtime import ScriptError

SLOT_BITS = 24
SLOT_MASK = (1 << SLOT_BITS) - 1


class HandleTable:
    """Slots ``0 .. capacity - 1``; a freed slot is reused last-freed-first (the same order in every binding)."""

    def __init__(self, capacity: int) -> None:
        if not 0 < capacity <= SLOT_MASK + 1:
            raise ValueError(f"capacity must be in 1..{SLOT_MASK + 1}, got {capacity}")
        self.capacity = capacity
        # Even: free, odd: alive. A plain uint32 array: the Lua binding checks handles in it through the FFI.
        self.generations = array("I", bytes(4 * capacity))
        self._free: list[int] = []
        self.used = 0  # slots ever used: the highest slot index + 1
        self.alive = 0

    def create(self, function: str) -> tuple[int, int]:
        """A new object's ``(slot, handle)``; ``function`` names the caller for the error when full."""
        if self._free:
            slot = self._free.pop()
        elif self.used < self.capacity:
            slot, self.used = self.used, self.used + 1
        else:
            raise ScriptError(f"{function}: all {self.capacity} slots are in use")
        self.generations[slot] += 1
        self.alive += 1
        return slot, self.handle(slot)

    def handle(self, slot: int) -> int:
        """The handle of the object now in ``slot``."""
        return (self.generations[slot] << SLOT_BITS) | slot

    def destroy(self, slot: int) -> None:
        self.generations[slot] += 1
        self._free.append(slot)
        self.alive -= 1

    def slot(self, handle: object, function: str, param: str) -> int:
        """The slot a live handle names, else :class:`ScriptError` naming ``function`` and ``param``."""
        if type(handle) is not int:
            raise ScriptError(f"{function}: argument '{param}' expected Unit, got {type_name(handle)}")
        slot = handle & SLOT_MASK
        if slot >= self.used or handle >> SLOT_BITS != self.generations[slot] or not handle >> SLOT_BITS & 1:
            raise ScriptError(f"{function}: argument '{param}' is a stale unit handle (the unit was destroyed)")
        return slot

    def is_alive(self, handle: object) -> bool:
        if type(handle) is not int or handle < 0:
            return False
        slot = handle & SLOT_MASK
        return slot < self.used and handle >> SLOT_BITS == self.generations[slot] and bool(handle >> SLOT_BITS & 1)


def type_name(value: object) -> str:
    """The script-side name of a value's type, for error messages."""
    if value is None:
        return "nil"
    lua_type = lupa.lua_type(value)  # a Lua table, function...: its Lua name
    if lua_type is not None:
        return lua_type
    return {bool: "boolean", int: "number", float: "number", str: "string"}.get(type(value), type(value).__name__)
