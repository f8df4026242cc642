"""The two-way binary archive: one ``serialize(self, ar)`` method per type both writes and reads it.

An :class:`Archive` is in write mode (:meth:`Archive.writer`) or read mode (:meth:`Archive.reader`). Every
primitive takes the value to write and returns the value of the field, so one body serves both directions::

    class Track:
        def serialize(self, ar: Archive) -> None:
            self.bone = ar.u16(self.bone)
            self.times = ar.array(self.times, dtype=np.float32, ndim=1)

Reading never trusts the input: every length, count and shape is checked against the bytes left before
anything is allocated, nesting is bounded, and any defect raises :class:`ArchiveError` with the offset and
what was being read. The byte layout is described in ``docs/serialize.md``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import struct
import zlib
from collections.abc import Callable, Sequence
from typing import Any, Protocol, TypeVar

import numpy as np

from loligo.errors import FormatError
from loligo.io.sniff import looks_like

MAX_DEPTH = 64  # levels of obj/list nesting; bounds recursion on corrupted input
MAX_NDIM = 32  # the dimension limit every NumPy version supports

# magic (zero-padded to 8 bytes), crc32 of everything after it, format version, payload length.
HEADER = struct.Struct("<8sIIQ")
HEADER_SIZE = HEADER.size  # 24: a multiple of 8, so payload offsets and file offsets align alike
_CHECKED = 12  # the checksum covers the file from the version field to the end

# code -> (name, dtype). The codes are part of the file format: never renumber, only append.
DTYPES: dict[int, tuple[str, np.dtype]] = {
    1: ("bool", np.dtype("|b1")),
    2: ("u8", np.dtype("|u1")),
    3: ("u16", np.dtype("<u2")),
    4: ("u32", np.dtype("<u4")),
    5: ("u64", np.dtype("<u8")),
    6: ("i8", np.dtype("|i1")),
    7: ("i16", np.dtype("<i2")),
    8: ("i32", np.dtype("<i4")),
    9: ("i64", np.dtype("<i8")),
    10: ("f16", np.dtype("<f2")),
    11: ("f32", np.dtype("<f4")),
    12: ("f64", np.dtype("<f8")),
}
_CODES = {dt.str: code for code, (_, dt) in DTYPES.items()}
_DTYPE_NAMES = {dt.str: name for name, dt in DTYPES.values()}

_U8, _U16, _U32, _U64 = (struct.Struct(f) for f in ("<B", "<H", "<I", "<Q"))
_I8, _I16, _I32, _I64 = (struct.Struct(f) for f in ("<b", "<h", "<i", "<q"))
_F32, _F64 = struct.Struct("<f"), struct.Struct("<d")
_ARRAY_HEAD = struct.Struct("<BB")  # dtype code, ndim
_DIMS = tuple(struct.Struct(f"<{n}Q") for n in range(MAX_NDIM + 1))
_MAX_NBYTES = 1 << 63  # NumPy cannot address more; only corrupted shapes get near it

# Arrays at least this big are kept as their own chunk instead of being copied into the small-value buffer.
_OWN_CHUNK = 1 << 16

T = TypeVar("T")


class ArchiveError(FormatError):
    """Truncated, corrupted or unexpected archive bytes (or a value that cannot be written).

    The message is one line: ``"<source>: offset 1234: reading f32 array data (need 4096 bytes, 100 left)"``.
    ``offset`` is the byte offset from the start of the file.
    """

    def __init__(self, msg: str, source: str | None, offset: int) -> None:
        self.offset = offset
        super().__init__(msg, source=source, where=f"offset {offset}")


class Serializable(Protocol):
    """A type the archive can carry: one method that writes or reads every field, in order."""

    def serialize(self, ar: Archive) -> None: ...


def _padded_magic(magic: bytes) -> bytes:
    if not isinstance(magic, bytes) or not 4 <= len(magic) <= 8:
        raise ValueError(f"an archive magic is 4 to 8 bytes, not {magic!r}")
    return magic.ljust(8, b"\0")


def _le_dtype(dtype: Any) -> np.dtype:
    """``dtype`` in little-endian byte order (the only order a file holds)."""
    return np.dtype(dtype).newbyteorder("<")


def _dtype_name(dtype: np.dtype) -> str:
    return _DTYPE_NAMES.get(dtype.str, str(dtype))


@functools.cache
def _dataclass_fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls)) if dataclasses.is_dataclass(cls) else ()


def _blank(cls: type[T]) -> T:
    """An instance of ``cls`` without ``__init__``, its dataclass fields (if any) set to ``None``."""
    obj = cls.__new__(cls)
    for name in _dataclass_fields(cls):
        setattr(obj, name, None)
    return obj


def _primitive(st: struct.Struct, what: str, doc: str) -> Callable[..., Any]:
    """The archive method for one fixed-size value, ``ar.u32(value) -> value``: writes ``value`` and returns it,
    or (reading) returns the value read and ignores ``value``. A closure over the precompiled struct, because
    these calls are the archive's hot path."""
    pack, unpack_from, size = st.pack, st.unpack_from, st.size

    def method(self: Archive, value: Any = None) -> Any:
        if self.reading:
            pos = self._pos
            try:
                (value,) = unpack_from(self._data, pos)
            except struct.error:
                raise self._short(what, size) from None
            self._pos = pos + size
            return value
        try:
            self._buf += pack(value)
        except (struct.error, OverflowError, TypeError) as exc:
            raise self.error(f"writing {what}: cannot store {value!r} ({exc})") from None
        return value

    method.__name__, method.__qualname__ = what, f"Archive.{what}"
    method.__doc__ = doc
    return method


class Archive:
    """A binary archive in read or write mode; see the module docstring.

    Attributes: ``reading`` / ``writing`` (the direction), ``version`` (the format version of the file
    being read, or being written: a type branches on it for fields added later), ``source`` (the file name
    used in error messages).
    """

    def __init__(self, reading: bool, magic: bytes, version: int, source: str | None) -> None:
        # Use Archive.writer or Archive.reader.
        self.reading = reading
        self.writing = not reading
        self.magic = magic
        self.version = version
        self.source = source
        self._depth = 0
        # Reader: the whole file and the read position (an absolute file offset).
        self._data = memoryview(b"")
        self._pos = HEADER_SIZE
        self._copy_arrays = False
        # Writer: finished chunks (bytes, or big arrays by reference), their total size, and the small-value buffer.
        self._chunks: list[Any] = []
        self._chunked = 0
        self._buf = bytearray()

    # -- construction and the container --------------------------------------------------------------------

    @classmethod
    def writer(cls, magic: bytes, version: int, source: str | None = None) -> Archive:
        """An empty archive in write mode for a file starting with ``magic`` (4 to 8 bytes) and ``version``.

        Big arrays are held by reference until :meth:`getvalue` or :meth:`chunks`: do not change them in between.
        """
        magic = _padded_magic(magic)
        if not isinstance(version, int) or not 0 <= version <= 0xFFFFFFFF:
            raise ValueError(f"an archive version is an integer in 0..2**32-1, not {version!r}")
        return cls(False, magic, version, source)

    @classmethod
    def reader(
        cls,
        data: bytes | bytearray | memoryview,
        magic: bytes,
        max_version: int,
        source: str = "<bytes>",
        copy_arrays: bool = False,
    ) -> Archive:
        """An archive in read mode over a whole file's bytes; checks the header and the checksum.

        Raises :class:`ArchiveError` for a wrong magic, a version newer than ``max_version``, a truncated
        file, trailing bytes or a checksum mismatch. Arrays read are read-only views into ``data`` where
        alignment allows (so they keep ``data`` alive), or copies with ``copy_arrays=True``.
        """
        padded = _padded_magic(magic)
        view = memoryview(data).cast("B")
        size = len(view)
        if size < HEADER_SIZE:
            raise ArchiveError(f"reading header (need {HEADER_SIZE} bytes, {size} left)", source, 0)
        found, crc, version, length = HEADER.unpack_from(view, 0)
        if found != padded:
            # Files are named after their magic (LANIM: .lanim); saying what the file is instead helps more
            # than two byte strings.
            name = "." + padded.rstrip(bytes(1)).decode("ascii", "replace").lower()
            raise ArchiveError(f"not a {name} file: {looks_like(bytes(view[:64]))}", source, 0)
        if version > max_version:
            raise ArchiveError(
                f"format version {version} is newer than this program reads (up to {max_version})", source, 12
            )
        present = size - HEADER_SIZE
        if length > present:
            raise ArchiveError(f"file truncated: the header says {length} payload bytes, {present} present", source, 16)
        if length < present:
            raise ArchiveError(
                f"{present - length} bytes of trailing data after the {length}-byte payload",
                source,
                HEADER_SIZE + length,
            )
        actual = zlib.crc32(view[_CHECKED:])
        if actual != crc:
            raise ArchiveError(
                f"checksum mismatch (stored {crc:#010x}, computed {actual:#010x}): the file is corrupted", source, 8
            )
        ar = cls(True, padded, version, source)
        ar._data = view
        ar._copy_arrays = copy_arrays
        return ar

    @property
    def offset(self) -> int:
        """The current position: the file offset of the next byte read or written."""
        return self._pos if self.reading else HEADER_SIZE + self._chunked + len(self._buf)

    def error(self, msg: str) -> ArchiveError:
        """An :class:`ArchiveError` at the current offset, for a type's own checks (``raise ar.error(...)``)."""
        return ArchiveError(msg, self.source, self.offset)

    def finish(self) -> None:
        """Reader: raise :class:`ArchiveError` unless the whole payload has been read."""
        left = len(self._data) - self._pos
        if self.reading and left:
            raise self.error(f"{left} bytes of payload left unread after the last field")

    def chunks(self) -> list[Any]:
        """Writer: the finished file as a list of bytes-like pieces (header first) to write out in order."""
        self._flush()
        head = struct.pack("<IQ", self.version, self._chunked)
        crc = zlib.crc32(head)
        for chunk in self._chunks:
            crc = zlib.crc32(chunk, crc)
        return [HEADER.pack(self.magic, crc, self.version, self._chunked), *self._chunks]

    def getvalue(self) -> bytes:
        """Writer: the finished file's bytes (header, checksum, payload)."""
        return b"".join(self.chunks())

    def _flush(self) -> None:
        if self._buf:
            self._chunks.append(bytes(self._buf))
            self._chunked += len(self._buf)
            self._buf = bytearray()

    # -- primitives ----------------------------------------------------------------------------------------

    def _unpack(self, st: struct.Struct, what: str) -> tuple[Any, ...]:
        pos = self._pos
        try:
            values = st.unpack_from(self._data, pos)
        except struct.error:
            raise self._short(what, st.size) from None
        self._pos = pos + st.size
        return values

    def _short(self, what: str, need: int) -> ArchiveError:
        left = len(self._data) - self._pos
        return self.error(f"reading {what} (need {need} bytes, {left} left)")

    u8 = _primitive(_U8, "u8", "Unsigned 8-bit integer (0..255).")
    u16 = _primitive(_U16, "u16", "Unsigned 16-bit integer.")
    u32 = _primitive(_U32, "u32", "Unsigned 32-bit integer.")
    u64 = _primitive(_U64, "u64", "Unsigned 64-bit integer.")
    i8 = _primitive(_I8, "i8", "Signed 8-bit integer (-128..127).")
    i16 = _primitive(_I16, "i16", "Signed 16-bit integer.")
    i32 = _primitive(_I32, "i32", "Signed 32-bit integer.")
    i64 = _primitive(_I64, "i64", "Signed 64-bit integer.")
    f32 = _primitive(
        _F32, "f32", "IEEE 754 single, rounded once on write (a finite value beyond its range is an error)."
    )
    f64 = _primitive(_F64, "f64", "IEEE 754 double, bit for bit (NaN payloads included).")

    def bool(self, value: bool | None = None) -> bool:
        """One byte, 0 or 1 (any other byte is an error on read)."""
        if self.writing:
            if not isinstance(value, bool | np.bool_):
                raise self.error(f"writing bool: cannot store {value!r}")
            self._buf.append(1 if value else 0)
            return value
        pos = self._pos
        (byte,) = self._unpack(_U8, "bool")
        if byte > 1:
            raise ArchiveError(f"reading bool: byte {byte} is neither 0 nor 1", self.source, pos)
        return byte == 1

    def _length(self, what: str, value: int = 0) -> int:
        """A u64 length on write; on read, a length checked against the bytes left (so it can be allocated)."""
        if self.writing:
            self._buf += _U64.pack(value)
            return value
        pos = self._pos
        (n,) = self._unpack(_U64, what)
        left = len(self._data) - self._pos
        if n > left:
            raise ArchiveError(f"reading {what}: {n} exceeds the {left} bytes left", self.source, pos)
        return n

    def bytes(self, value: bytes | None = None) -> bytes:
        """A byte string: u64 length, then the bytes."""
        if self.writing:
            if not isinstance(value, bytes | bytearray | memoryview):
                raise self.error(f"writing bytes: expected bytes, got {type(value).__name__}")
            data = memoryview(value).cast("B")
            self._length("bytes length", len(data))
            self._buf += data
            return value
        n = self._length("bytes length")
        start = self._pos
        self._pos += n
        return bytes(self._data[start : self._pos])

    def str(self, value: str | None = None) -> str:
        """A Unicode string: u64 length in bytes, then UTF-8 (invalid UTF-8 is an error on read)."""
        if self.writing:
            if not isinstance(value, str):
                raise self.error(f"writing str: expected str, got {type(value).__name__}")
            try:
                data = value.encode("utf-8")
            except UnicodeEncodeError as exc:
                raise self.error(
                    f"writing str: not encodable as UTF-8 ({exc.reason} at character {exc.start})"
                ) from None
            self._length("str length", len(data))
            self._buf += data
            return value
        n = self._length("str length")
        start = self._pos
        try:
            text = str(self._data[start : start + n], "utf-8")
        except UnicodeDecodeError as exc:
            raise ArchiveError(f"reading str: not valid UTF-8 ({exc.reason})", self.source, start + exc.start) from None
        self._pos = start + n
        return text

    # -- arrays --------------------------------------------------------------------------------------------

    def array(self, value: np.ndarray | None = None, dtype: Any = None, ndim: int | None = None) -> np.ndarray:
        """A NumPy array: dtype code, ndim, shape, zero padding to the dtype's alignment, C-order data.

        ``dtype`` and ``ndim``, when given, are required of the array in both directions. Dtypes: bool,
        unsigned and signed 8 to 64-bit integers, float16/32/64 (written little-endian whatever the input's
        byte order). Read arrays are read-only views into the input when aligned, else copies.
        """
        expected = None if dtype is None else _le_dtype(dtype)
        if self.writing:
            return self._write_array(value, expected, ndim)
        return self._read_array(expected, ndim)

    def _write_array(self, value: Any, expected: np.dtype | None, ndim: int | None) -> np.ndarray:
        if not isinstance(value, np.ndarray):
            raise self.error(f"writing array: expected a NumPy array, got {type(value).__name__}")
        dt = _le_dtype(value.dtype)
        code = _CODES.get(dt.str)
        if code is None:
            raise self.error(f"writing array: dtype {value.dtype} is not one an archive holds")
        if expected is not None and dt != expected:
            raise self.error(f"writing array: expected {_dtype_name(expected)} array, got {_dtype_name(dt)}")
        if ndim is not None and value.ndim != ndim:
            raise self.error(f"writing array: expected {ndim} dimensions, got {value.ndim}")
        if value.ndim > MAX_NDIM:
            raise self.error(f"writing array: {value.ndim} dimensions (at most {MAX_NDIM})")
        self._buf += _ARRAY_HEAD.pack(code, value.ndim)
        self._buf += _DIMS[value.ndim].pack(*value.shape)
        self._buf += bytes(-self.offset % dt.alignment)
        # One C-ordered little-endian copy at most; a conforming array is used as it is.
        data = np.ascontiguousarray(value, dtype=dt).reshape(-1).view(np.uint8)
        if data.nbytes >= _OWN_CHUNK:
            self._flush()
            self._chunks.append(data)
            self._chunked += data.nbytes
        else:
            self._buf += data.data
        return value

    def _read_array(self, expected: np.dtype | None, ndim: int | None) -> np.ndarray:
        start = self._pos
        code, n_dims = self._unpack(_ARRAY_HEAD, "array header")
        if code not in DTYPES:
            raise ArchiveError(f"reading array: unknown dtype code {code}", self.source, start)
        name, dt = DTYPES[code]
        if expected is not None and dt != expected:
            raise ArchiveError(
                f"reading array: expected {_dtype_name(expected)} array, found {name}", self.source, start
            )
        if n_dims > MAX_NDIM:
            raise ArchiveError(
                f"reading {name} array: {n_dims} dimensions (at most {MAX_NDIM})", self.source, start + 1
            )
        if ndim is not None and n_dims != ndim:
            raise ArchiveError(
                f"reading {name} array: expected {ndim} dimensions, found {n_dims}", self.source, start + 1
            )
        shape = self._unpack(_DIMS[n_dims], f"{name} array shape")
        if math.prod(d for d in shape if d) * dt.itemsize >= _MAX_NBYTES:
            raise ArchiveError(f"reading {name} array: shape {shape} is too big", self.source, start + 2)
        pad = -self._pos % dt.alignment
        if pad:
            if len(self._data) - self._pos < pad:
                raise self._short(f"{name} array padding", pad)
            if any(self._data[self._pos : self._pos + pad]):
                raise self.error(f"reading {name} array padding: expected zero bytes")
            self._pos += pad
        count = math.prod(shape)
        nbytes = count * dt.itemsize
        if nbytes > len(self._data) - self._pos:
            raise self._short(f"{name} array data", nbytes)
        arr = np.frombuffer(self._data, dtype=dt, count=count, offset=self._pos).reshape(shape)
        if dt.kind == "b" and count and arr.view(np.uint8).max() > 1:
            raise self.error(f"reading {name} array data: bytes other than 0 and 1")
        if self._copy_arrays or not arr.flags.aligned:
            arr = arr.copy()
        else:
            arr.flags.writeable = False  # a view of the caller's buffer (writable if that was a bytearray)
        self._pos += nbytes
        return arr

    # -- nested objects and lists --------------------------------------------------------------------------

    def obj(self, value: T | None, cls: type[T] | Callable[[], T]) -> T:
        """A nested object: its ``serialize`` writes or reads its fields in place (no bytes of its own).

        On read, ``cls`` is a no-argument factory or a class. A class is instantiated without running
        ``__init__`` (``cls.__new__``): a dataclass's fields start as ``None`` so that ``self.x = ar.u32(self.x)``
        works; another class needs class-level defaults for the attributes its ``serialize`` reads.
        """
        if self.writing:
            if isinstance(cls, type) and not isinstance(value, cls):
                raise self.error(f"writing {cls.__name__}: got {type(value).__name__}")
        else:
            value = _blank(cls) if isinstance(cls, type) else cls()
        self._enter(cls)
        value.serialize(self)  # type: ignore[union-attr]
        self._depth -= 1
        return value  # type: ignore[return-value]

    def list(self, values: Sequence[T] | None, item: type[T] | Callable[[Archive, Any], T]) -> list[T]:
        """A list: u64 count, then every element. ``item`` is a serializable class or an archive method such
        as ``Archive.str`` (any callable ``item(ar, value) -> value``); every element takes at least one byte.
        Returns the list read, or on write the sequence given.
        """
        name = getattr(item, "__name__", "item")
        self._enter(item)
        if self.writing:
            if values is None:
                raise self.error(f"writing list of {name}: got None")
            count = self._length(f"list of {name} count", len(values))
        else:
            count = self._length(f"list of {name} count")
        as_obj = isinstance(item, type)
        out: list[T] = []  # grows with the elements actually read, never preallocated from the count
        for i in range(count):
            start = self.offset
            v = values[i] if self.writing else None  # type: ignore[index]
            out.append(self.obj(v, item) if as_obj else item(self, v))  # type: ignore[arg-type,call-arg]
            if self.offset == start:
                raise ArchiveError(f"list of {name}: element {i} takes no bytes", self.source, start)
        self._depth -= 1
        return out if self.reading else values  # type: ignore[return-value]

    def _enter(self, cls: Any) -> None:
        if self._depth >= MAX_DEPTH:
            name = getattr(cls, "__name__", "object")
            raise self.error(
                f"{'reading' if self.reading else 'writing'} {name}: nested deeper than {MAX_DEPTH} levels"
            )
        self._depth += 1
