"""The 64-bit sort key of a render command, its layout as data, and the depth encoding.

A key is one ``uint64``; sorting the keys puts the commands in drawing order. The layout is a list of named
fields, most significant first, so a game can define its own (more layers, fewer material bits). The default:

    bits 63..56  viewport     8  a pass / viewport: everything of viewport 0 is drawn before viewport 1
    bits 55..48  layer        8  index into the layout's layer names (e.g. opaque before translucent)
    bit  47      translucent  1  opaque (0) before translucent (1) within a layer
    bits 46..23  depth       24  opaque: near to far (front to back); translucent: far to near (back to front)
    bits 22..0   material    23  shader/material id: equal depths draw with the same state together

A state command (camera, viewport, clear) keys with ``depth`` and ``material`` zero at the lowest layer of
its viewport, so it comes before the draws of its viewport; ties keep their submission order (the merge is
stable).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

DEPTH_BITS = 24


@dataclass(frozen=True)
class SortKeyLayout:
    """Named bit fields of a 64-bit key, most significant first (``(name, bits)`` pairs summing to at most 64),
    and the names of the layers (the ``layer`` field's values, in drawing order)."""

    fields: tuple[tuple[str, int], ...] = (
        ("viewport", 8),
        ("layer", 8),
        ("translucent", 1),
        ("depth", DEPTH_BITS),
        ("material", 23),
    )
    layers: tuple[str, ...] = ("background", "opaque", "translucent", "overlay")
    _shifts: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        total = sum(bits for _, bits in self.fields)
        names = [name for name, _ in self.fields]
        if total > 64 or any(bits < 1 for _, bits in self.fields) or len(set(names)) != len(names):
            raise ValueError(
                f"sort key fields must be distinct names of at least 1 bit, 64 in total at most: {self.fields}"
            )
        if "layer" in names and len(self.layers) > 1 << self.bits("layer"):
            raise ValueError(f"{len(self.layers)} layers do not fit the {self.bits('layer')}-bit layer field")
        shifts, shift = {}, 64
        for name, bits in self.fields:
            shift -= bits
            shifts[name] = shift
        object.__setattr__(self, "_shifts", shifts)

    def bits(self, name: str) -> int:
        return dict(self.fields)[name]

    def shift(self, name: str) -> int:
        """Where field ``name`` starts: its lowest bit."""
        return self._shifts[name]

    def layer(self, name: str) -> int:
        """The layer field's value of the layer ``name``."""
        return self.layers.index(name)

    def pack(self, **values: np.ndarray | int) -> np.ndarray:
        """Keys ``uint64`` of field values (arrays broadcast together; a missing field is 0). A value that does
        not fit its field raises ``ValueError``."""
        unknown = set(values) - set(self._shifts)
        if unknown:
            raise ValueError(f"no sort key field {sorted(unknown)}: the fields are {[n for n, _ in self.fields]}")
        arrays = {name: np.asarray(v, dtype=np.uint64) for name, v in values.items()}
        shape = np.broadcast_shapes(*(a.shape for a in arrays.values())) if arrays else ()
        key = np.zeros(shape, dtype=np.uint64)
        for name, a in arrays.items():
            bits = self.bits(name)
            if a.size and int(a.max()) >> bits:
                raise ValueError(f"sort key field {name!r} holds {bits} bits: {int(a.max())} does not fit")
            key |= a << np.uint64(self._shifts[name])
        return key

    def unpack(self, keys: np.ndarray) -> dict[str, np.ndarray]:
        """Each field's values (``uint64``) of ``keys``."""
        keys = np.asarray(keys, dtype=np.uint64)
        return {
            name: (keys >> np.uint64(self._shifts[name])) & np.uint64((1 << bits) - 1) for name, bits in self.fields
        }


DEFAULT_LAYOUT = SortKeyLayout()


def encode_depth(
    distance: np.ndarray, near: float, far: float, translucent: np.ndarray | bool, bits: int = DEPTH_BITS
) -> np.ndarray:
    """The depth field of view distances (metres along the view direction, clamped to ``near .. far``):
    increasing with distance for opaque commands (front to back), decreasing for translucent ones (back to
    front). Quantized linearly to ``bits`` bits."""
    top = (1 << bits) - 1
    t = (np.clip(np.asarray(distance, dtype=np.float64), near, far) - near) / (far - near)
    q = np.minimum((t * top + 0.5).astype(np.uint64), np.uint64(top))
    return np.where(np.asarray(translucent, dtype=bool), np.uint64(top) - q, q)
