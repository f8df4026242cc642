"""Numbers in text formats (BVH): ASCII digits only, bounded sizes.

Python's ``int`` and ``float`` accept any Unicode decimal digit (``int("١٢")`` is 12, ``"²".isdigit()`` is
true but ``int("²")`` fails) and integers of thousands of digits; file formats mean ASCII numbers of sane size.
"""

from __future__ import annotations

import math
import re

from loligo.errors import FormatError

_INTEGER = re.compile(r"[0-9]{1,18}", re.ASCII)
_FLOAT = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?", re.ASCII)
_MAX_FLOAT_CHARS = 400
_NON_FINITE = {"nan", "inf", "infinity"}


def parse_count(token: str, what: str, maximum: int, source: str | None, where: str | None) -> int:
    """A non-negative integer of ASCII digits, at most ``maximum``; ``what`` names it in the error."""
    if _INTEGER.fullmatch(token) is None:
        found = repr(token) if len(token) <= 40 else f"{token[:37]!r}..."
        raise FormatError(f"expected {what}, found {found}", source, where)
    value = int(token)
    if value > maximum:
        raise FormatError(f"expected {what}, found {value}: the limit is {maximum}", source, where)
    return value


def parse_float(token: str, what: str, source: str | None, where: str | None) -> float:
    """A finite decimal number in ASCII."""
    if len(token) > _MAX_FLOAT_CHARS or _FLOAT.fullmatch(token) is None:
        found = repr(token) if len(token) <= 40 else f"{token[:37]!r}..."
        if token.lstrip("+-").lower() in _NON_FINITE:
            found += " (not a finite number)"
        raise FormatError(f"expected {what}, found {found}", source, where)
    value = float(token)
    if not math.isfinite(value):
        raise FormatError(f"expected {what}, found {token!r} (not a finite number)", source, where)
    return value
