"""Importers and exporters: BVH, glTF 2.0 (.gltf/.glb), ACL (.acl.sjson) and NumPy (.npz).

``load_clips(path)`` and ``save_clip(clip, path)`` pick the format from the file name; ``load_clips`` also
decodes a compressed ``.lanim``. Every reader takes ``unit``, the metres per file unit (a name like ``"cm"`` or a
number), and rejects malformed input with a :class:`loligo.errors.FormatError` naming the file and the place.
"""

from __future__ import annotations

import os
from pathlib import Path

from loligo.anim.clip import Clip
from loligo.errors import FormatError
from loligo.io.units import parse_unit

FORMATS = {".bvh": "bvh", ".gltf": "gltf", ".glb": "gltf", ".acl.sjson": "acl", ".npz": "npz"}

# File units when the caller gives none: ACL clips are centimetres by convention, glTF and npz are metres.
# BVH has no unit field; centimetres is the most common choice among the shared files.
DEFAULT_UNITS = {"bvh": 0.01, "gltf": 1.0, "acl": 0.01, "npz": 1.0, "lanim": 1.0}
WRITABLE = {".bvh": "bvh", ".acl.sjson": "acl", ".npz": "npz"}
LANIM = ".lanim"


def format_of(path: str | os.PathLike[str]) -> str:
    """The format name (``bvh gltf acl npz``) of a file, from its name."""
    name = Path(path).name.lower()
    for ext, fmt in (*FORMATS.items(), (LANIM, "lanim")):
        if name.endswith(ext):
            return fmt
    raise FormatError(f"unknown file type: expected one of {', '.join((*FORMATS, LANIM))}", source=str(path))


def unit_of(path: str | os.PathLike[str], unit: str | float | None = None) -> float:
    """Metres per file unit for ``path``: ``unit`` (a name or a number) or, if None, its format's default
    (a ``.lanim`` is always metres)."""
    fmt = format_of(path)
    return DEFAULT_UNITS[fmt] if unit is None or fmt == "lanim" else parse_unit(unit)


def load_clips(path: str | os.PathLike[str], unit: str | float | None = None, rate: float | None = None) -> list[Clip]:
    """Every clip in a file (glTF files may hold several animations; the others hold one).

    ``rate`` is the sample rate in Hz to resample keyframed formats (glTF) to, or to decode a ``.lanim`` at (its
    own rate if None); sampled formats ignore it. A ``.lanim`` is metres already: ``unit`` does not apply.
    """
    fmt = format_of(path)
    scale = unit_of(path, unit)
    if not Path(path).is_file():
        raise FormatError("no such file", source=str(path))
    if fmt == "bvh":
        from loligo.io.bvh import read_bvh

        return [read_bvh(path, unit=scale)]
    if fmt == "gltf":
        from loligo.io.gltf import read_gltf

        return read_gltf(path, unit=scale, rate=30.0 if rate is None else rate)
    if fmt == "acl":
        from loligo.io.acl import read_acl_clip

        return [read_acl_clip(path, unit=scale)]
    if fmt == "lanim":
        from loligo.anim.runtime import CompressedClip

        return [CompressedClip.load(path).decompress(rate)]
    from loligo.io.npz import read_npz

    return [read_npz(path)]


def load_clip(path: str | os.PathLike[str], unit: str | float | None = None, rate: float | None = None) -> Clip:
    """The first (for glTF: the first animation's) clip of a file."""
    clips = load_clips(path, unit=unit, rate=rate)
    if not clips:
        raise FormatError("the file holds no animation", source=str(path))
    return clips[0]


def pick_clips(clips: list[Clip], which: str | None, source: str) -> list[Clip]:
    """All ``clips`` (``which`` None), or the one named ``which`` or at index ``which``; an error listing the
    animations if there is none such."""
    if not clips:
        raise FormatError("the file holds no animation", source=source)
    if which is None:
        return clips
    names = [c.name for c in clips]
    if which in names:
        return [clips[names.index(which)]]
    if which.isdigit() and int(which) < len(clips):
        return [clips[int(which)]]
    listed = ", ".join(f"{i} {n!r}" for i, n in enumerate(names))
    raise FormatError(f"no animation {which!r}: expected a name or index of {listed}", source=source)


def save_clip(clip: Clip, path: str | os.PathLike[str], unit: str | float | None = None) -> None:
    """Write ``clip`` in the format its file name says (``.bvh``, ``.acl.sjson``, ``.npz``), atomically."""
    fmt = format_of(path)
    scale = unit_of(path, unit)
    if fmt == "bvh":
        from loligo.io.bvh import write_bvh

        write_bvh(clip, path, unit=scale)
    elif fmt == "acl":
        from loligo.io.acl import write_acl_clip

        write_acl_clip(clip, path, unit=scale)
    elif fmt == "npz":
        from loligo.io.npz import write_npz

        write_npz(clip, path)
    else:
        raise FormatError(f"cannot write {fmt} files: write {', '.join(WRITABLE)}", source=str(path))
