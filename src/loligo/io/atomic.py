"""Write files so that a failure never leaves a half-written output behind."""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from loligo.errors import LoligoError


def _umask() -> int:
    """The process's umask, read without changing it where the system allows (changing it is racy between
    threads)."""
    with contextlib.suppress(OSError, ValueError), open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def output_mode(path: Path) -> int:
    """The permission bits a new ``path`` gets: those of the file it replaces, else what a plain ``open()``
    would give (0666 less the umask)."""
    try:
        return stat.S_IMODE(os.stat(path).st_mode)
    except OSError:
        return 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", encoding: str | None = "utf-8") -> Iterator[IO]:
    """Open a temporary file beside ``path``; on success rename it over ``path``, on error delete it.

    The file gets the mode a plain ``open()`` would give, or the mode of the file it replaces (the temporary
    file alone would be 0600). A failure to write (no such folder, a directory in the way, disk full) is a
    LoligoError naming ``path``, never the temporary file the user has not heard of.
    """
    path = Path(path)
    if path.is_dir():
        raise LoligoError(f"{path}: cannot write: it is a directory")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    except OSError as exc:
        raise LoligoError(f"{path}: cannot write: {exc.strerror or exc}") from None
    try:
        os.fchmod(fd, output_mode(path))
        with os.fdopen(fd, mode, encoding=None if "b" in mode else encoding, newline=None) as f:
            yield f
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise LoligoError(f"{path}: cannot write: {exc.strerror or exc}") from None
        raise
