"""The two trees of a library: the source clips under SRC and their mirror of ``.lanim`` files under DST."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

from loligo.io import FORMATS


@dataclass(frozen=True)
class Settings:
    """What a clip is compressed with; a clip is redone when these (or its bytes) change."""

    error_m: float = 1e-4
    shell_m: float = 0.03
    profile: str = "default"
    unit: str | None = None  # the source files' unit; None: each format's own

    def key(self) -> str:
        """Canonical JSON: the catalogue compares settings by this text."""
        return json.dumps(asdict(self), sort_keys=True)


@dataclass(frozen=True)
class SourceClip:
    """A clip file found under the source root."""

    path: Path  # the file
    rel: str  # below the source root, '/' separated: the catalogue's key
    size: int

    @property
    def output_rel(self) -> str:
        # The full source name stays in the output name, so that a.bvh and a.npz side by side do not collide.
        return self.rel + ".lanim"


def find_sources(root: Path) -> list[SourceClip]:
    """Every clip file (by extension) below ``root``, sorted by relative path; hidden folders are skipped."""
    found = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        for name in files:
            if any(name.lower().endswith(ext) for ext in FORMATS) and not name.startswith("."):
                path = Path(folder) / name
                found.append(SourceClip(path, path.relative_to(root).as_posix(), path.stat().st_size))
    return sorted(found, key=lambda c: c.rel)


def sha256_of(path: Path) -> str:
    """Hex SHA-256 of a file, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(1 << 20):
            digest.update(block)
    return digest.hexdigest()
