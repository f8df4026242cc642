"""Per-file units for a folder of mixed files: a small text file of ``GLOB UNIT`` rules (``--unit-map``).

::

    # CMU captures and the rest of the BVH files
    cmu/*.bvh     0.056444
    *.bvh         cm
    *.acl.sjson   cm

A rule's glob matches a file's path relative to the map's folder (``/`` separated) or its name alone; the first
rule that matches gives the unit (a name or metres per file unit, as ``--unit``). Blank lines and ``#``
comments are skipped.
"""

from __future__ import annotations

import fnmatch
import os
from dataclasses import dataclass
from pathlib import Path

from loligo.errors import FormatError
from loligo.io.units import parse_unit


@dataclass(frozen=True)
class UnitMap:
    """Rules ``(glob, unit text, metres per unit)`` and the folder their globs are relative to."""

    folder: Path
    rules: tuple[tuple[str, str, float], ...]

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> UnitMap:
        """Read a unit map; a :class:`FormatError` naming the line of a rule that is not ``GLOB UNIT``."""
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise FormatError(f"cannot read the unit map: {getattr(exc, 'strerror', None) or exc}", str(path)) from None
        rules = []
        for n, line in enumerate(text.splitlines(), 1):
            words = line.split("#", 1)[0].split()
            if not words:
                continue
            if len(words) != 2:
                raise FormatError("expected GLOB UNIT (e.g. '*.bvh cm')", str(path), f"line {n}")
            try:
                rules.append((words[0], words[1], parse_unit(words[1])))
            except FormatError as exc:
                raise FormatError(exc.msg, str(path), f"line {n}") from None
        return cls(Path(path).resolve().parent, tuple(rules))

    def unit_for(self, path: str | os.PathLike[str]) -> float | None:
        """Metres per file unit of the first rule matching ``path``; None if none does."""
        p = Path(path).resolve()
        try:
            relative = p.relative_to(self.folder).as_posix()
        except ValueError:
            relative = None
        for glob, _text, metres in self.rules:
            if (relative is not None and fnmatch.fnmatchcase(relative, glob)) or fnmatch.fnmatchcase(p.name, glob):
                return metres
        return None
