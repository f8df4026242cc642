"""Length units: a file's unit as metres per file unit."""

from __future__ import annotations

from loligo.errors import FormatError

NAMED_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "dm": 0.1, "in": 0.0254, "ft": 0.3048}


def parse_unit(text: str | float) -> float:
    """Metres per file unit from a name (``m cm mm dm in ft``) or a positive number (``0.056444``)."""
    if isinstance(text, int | float):
        value = float(text)
    else:
        key = text.strip().lower()
        if key in NAMED_UNITS:
            return NAMED_UNITS[key]
        try:
            value = float(key)
        except ValueError:
            raise FormatError(
                f"unknown unit {text!r}: expected one of {', '.join(NAMED_UNITS)} or metres per unit (e.g. 0.056444)"
            ) from None
    if not (value > 0.0 and value != float("inf")):
        raise FormatError(f"unit must be a positive number of metres, not {text if isinstance(text, str) else value}")
    return value


def parse_length(text: str | float) -> float:
    """A length in metres from text with its unit (``"3cm"``, ``"0.01 cm"``, ``"1mm"``, ``"0.5m"``); a number
    (not text) is metres already. A bare number in text is refused: ``1`` would be 1 m to one reader, 1 cm to
    another."""
    if isinstance(text, int | float):
        return float(text)
    s = text.strip().lower()
    for name in sorted(NAMED_UNITS, key=len, reverse=True):
        if s.endswith(name) and s[: -len(name)].strip():
            number, unit = s[: -len(name)].strip(), NAMED_UNITS[name]
            break
    else:
        try:
            float(s)
        except ValueError:
            raise FormatError(
                f"cannot read length {text!r}: expected a number with a unit, like 3cm or 0.1mm"
            ) from None
        raise FormatError(f"length {text!r} needs a unit: write {s}cm, {s}mm or {s}m ({', '.join(NAMED_UNITS)})")
    try:
        value = float(number)
    except ValueError:
        raise FormatError(f"cannot read length {text!r}: expected a number with a unit, like 3cm or 0.1mm") from None
    if not (value >= 0.0 and value != float("inf")):
        raise FormatError(f"length must be a non-negative number, not {text!r}")
    return value * unit


def describe_unit(metres: float) -> str:
    """A file unit as a user writes it: ``cm (0.01 m)``, or ``0.056444 m`` when it has no name."""
    for name, value in NAMED_UNITS.items():
        if value == metres:
            return f"{name} ({metres:g} m)" if name != "m" else "m"
    return f"units of {metres:g} m"


UNIT_HELP = (
    f"File unit: a name ({', '.join(NAMED_UNITS)}) or metres per file unit (0.056444 for CMU-style BVH). "
    "Default: the format's own (BVH and ACL cm, glTF and npz m)."
)
LENGTH_HELP = f"a number with its unit: {', '.join(NAMED_UNITS)}"
