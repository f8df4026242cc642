"""The exact SJSON parser: iterative (any nesting depth), pure Python, precise error positions.

It defines the language; :mod:`loligo.sjson.translate` is the fast path that must agree with it wherever it
succeeds. Strings are decoded by ``json``'s own scanner so that escapes and surrogates behave exactly as in JSON.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from json import JSONDecodeError
from json.decoder import scanstring
from typing import Any

from loligo.sjson.digits import int_from_digits
from loligo.sjson.errors import SJSONDecodeError
from loligo.sjson.syntax import GAP_RE, IDENTIFIER_RE, LITERALS, NUMBER_RE, RAW_QUOTE

PairsHook = Callable[[list[tuple[str, Any]]], Any]

# Token kinds besides the punctuation characters themselves ('[', ']', '{', '}', ',' and '=' for '=' or ':').
_STRING, _NUMBER, _WORD, _END, _BAD = "string", "number", "word", "end", "bad"
_NUMBER_START = frozenset("-+.0123456789")
_LEXEME_RE = re.compile(r"[-+.0-9A-Za-z_]+")
_PUNCTUATION = {"[": "[", "]": "]", "{": "{", "}": "}", ",": ",", "=": "=", ":": "="}


class _Lexer:
    """Reads one token at a time: ``(kind, value, start, end)``; raises on malformed strings, numbers, comments."""

    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source

    def error(self, msg: str, pos: int) -> SJSONDecodeError:
        return SJSONDecodeError(msg, self.text, pos, self.source)

    def next(self, pos: int) -> tuple[str, Any, int, int]:
        text = self.text
        pos = GAP_RE.match(text, pos).end()
        if pos == len(text):
            return _END, None, pos, pos
        char = text[pos]
        kind = _PUNCTUATION.get(char)
        if kind is not None:
            return kind, None, pos, pos + 1
        if char == '"':
            return self._string(pos)
        if char in _NUMBER_START:
            return self._number(pos)
        if char == "/":
            if text.startswith("/*", pos):
                raise self.error("unterminated comment: expected '*/'", pos)
            raise self.error("expected '//' or '/*' to start a comment", pos)
        match = IDENTIFIER_RE.match(text, pos)
        if match is not None:
            return _WORD, match.group(), pos, match.end()
        return _BAD, char, pos, pos + 1

    def _string(self, pos: int) -> tuple[str, Any, int, int]:
        text = self.text
        if text.startswith(RAW_QUOTE, pos):
            close = text.find(RAW_QUOTE, pos + 3)
            if close < 0:
                raise self.error('unterminated raw string: expected \'"""\'', pos)
            return _STRING, text[pos + 3 : close], pos, close + 3
        try:
            value, end = scanstring(text, pos + 1, True)
        except JSONDecodeError as exc:
            raise self.error(_string_problem(exc.msg), exc.pos) from None
        return _STRING, value, pos, end

    def _number(self, pos: int) -> tuple[str, Any, int, int]:
        match = NUMBER_RE.match(self.text, pos)
        if match is None:
            lexeme = _LEXEME_RE.match(self.text, pos).group()[:24]
            raise self.error(
                f"invalid number {lexeme!r}: expected a JSON number (no '+', no leading zeros, "
                "digits on both sides of '.')",
                pos,
            )
        digits = match.group(1)
        if "." in digits or "e" in digits or "E" in digits:
            return _NUMBER, float(digits), pos, match.end()
        return _NUMBER, int_from_digits(digits), pos, match.end()


def _string_problem(json_msg: str) -> str:
    if json_msg.startswith("Invalid control character"):
        return 'control character in a string: expected an escape such as \\n (or a """ raw string)'
    if json_msg.startswith("Unterminated"):
        return "unterminated string: expected '\"'"
    if json_msg.startswith("Invalid \\uXXXX"):
        return "invalid \\u escape: expected 4 hex digits"
    return 'invalid escape: expected one of \\" \\\\ \\/ \\b \\f \\n \\r \\t \\uXXXX'


class _Frame:
    """An open array or object: its items so far and where the parser is inside it."""

    __slots__ = ("is_object", "closer", "items", "key", "after_value")

    def __init__(self, is_object: bool, closer: str) -> None:
        self.is_object = is_object
        self.closer = closer  # ']', '}' or _END for the brace-less root object
        self.items: list = []
        self.key: str = ""
        self.after_value = False  # the last thing read was a value (so a ',' may follow)

    def expected(self) -> str:
        if not self.is_object:
            return "',', ']' or a value" if self.after_value else "a value or ']'"
        close = "end of document" if self.closer == _END else "'}'"
        return f"',', {close} or a key" if self.after_value else f"a key or {close}"


def _found(text: str, token: tuple[str, Any, int, int]) -> str:
    kind, _, start, end = token
    if kind == _END:
        return "end of document"
    lexeme = text[start:end]
    return repr(lexeme if len(lexeme) <= 24 else lexeme[:21] + "...")


def parse(text: str, source: str = "<string>", object_pairs_hook: PairsHook | None = None) -> Any:
    """The value of SJSON document ``text`` (see :mod:`loligo.sjson` for the grammar); raises SJSONDecodeError."""
    lexer = _Lexer(text, source)
    advance = lexer.next
    make_object = object_pairs_hook or dict
    frames: list[_Frame] = []
    token = advance(0)
    kind = token[0]
    # The root is a brace-less object if it is empty or starts with a key: a string followed by '=' or ':',
    # or a word that is not a literal (so that a missing '=' is reported as such).
    braceless = kind == _END or (kind == _WORD and token[1] not in LITERALS)
    if kind in (_STRING, _WORD) and not braceless:
        braceless = advance(token[3])[0] == "="
    if braceless:
        frames.append(_Frame(True, _END))
    want_value = not braceless  # `token` must start a value (the root, after 'key =', or an array element)

    while True:
        if want_value:
            want_value = False
            if kind in ("[", "{"):
                frames.append(_Frame(kind == "{", "]" if kind == "[" else "}"))
                token = advance(token[3])
                kind = token[0]
                continue
            if kind in (_STRING, _NUMBER):
                value = token[1]
            elif kind == _WORD and token[1] in LITERALS:
                value = LITERALS[token[1]]
            else:
                in_array = frames and not frames[-1].is_object
                expected = frames[-1].expected() if in_array else "a value"
                hint = " (strings need quotes)" if kind == _WORD else ""
                raise lexer.error(f"expected {expected}, found {_found(text, token)}{hint}", token[2])
        else:
            frame = frames[-1]
            if kind == ",":
                if not frame.after_value:
                    raise lexer.error(f"expected {frame.expected()}, found ','", token[2])
                frame.after_value = False
                token = advance(token[3])
                kind = token[0]
                continue
            if kind == frame.closer:
                frames.pop()
                value = make_object(frame.items) if frame.is_object else frame.items
                if frame.closer == _END:
                    return value
            elif frame.is_object:
                if kind not in (_STRING, _WORD):
                    raise lexer.error(f"expected {frame.expected()}, found {_found(text, token)}", token[2])
                frame.key = token[1]
                equals = advance(token[3])
                if equals[0] != "=":
                    raise lexer.error(f"expected '=' or ':' after the key, found {_found(text, equals)}", equals[2])
                token = advance(equals[3])
                kind = token[0]
                want_value = True
                continue
            else:
                want_value = True
                continue
        # A complete value: hand it to the open container, or finish the document.
        token = advance(token[3])
        kind = token[0]
        if not frames:
            if kind != _END:
                raise lexer.error(f"expected end of document, found {_found(text, token)}", token[2])
            return value
        frame = frames[-1]
        frame.items.append((frame.key, value) if frame.is_object else value)
        frame.after_value = True
