"""The lexical rules of SJSON, shared by the exact parser and the fast translator so that both read the same language."""

from __future__ import annotations

import re

#: JSON whitespace only: form feed, vertical tab, NBSP and friends are errors, as in JSON.
WHITESPACE = r"[ \t\n\r]"
LINE_COMMENT = r"//[^\n]*+"
BLOCK_COMMENT = r"/\*(?s:.*?)\*/"
#: Whitespace and complete comments, any number of them. Possessive (`++`, `*+`): nothing that may follow starts
#: with whitespace or '/', and backtracking into runs of whitespace would take exponential time.
GAP = rf"(?:{WHITESPACE}++|{LINE_COMMENT}|{BLOCK_COMMENT})*+"

#: A bare word: a key when followed by '=' or ':', else it must be one of the literals.
IDENTIFIER = r"[A-Za-z_][A-Za-z0-9_\-]*+"
#: Characters that may not touch the end of a number or a literal (they would make it another token).
WORD_CHAR = r"[A-Za-z0-9_\-]"
NUMBER_TAIL = r"[A-Za-z0-9_.+\-]"
#: Strict JSON number: no leading zeros, digits on both sides of '.', no '+' sign, no hex.
NUMBER = r"-?(?:0|[1-9][0-9]*+)(?:\.[0-9]++)?(?:[eE][+-]?[0-9]++)?"
#: A JSON string, escapes unchecked (json's scanner checks them); raw strings are tried before this.
STRING = r'"[^"\\]*+(?:\\(?s:.)[^"\\]*+)*+"'
RAW_STRING = r'"""(?s:.*?)"""'
RAW_QUOTE = '"""'

LITERALS: dict[str, object] = {"true": True, "false": False, "null": None}
LITERAL = "|".join(LITERALS)

GAP_RE = re.compile(GAP)
NUMBER_RE = re.compile(rf"({NUMBER})(?!{NUMBER_TAIL})")
IDENTIFIER_RE = re.compile(IDENTIFIER)
BOM = "\ufeff"
