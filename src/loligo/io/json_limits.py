"""One guard for every JSON (and SJSON) value read from a file or a socket.

A parsed value is only handed on when it is plain data every later step can handle without a surprise:
nesting at most :data:`MAX_DEPTH` deep (later code and ``json.dumps`` recurse), integers within 64 bits (a
thousand-digit integer cannot even be printed), finite floats (``1e999`` parses as infinity), and strings that
are Unicode text (a lone surrogate such as ``"\\ud800"`` cannot be encoded to print or write). Anything else
raises :class:`FormatError` naming the source and the JSON pointer.
"""

from __future__ import annotations

import json
import math
from typing import Any, NoReturn

from loligo.errors import FormatError

MAX_DEPTH = 64
_INT_BITS = 63
_MAX_INT_DIGITS = 20  # "-9223372036854775808" has 20 characters


class _Refused(ValueError):
    pass


def _refuse_constant(name: str) -> NoReturn:
    raise _Refused(f"{name} is not a JSON number")


def _bounded_int(digits: str) -> int:
    if len(digits) > _MAX_INT_DIGITS:
        raise _Refused(f"an integer of {len(digits)} digits is beyond the 64-bit range")
    return int(digits)


def parse_json(data: bytes | str, source: str, where: str = "", max_depth: int = MAX_DEPTH) -> Any:
    """The value of JSON ``data`` checked as :func:`check_json_value` says; ``where`` names the place of the
    JSON inside the source (``"JSON chunk at offset 20"``), if any."""
    if isinstance(data, bytes):
        try:
            data = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise FormatError("the JSON is not valid UTF-8", source, _join(where, f"offset {exc.start}")) from None
    try:
        value = json.loads(data, parse_constant=_refuse_constant, parse_int=_bounded_int)
    except json.JSONDecodeError as exc:
        place = _join(where, f"line {exc.lineno}, column {exc.colno}")
        raise FormatError(f"invalid JSON: {exc.msg}", source, place) from None
    except _Refused as exc:
        raise FormatError(f"invalid JSON: {exc}", source, where or None) from None
    except RecursionError:
        raise FormatError(f"invalid JSON: nested deeper than {max_depth} levels", source, where or None) from None
    check_json_value(value, source, max_depth, where)
    return value


def check_json_value(value: Any, source: str, max_depth: int = MAX_DEPTH, where: str = "") -> None:
    """Raise FormatError unless ``value`` nests at most ``max_depth`` deep and holds only 64-bit integers,
    finite floats and encodable strings (keys included)."""

    def fail(pointer: str, msg: str) -> NoReturn:
        raise FormatError(msg, source, _join(where, pointer or "/"))

    _check_scalar(value, "", fail)
    stack = [(value, "", 0)] if type(value) in (dict, list) else []
    while stack:
        item, pointer, depth = stack.pop()
        if depth >= max_depth:
            fail(pointer, f"nested deeper than {max_depth} levels")
        if type(item) is dict:
            for key in item:
                if not (key.isascii() or _encodable(key)):
                    fail(pointer, f"a key holds a lone surrogate ({_escaped_surrogate(key)}): expected Unicode text")
            children = item.items()
        else:
            children = enumerate(item)
        for key, child in children:
            kind = type(child)
            if kind is dict or kind is list:
                stack.append((child, f"{pointer}/{key}", depth + 1))
            elif kind is not float or not math.isfinite(child):
                _check_scalar(child, f"{pointer}/{key}", fail)


def _check_scalar(value: Any, pointer: str, fail: Any) -> None:
    kind = type(value)
    if kind is str:
        if not (value.isascii() or _encodable(value)):
            fail(pointer, f"a lone surrogate ({_escaped_surrogate(value)}) in a string: expected Unicode text")
    elif kind is int:
        if value.bit_length() > _INT_BITS:
            fail(pointer, f"an integer of {value.bit_length()} bits is beyond the 64-bit range")
    elif kind is float and not math.isfinite(value):
        fail(pointer, "a number beyond the float range: expected a finite number")


def _encodable(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _escaped_surrogate(text: str) -> str:
    char = next(c for c in text if 0xD800 <= ord(c) <= 0xDFFF)
    return f"\\u{ord(char):04x}"


def _join(where: str, place: str) -> str:
    return f"{where}, {place}" if where else place
