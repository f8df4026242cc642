"""NumPy ``.npz`` exchange format: one clip as plain arrays that ML code loads with ``np.load``.

Layout version 1 (metres, seconds, quaternions x, y, z, w; ``B`` bones parents first, ``S`` samples):

==================== ========== ========= ===========================================
array                dtype      shape     meaning
==================== ========== ========= ===========================================
loligo_npz_version   int        ()        1
name                 str        ()        clip name
sample_rate          float      ()        Hz
names                str        (B,)      bone names, unique
parents              int32      (B,)      parent index, -1 for roots, parents[i] < i
bind_rotations       float64    (B, 4)    local rest rotations
bind_translations    float64    (B, 3)    local rest translations, metres
bind_scales          float64    (B, 3)    local rest scales
rotations            float64    (S, B, 4) local rotations
translations         float64    (S, B, 3) local translations, metres
scales               float64    (S, B, 3) local scales
==================== ========== ========= ===========================================

Readers accept any integer dtype for the integers and any float dtype for the floats; other arrays in the
archive are ignored. Nothing is unpickled.
"""

from __future__ import annotations

import os
import tokenize
import zipfile
import zlib
from collections.abc import Callable

import numpy as np

from loligo.anim.clip import Clip
from loligo.anim.skeleton import Skeleton
from loligo.errors import FormatError
from loligo.io.atomic import atomic_write

VERSION = 1
VERSION_KEY = "loligo_npz_version"

# name -> (dtype kinds, shape); letters are sizes shared between arrays (B bones, S samples).
LAYOUT: dict[str, tuple[str, tuple[int | str, ...]]] = {
    VERSION_KEY: ("iu", ()),
    "name": ("U", ()),
    "sample_rate": ("f", ()),
    "names": ("U", ("B",)),
    "parents": ("iu", ("B",)),
    "bind_rotations": ("f", ("B", 4)),
    "bind_translations": ("f", ("B", 3)),
    "bind_scales": ("f", ("B", 3)),
    "rotations": ("f", ("S", "B", 4)),
    "translations": ("f", ("S", "B", 3)),
    "scales": ("f", ("S", "B", 3)),
}
KIND_NAMES = {"iu": "an integer", "U": "a unicode string", "f": "a floating-point"}

# Deflate cannot expand data by more than about 1032:1; a member claiming more is corrupt (or a zip bomb).
MAX_EXPANSION = 1100


def write_npz(clip: Clip, path: str | os.PathLike[str]) -> None:
    """Write ``clip`` in the layout above, atomically (nothing is left behind on failure)."""
    sk = clip.skeleton
    for name in (clip.name, *sk.names):
        if name.endswith("\0"):
            # NumPy strips trailing NULs from its fixed-width strings: the name would not come back.
            raise FormatError(f"name {name!r} ends with a NUL character, which .npz cannot store", source=str(path))
    arrays = {
        VERSION_KEY: np.array(VERSION, dtype=np.int32),
        "name": np.array(clip.name, dtype=str),
        "sample_rate": np.array(clip.sample_rate, dtype=np.float64),
        "names": np.array(sk.names, dtype=str),
        "parents": sk.parents.astype(np.int32),
        "bind_rotations": sk.bind_rotations,
        "bind_translations": sk.bind_translations,
        "bind_scales": sk.bind_scales,
        "rotations": clip.rotations,
        "translations": clip.translations,
        "scales": clip.scales,
    }
    with atomic_write(path, "wb") as f:
        np.savez(f, **arrays)


def read_npz(path: str | os.PathLike[str]) -> Clip:
    """Read a clip written by :func:`write_npz` (or by any code following the layout above)."""
    source = str(path)
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, NotImplementedError) as exc:
        raise FormatError(f"not a readable .npz (zip) archive: {_one_line(exc)}", source=source) from None
    with archive:
        arrays: dict[str, np.ndarray] = {}
        sizes: dict[str, int] = {}
        for name, (kinds, shape) in LAYOUT.items():
            arrays[name] = _read_array(archive, name, kinds, shape, sizes, source)
            if name == VERSION_KEY and int(arrays[name]) != VERSION:
                raise FormatError(
                    f"layout version {int(arrays[name])} is not supported: expected {VERSION}",
                    source=source,
                    where=f"array {name!r}",
                )
    try:
        skeleton = Skeleton(
            [str(s) for s in arrays["names"]],
            arrays["parents"],
            arrays["bind_rotations"],
            arrays["bind_translations"],
            arrays["bind_scales"],
        )
        return Clip(
            skeleton,
            float(arrays["sample_rate"]),
            arrays["rotations"],
            arrays["translations"],
            arrays["scales"],
            name=str(arrays["name"]),
        )
    except FormatError as exc:
        raise FormatError(exc.msg, source=source) from None


def _read_array(
    archive: zipfile.ZipFile, name: str, kinds: str, shape: tuple[int | str, ...], sizes: dict[str, int], source: str
) -> np.ndarray:
    """One member, its header checked against ``kinds`` and ``shape`` (binding the letters in ``sizes``) before
    its data is read."""
    where = f"array {name!r}"

    def fail(msg: str) -> FormatError:
        return FormatError(msg, source=source, where=where)

    try:
        info = archive.getinfo(f"{name}.npy")
    except KeyError:
        raise fail("missing from the archive") from None
    if info.file_size > MAX_EXPANSION * info.compress_size + (1 << 20):
        raise fail(f"claims {info.file_size} bytes from {info.compress_size} compressed: the archive is corrupt")
    try:
        with archive.open(info) as f:
            version = np.lib.format.read_magic(f)
            if version == (1, 0):
                actual, fortran, dtype = np.lib.format.read_array_header_1_0(f)
            elif version == (2, 0):
                actual, fortran, dtype = np.lib.format.read_array_header_2_0(f)
            else:
                raise fail(f".npy format version {version} is not supported: expected 1.0 or 2.0")
            if dtype.hasobject or dtype.kind not in kinds:
                raise fail(f"has dtype {dtype}, expected {KIND_NAMES[kinds]} dtype")
            _check_shape(actual, shape, sizes, fail)
            count = int(np.prod(actual, dtype=np.int64))
            data = f.read(count * dtype.itemsize)
            if len(data) != count * dtype.itemsize:
                raise fail(f"truncated: {len(data)} of {count * dtype.itemsize} data bytes")
    except FormatError:
        raise
    # What zipfile, zlib and numpy raise for damaged members (RuntimeError: a flipped "encrypted" flag;
    # TokenError: numpy tokenizes the header dictionary).
    except (
        zipfile.BadZipFile,
        zlib.error,
        OSError,
        EOFError,
        ValueError,
        NotImplementedError,
        RuntimeError,
        tokenize.TokenError,
    ) as exc:
        raise fail(f"cannot be read: {_one_line(exc)}") from None
    return np.frombuffer(data, dtype=dtype).reshape(actual, order="F" if fortran else "C")


def _check_shape(
    actual: tuple[int, ...], expected: tuple[int | str, ...], sizes: dict[str, int], fail: Callable[[str], FormatError]
) -> None:
    ok = len(actual) == len(expected) and all(
        (sizes.setdefault(e, n) if isinstance(e, str) else e) == n for n, e in zip(actual, expected, strict=True)
    )
    if not ok:
        want = ", ".join(str(sizes.get(e, e)) if isinstance(e, str) else str(e) for e in expected)
        raise fail(f"has shape {tuple(actual)}, expected ({want}{',' if len(expected) == 1 else ''})")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__
