"""The bone hierarchy: names, parents (parents first) and the bind pose in local space."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from loligo.errors import FormatError


def _identity_rotations(n: int) -> np.ndarray:
    q = np.zeros((n, 4))
    q[:, 3] = 1.0
    return q


@dataclass(eq=False)
class Skeleton:
    """Bones stored parents first: ``parents[i] < i``, roots ``-1``.

    ``bind_rotations (B, 4)`` (x, y, z, w), ``bind_translations (B, 3)`` in metres and ``bind_scales (B, 3)``
    are the local rest transforms (identity, zero and one when the source has none).
    """

    names: list[str]
    parents: np.ndarray
    bind_rotations: np.ndarray = field(default=None)  # type: ignore[assignment]
    bind_translations: np.ndarray = field(default=None)  # type: ignore[assignment]
    bind_scales: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = len(self.names)
        self.names = [str(s) for s in self.names]
        self.parents = np.asarray(self.parents, dtype=np.int32).reshape(-1)
        if self.bind_rotations is None:
            self.bind_rotations = _identity_rotations(n)
        if self.bind_translations is None:
            self.bind_translations = np.zeros((n, 3))
        if self.bind_scales is None:
            self.bind_scales = np.ones((n, 3))
        self.bind_rotations = np.asarray(self.bind_rotations, dtype=np.float64).reshape(n, 4)
        self.bind_translations = np.asarray(self.bind_translations, dtype=np.float64).reshape(n, 3)
        self.bind_scales = np.asarray(self.bind_scales, dtype=np.float64).reshape(n, 3)
        self.validate()

    def validate(self) -> None:
        """Raise :class:`FormatError` unless parents come first and names are unique."""
        n = len(self.names)
        if self.parents.shape != (n,):
            raise FormatError(f"skeleton has {n} names but {self.parents.shape[0]} parents")
        for i, p in enumerate(self.parents):
            if p >= i or p < -1:
                raise FormatError(
                    f"bone {i} ({self.names[i]!r}) has parent {p}: parents must exist and come before their children"
                )
        if len(set(self.names)) != n:
            dup = next(s for s in self.names if self.names.count(s) > 1)
            raise FormatError(f"bone name {dup!r} appears more than once")

    @property
    def num_bones(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of the bone called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise FormatError(f"no bone called {name!r}") from None

    def children(self, bone: int) -> list[int]:
        return [i for i, p in enumerate(self.parents) if p == bone]

    def depths(self) -> np.ndarray:
        """Depth of every bone in the hierarchy (roots 0)."""
        d = np.zeros(self.num_bones, dtype=np.int32)
        for i, p in enumerate(self.parents):
            if p >= 0:
                d[i] = d[p] + 1
        return d

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Skeleton):
            return NotImplemented
        return (
            self.names == other.names
            and np.array_equal(self.parents, other.parents)
            and np.allclose(self.bind_rotations, other.bind_rotations)
            and np.allclose(self.bind_translations, other.bind_translations)
            and np.allclose(self.bind_scales, other.bind_scales)
        )
