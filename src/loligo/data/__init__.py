"""The clips the package ships (real CMU captures, see README.md here) and their compiled cache.

The first call of :func:`compiled_clips` compresses each shipped clip once and keeps the ``.lanim`` under
:func:`cache_dir`, keyed by the source file's hash, the library version and the compression settings, so a new
release or an edited clip compiles again instead of reusing a stale file.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from dataclasses import dataclass
from importlib.resources import as_file, files
from pathlib import Path

from loligo import __version__
from loligo.anim.runtime import CompressedClip
from loligo.errors import FormatError, LoligoError

# The default profile at its default bound: what a game would ship.
ERROR = 1e-4
SHELL = 0.03


@dataclass(frozen=True)
class ShippedClip:
    """One shipped source file and the metres per file unit it is read with."""

    file_name: str
    unit: float

    @property
    def stem(self) -> str:
        return self.file_name.split(".", 1)[0]


SHIPPED = (
    ShippedClip("49_15.acl.sjson", 0.01),
    ShippedClip("127_14.acl.sjson", 0.01),
    ShippedClip("12_01.bvh", 0.056444),
)


def cache_dir() -> Path:
    """Where compiled clips are kept: ``$LOLIGO_CACHE_DIR``, else ``$XDG_CACHE_HOME/loligo``, else
    ``~/.cache/loligo``."""
    if os.environ.get("LOLIGO_CACHE_DIR"):
        return Path(os.environ["LOLIGO_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "loligo"


def _cache_key(source: bytes) -> str:
    digest = hashlib.sha256(source)
    digest.update(f"loligo {__version__} error={ERROR!r} shell={SHELL!r}".encode())
    return digest.hexdigest()[:20]


def _compile(shipped: ShippedClip, path: Path) -> CompressedClip:
    # The compressor is imported here only: playing clips from the cache never needs it.
    from loligo.anim.offline import compress
    from loligo.io import format_of, load_clips, unit_of

    (clip,) = load_clips(path, unit=shipped.unit)
    clip.name = shipped.stem
    return compress(clip, error=ERROR, shell=SHELL, source=shipped.file_name, source_format=format_of(path),
                    source_unit=unit_of(path, shipped.unit))  # fmt: skip


def compiled_clips(
    cache: str | os.PathLike[str] | None = None, on_compress: Callable[[str, int, int], None] | None = None
) -> list[CompressedClip]:
    """Every shipped clip as a :class:`CompressedClip`, compressing (and caching) the ones not cached yet.

    ``cache`` overrides :func:`cache_dir`. ``on_compress(name, done, to_do)`` is called before each
    compression and once after the last (``done == to_do``), e.g. to drive a progress bar. A cached file that
    does not load (damaged, or from an incompatible build) is compiled again and replaced.
    """
    folder = Path(cache) if cache is not None else cache_dir()
    clips: list[CompressedClip | None] = []
    missing: list[tuple[int, ShippedClip, Path]] = []
    for i, shipped in enumerate(SHIPPED):
        source = files(__package__) / shipped.file_name
        target = folder / f"{shipped.stem}-{_cache_key(source.read_bytes())}.lanim"
        try:
            clips.append(CompressedClip.load(target) if target.is_file() else None)
        except FormatError:
            clips.append(None)
        if clips[-1] is None:
            missing.append((i, shipped, target))
    try:
        if missing:
            folder.mkdir(parents=True, exist_ok=True)  # before compressing: fail fast
        for done, (i, shipped, target) in enumerate(missing):
            if on_compress:
                on_compress(shipped.stem, done, len(missing))
            with as_file(files(__package__) / shipped.file_name) as path:
                clips[i] = _compile(shipped, path)
            clips[i].save(target)  # atomic: a run interrupted here leaves no half file to load next time
    except OSError as exc:
        raise LoligoError(
            f"cannot write the compiled clips under {folder}: {exc.strerror or exc} (set LOLIGO_CACHE_DIR)"
        ) from None
    if missing and on_compress:
        on_compress("", len(missing), len(missing))
    return clips  # type: ignore[return-value]
