"""Reading SJSON: :func:`loads` and :func:`load`."""

from __future__ import annotations

import json
from typing import IO, Any

from loligo.sjson.errors import SJSONDecodeError, line_and_column
from loligo.sjson.parser import PairsHook, parse
from loligo.sjson.syntax import BOM
from loligo.sjson.translate import to_json


def loads(s: str | bytes | bytearray, *, object_pairs_hook: PairsHook | None = None, source: str = "<string>") -> Any:
    """The value of the SJSON (or JSON) document ``s``.

    Objects become dicts (a duplicate key keeps its last value, like ``json``) or whatever ``object_pairs_hook``
    makes of the list of ``(key, value)`` pairs (the hook may also see objects of a fast attempt that is then
    abandoned, so it should not count on being called once per object). Bytes must be UTF-8. A leading byte
    order mark is ignored. ``source`` names the text in error messages. Raises :class:`SJSONDecodeError` for
    any invalid input.
    """
    if isinstance(s, (bytes, bytearray)):
        s = _decode_utf8(bytes(s), source)
    elif not isinstance(s, str):
        raise TypeError(f"the SJSON document must be str, bytes or bytearray, not {type(s).__name__}")
    if s.startswith(BOM):
        s = " " + s[1:]  # a space keeps every position (and so every error column) unchanged
    try:
        # Plain JSON is read by json itself (so exactly as json.loads reads it); SJSON fails at its first '=',
        # bare key or comment, usually within a few characters.
        return json.loads(s, object_pairs_hook=object_pairs_hook, parse_constant=_refuse_constant)
    except (ValueError, RecursionError):
        pass
    for commas_after_numbers in (False, True):
        json_text = to_json(s, commas_after_numbers)
        if json_text is None:
            break
        try:
            return json.loads(json_text, object_pairs_hook=object_pairs_hook)
        except json.JSONDecodeError as exc:
            if exc.msg != "Expecting ',' delimiter":
                break
        except (ValueError, RecursionError):
            # Nesting deeper than the C scanner allows, or an integer longer than int() takes.
            break
    # Invalid input or beyond the fast path: the exact parser gives the value or the precise error.
    return parse(s, source, object_pairs_hook)


def load(fp: IO[str] | IO[bytes], *, object_pairs_hook: PairsHook | None = None) -> Any:
    """The value of the SJSON document read from the text or binary file ``fp`` (binary files must be UTF-8).

    Errors name the file (``fp.name``, else ``"<stream>"``).
    """
    source = str(getattr(fp, "name", "<stream>"))
    return loads(fp.read(), object_pairs_hook=object_pairs_hook, source=source)


def _refuse_constant(name: str) -> None:
    raise ValueError(f"{name} is not a JSON number")


def _decode_utf8(data: bytes, source: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start].decode("utf-8")
        lineno, colno = line_and_column(before, len(before))
        raise SJSONDecodeError(
            f"invalid UTF-8 byte 0x{data[exc.start]:02x} at byte offset {exc.start}: expected UTF-8 text",
            data,
            exc.start,
            source,
            lineno,
            colno,
        ) from None
