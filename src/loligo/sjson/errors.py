"""The errors of the SJSON reader and writer."""

from __future__ import annotations

from loligo.errors import FormatError, LoligoError


def line_and_column(doc: str, pos: int) -> tuple[int, int]:
    """1-based line and column (in characters) of index ``pos`` of ``doc``."""
    lineno = doc.count("\n", 0, pos) + 1
    return lineno, pos - doc.rfind("\n", 0, pos)


class SJSONDecodeError(FormatError):
    """The text is not valid SJSON.

    Like ``json.JSONDecodeError``: ``msg`` says what was expected, ``doc`` is the text, ``pos`` the index in it
    (a byte offset when the bytes are not valid UTF-8), ``lineno`` and ``colno`` 1-based; ``source`` names the file
    (``"<string>"`` for :func:`loligo.sjson.loads`). ``str`` is one line: ``"<source>: line 3, column 7: msg"``.
    """

    def __init__(
        self,
        msg: str,
        doc: str | bytes,
        pos: int,
        source: str = "<string>",
        lineno: int | None = None,
        colno: int | None = None,
    ) -> None:
        if lineno is None or colno is None:
            lineno, colno = line_and_column(doc, pos) if isinstance(doc, str) else (1, pos + 1)
        self.doc = doc
        self.pos = pos
        self.lineno = lineno
        self.colno = colno
        super().__init__(msg, source, f"line {lineno}, column {colno}")

    def __reduce__(self):  # keep it picklable (it crosses process pools) despite the richer signature
        return type(self), (self.msg, self.doc, self.pos, self.source, self.lineno, self.colno)


class SJSONEncodeError(LoligoError, ValueError):
    """A value cannot be written as SJSON (NaN or infinity without ``allow_nan``, a circular reference).

    ``pointer`` is the JSON pointer of the offending value (``""`` for the root).
    """

    def __init__(self, msg: str, pointer: str) -> None:
        self.msg = msg
        self.pointer = pointer
        super().__init__(f"at {pointer or 'the root'}: {msg}")

    def __reduce__(self):
        return type(self), (self.msg, self.pointer)
