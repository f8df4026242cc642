"""One error hierarchy for the whole library.

Every error a user can cause with bad input is a :class:`LoligoError`; its ``str`` is one line that names
where the problem is (file, line/column, offset or JSON pointer) and what was expected. The command line
prints that line and exits with code 2.
"""

from __future__ import annotations


class LoligoError(Exception):
    """Base of every error the library raises for bad input or impossible requests."""


class FormatError(LoligoError, ValueError):
    """A file (or text) is not valid for its format.

    ``source`` names the file (or ``"<string>"``), ``where`` the place inside it
    (``"line 3, column 7"``, ``"offset 120"``, ``"/accessors/2"``), ``msg`` what was expected.
    """

    def __init__(self, msg: str, source: str | None = None, where: str | None = None) -> None:
        self.msg = msg
        self.source = source
        self.where = where
        super().__init__(self._line())

    def _line(self) -> str:
        parts = [p for p in (self.source, self.where) if p]
        prefix = ": ".join(parts)
        return f"{prefix}: {self.msg}" if prefix else self.msg


class CompressionError(LoligoError, ValueError):
    """A clip cannot be compressed as asked (a value outside a fixed quantization range, say)."""
