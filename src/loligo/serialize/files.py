"""One-call helpers: an object to bytes or a file and back, through one :class:`Archive`."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from loligo.io.atomic import atomic_write
from loligo.serialize.archive import Archive, ArchiveError, Serializable

T = TypeVar("T")


def dumps(obj: Serializable, magic: bytes, version: int) -> bytes:
    """The archive file (header + payload) holding ``obj``."""
    ar = Archive.writer(magic, version)
    ar.obj(obj, type(obj))
    return ar.getvalue()


def loads(
    data: bytes | bytearray | memoryview,
    cls: type[T] | Callable[[], T],
    magic: bytes,
    max_version: int,
    source: str = "<bytes>",
    copy_arrays: bool = False,
) -> T:
    """The object of type ``cls`` stored in ``data``; :class:`ArchiveError` if the bytes are not exactly that.

    Arrays are read-only views into ``data`` where aligned, unless ``copy_arrays``.
    """
    ar = Archive.reader(data, magic, max_version, source=source, copy_arrays=copy_arrays)
    obj = ar.obj(None, cls)
    ar.finish()
    return obj


def save(obj: Serializable, path: str | os.PathLike[str], magic: bytes, version: int) -> None:
    """Write ``obj`` to ``path`` atomically (a temporary file beside it, renamed when complete)."""
    ar = Archive.writer(magic, version, source=str(path))
    ar.obj(obj, type(obj))
    with atomic_write(path, "wb") as f:
        for chunk in ar.chunks():
            f.write(chunk)


def load(
    path: str | os.PathLike[str],
    cls: type[T] | Callable[[], T],
    magic: bytes,
    max_version: int,
    copy_arrays: bool = False,
) -> T:
    """The object of type ``cls`` stored in the file ``path`` (see :func:`loads`)."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise ArchiveError(f"cannot read the file: {exc.strerror}", str(path), 0) from None
    return loads(data, cls, magic, max_version, source=str(path), copy_arrays=copy_arrays)
