"""Consoles and JSON for the commands' output.

Text that comes from a file (bone and clip names, paths, error messages quoting the file) is printed as
plain text, never as console markup: a joint named ``[/x]`` must print as ``[/x]``. So every console here has
markup off; a command styles its own words with ``Text`` or ``style=``. JSON output is strict JSON: a float that
is not finite becomes ``null`` (``NaN`` and ``Infinity`` are not JSON).
"""

from __future__ import annotations

import json
import math
from typing import Any

from rich.console import Console
from rich.text import Text


def plain_console(stderr: bool = False) -> Console:
    """A console that prints every string as it is (no markup, no highlighting)."""
    return Console(stderr=stderr, markup=False, highlight=False)


def wide_console() -> Console:
    """The standard output console; when it is not a terminal (a file, a pipe) tables are not squeezed to 80
    columns."""
    console = plain_console()
    return console if console.is_terminal else Console(width=220, markup=False, highlight=False)


def error_line(message: str, label: str = "error:") -> Text:
    """``error: <message>`` with the label in bold red and the message as plain text."""
    return Text.assemble((label, "bold red"), " ", message)


def print_error(message: str, label: str = "error:") -> None:
    plain_console(stderr=True).print(error_line(message, label), soft_wrap=True)


def json_text(value: Any, indent: int | None = None) -> str:
    """``value`` as strict JSON, non-finite floats as null."""
    return json.dumps(_finite(value), indent=indent, allow_nan=False)


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value
