"""Consoles for the commands' tables."""

from __future__ import annotations

from rich.console import Console


def wide_console() -> Console:
    """The standard output console; when it is not a terminal (a file, a pipe) tables are not squeezed to 80
    columns."""
    console = Console()
    return console if console.is_terminal else Console(width=220)
