"""Writing SJSON: :func:`dumps` and :func:`dump`."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from json.encoder import encode_basestring, encode_basestring_ascii
from typing import IO, Any

from loligo.sjson.digits import int_to_digits
from loligo.sjson.errors import SJSONEncodeError
from loligo.sjson.syntax import IDENTIFIER_RE

#: Numeric arrays up to this length go on one line, like the samples of an ACL clip.
SHORT_ARRAY = 16

_SURROGATE_RE = re.compile("[\ud800-\udfff]")


def _quote(text: str) -> str:
    # Non-ASCII stays readable; a lone surrogate cannot be written as UTF-8, so such a string is escaped whole.
    return encode_basestring_ascii(text) if _SURROGATE_RE.search(text) else encode_basestring(text)


def _pointer(parts: list[Any]) -> str:
    return "".join("/" + str(part).replace("~", "~0").replace("/", "~1") for part in parts)


class _Frame:
    """An array or object being written: its remaining items and the depth of their lines."""

    __slots__ = ("items", "is_object", "depth", "closer", "ident", "key")

    def __init__(self, items: Iterator[tuple[Any, Any]], is_object: bool, depth: int, closer: str, ident: int):
        self.items = items
        self.is_object = is_object
        self.depth = depth
        self.closer = closer  # "" for the brace-less root
        self.ident = ident
        self.key: Any = None  # the key or index being written, for error pointers


class _Writer:
    def __init__(self, indent: str, sort_keys: bool, allow_nan: bool) -> None:
        self.indent = indent
        self.sort_keys = sort_keys
        self.allow_nan = allow_nan
        self.stack: list[_Frame] = []
        self.open_ids: set[int] = set()
        self.out: list[str] = []

    def pointer(self) -> str:
        """The JSON pointer of the value being written."""
        return _pointer([frame.key for frame in self.stack])

    def error(self, msg: str) -> SJSONEncodeError:
        return SJSONEncodeError(msg, self.pointer())

    def document(self, obj: Any) -> str:
        if isinstance(obj, dict):
            if obj:
                self._open(obj, 0, "")
        else:
            self._value(obj, "", 0)
        while self.stack:
            frame = self.stack[-1]
            item = next(frame.items, None)
            if item is None:
                self.stack.pop()
                self.open_ids.discard(frame.ident)
                if frame.closer:
                    self.out.append(f"{self.indent * (frame.depth - 1)}{frame.closer}\n")
                continue
            frame.key, value = item
            prefix = self.indent * frame.depth
            if frame.is_object:
                prefix += f"{frame.key} = " if IDENTIFIER_RE.fullmatch(frame.key) else f"{_quote(frame.key)} = "
            self._value(value, prefix, frame.depth)
        return "".join(self.out)

    def _open(self, container: dict | list | tuple, depth: int, closer: str) -> None:
        if id(container) in self.open_ids:
            raise self.error("circular reference: the value contains itself")
        if isinstance(container, dict):
            items = [(self._key(key), value) for key, value in container.items()]
            if self.sort_keys:
                items.sort(key=lambda item: item[0])
            self.stack.append(_Frame(iter(items), True, depth, closer, id(container)))
        else:
            self.stack.append(_Frame(enumerate(container), False, depth, closer, id(container)))
        self.open_ids.add(id(container))

    def _value(self, value: Any, prefix: str, depth: int) -> None:
        text = self._scalar(value)
        if text is None:
            if isinstance(value, (list, tuple)):
                if not value:
                    text = "[]"
                elif len(value) <= SHORT_ARRAY and all(_is_number(item) for item in value):
                    text = "[ " + ", ".join(self._scalar(item) for item in value) + " ]"
                else:
                    self.out.append(prefix + "[\n")
                    self._open(value, depth + 1, "]")
                    return
            elif isinstance(value, dict):
                if not value:
                    text = "{}"
                else:
                    self.out.append(prefix + "{\n")
                    self._open(value, depth + 1, "}")
                    return
            else:
                raise TypeError(
                    f"at {self.pointer() or 'the root'}: a {type(value).__name__} cannot be written as SJSON"
                )
        self.out.append(f"{prefix}{text}\n")

    def _scalar(self, value: Any) -> str | None:
        if isinstance(value, str):
            return _quote(value)
        if value is None:
            return "null"
        if value is True:
            return "true"
        if value is False:
            return "false"
        if isinstance(value, int):
            return int_to_digits(value)
        if isinstance(value, float):
            if math.isfinite(value):
                return float.__repr__(value)
            if not self.allow_nan:
                raise self.error(f"{value!r} is not a JSON number (pass allow_nan=True to write it anyway)")
            return "NaN" if value != value else ("Infinity" if value > 0 else "-Infinity")
        return None

    def _key(self, key: Any) -> str:
        # Non-string keys become strings the way json.dumps converts them.
        if isinstance(key, str):
            return key
        if key is None or isinstance(key, (bool, int, float)):
            return self._scalar(key)
        raise TypeError(
            f"at {self.pointer() or 'the root'}: keys must be str, int, float, bool or None, not {type(key).__name__}"
        )


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def dumps(obj: Any, *, indent: str | int = "\t", sort_keys: bool = False, allow_nan: bool = False) -> str:
    """``obj`` as SJSON text: a dict root without braces, ``key = value`` lines, bare keys where legal.

    ``indent`` is the text of one indentation level (an int means that many spaces). Numeric arrays of up to
    16 numbers go on one line. Floats are written with ``repr`` (exact round trip), integers of any size in full.
    NaN and infinities raise :class:`SJSONEncodeError` unless ``allow_nan`` (then written ``NaN``/``Infinity``
    as ``json`` does, which :func:`loads` rejects); a circular reference raises it too. A value that is not a
    dict, list, tuple, str, int, float, bool or None raises ``TypeError``.
    """
    unit = " " * indent if isinstance(indent, int) else indent
    return _Writer(unit, sort_keys, allow_nan).document(obj)


def dump(obj: Any, fp: IO[str], *, indent: str | int = "\t", sort_keys: bool = False, allow_nan: bool = False) -> None:
    """Write ``dumps(obj, ...)`` to the text file ``fp``; nothing is written if ``obj`` cannot be encoded."""
    fp.write(dumps(obj, indent=indent, sort_keys=sort_keys, allow_nan=allow_nan))
