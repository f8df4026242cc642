"""The fast path: rewrite SJSON as strict JSON text for the C ``json`` scanner.

One compiled pattern reads the document a token at a time, except that a whole bracketed run of numbers
(an animation track of thousands of ``[ x, y, z, w ]`` samples) is one token, fixed up by C-speed substitutions.
The rewrite quotes bare keys, turns ``=`` into ``:``, inserts the optional commas, drops trailing commas and
comments, wraps a brace-less root in braces and turns raw strings into JSON strings. Everything else (string
escapes, number syntax, structure) is left for ``json`` to check. When the rewrite meets anything it does not
handle, or ``json`` rejects the result, the exact parser (:mod:`loligo.sjson.parser`) decides instead, so
this module only has to be right when the result is accepted.

Finding numbers separated by whitespace alone (``[ 1 2 3 ]``) inside a run costs more than the rest of the
rewrite together, and ACL files always write those commas, so callers first ask for the rewrite without that
step: a missing comma after a number can only make ``json`` reject the text, never change its meaning.
"""

from __future__ import annotations

import json
import re

from loligo.sjson.syntax import (
    BLOCK_COMMENT,
    GAP,
    IDENTIFIER,
    LINE_COMMENT,
    LITERAL,
    NUMBER,
    NUMBER_TAIL,
    RAW_STRING,
    STRING,
    WHITESPACE,
    WORD_CHAR,
)

_TOKEN_RE = re.compile(
    rf"""{WHITESPACE}*+(?:
        (?P<member>{IDENTIFIER}){WHITESPACE}*+[=:]{WHITESPACE}*+(?P<scalar>
            {STRING}(?!")|{NUMBER}(?!{NUMBER_TAIL})|(?:{LITERAL})(?!{WORD_CHAR}))
      | (?P<key>{IDENTIFIER}){WHITESPACE}*[=:]
      | (?P<close>[\]}}])
      | (?P<raw>{RAW_STRING})
      | (?P<string>{STRING})
      | (?P<number>{NUMBER})(?!{NUMBER_TAIL})
      | (?P<literal>{LITERAL})(?!{WORD_CHAR})
      | (?P<open>[\[{{])
      | (?P<comma>,)
      | (?P<equals>[=:])
      | (?P<comment>{LINE_COMMENT}|{BLOCK_COMMENT})
      | (?P<end>\Z)
    )""",
    re.VERBOSE,
)
# A run: from '[' to the last ']' before anything but brackets, numbers, commas and whitespace.
_RUN_CHARS = r"[\[\]0-9eE.+\-,\ \t\n\r]"
_RUN_RE = re.compile(rf"\[{_RUN_CHARS}*\]")
_RUN_CHARS_RE = re.compile(rf"{_RUN_CHARS}*")
# The root is a brace-less object when it starts with `key =` (or is empty). A root the parser reads otherwise
# (`name [1]`, a missing `=`) reaches a bare word that no token here takes, and goes to the parser.
_BRACELESS_ROOT_RE = re.compile(rf"{GAP}(?:(?:{STRING}|{IDENTIFIER}){GAP}[=:]|\Z)")

# Inside a run there are no strings, so the missing commas can be found by plain substitution: after ']' or a
# number, before '[' or a number (a ']' or a digit ends a value; '[', a digit or '-' starts one).
_AFTER_CLOSE_RE = re.compile(rf"\]{WHITESPACE}*(?=[\[0-9\-])")
_AFTER_NUMBER_RE = re.compile(rf"([0-9])(?:{WHITESPACE}+(?=[\[0-9\-])|(?=\[))")
_TRAILING_HINT_RE = re.compile(rf",{WHITESPACE}*\]")
_TRAILING_RE = re.compile(rf"([0-9\]]{WHITESPACE}*),(?={WHITESPACE}*\])")


def _fix_run(run: str, commas_after_numbers: bool) -> str:
    run = _AFTER_CLOSE_RE.sub("],", run)
    if commas_after_numbers:
        run = _AFTER_NUMBER_RE.sub(r"\1,", run)
    if _TRAILING_HINT_RE.search(run):
        run = _TRAILING_RE.sub(r"\1", run)
    return run


def to_json(text: str, commas_after_numbers: bool = True) -> str | None:
    """Strict JSON text with the meaning of SJSON ``text``, or None when the fast path cannot tell.

    Without ``commas_after_numbers``, the commas that a run of numbers leaves out are not inserted (the
    result is then either right or rejected by ``json``).
    """
    pieces: list[str] = []
    append = pieces.append
    match = _TOKEN_RE.match
    braceless = _BRACELESS_ROOT_RE.match(text) is not None
    if braceless:
        append("{")
    after_value = False  # the last piece ends a value: a following value needs a comma
    trailing_comma = False  # the last piece is a comma after a value (dropped before a closing bracket)
    no_run_before = 0  # a '[' before this index starts no run (so that '[[[[...' is not scanned again and again)
    pos = 0
    while True:
        token = match(text, pos)
        if token is None:
            return None
        kind = token.lastgroup
        pos = token.end()
        if kind == "open" and text[pos - 1] == "[" and pos > no_run_before:
            run = _RUN_RE.match(text, pos - 1)
            if run is None:
                no_run_before = _RUN_CHARS_RE.match(text, pos).end()
            else:
                if after_value:
                    append(",")
                append(_fix_run(run.group(), commas_after_numbers))
                after_value = True
                trailing_comma = False
                pos = run.end()
                continue
        if kind == "scalar":  # `key = value` in one go, the common line of a configuration file
            if after_value:
                append(",")
            append(f'"{token.group("member")}":{token.group(kind)}')
            after_value = True
        elif kind == "key":
            if after_value:
                append(",")
            append(f'"{token.group(kind)}":')
            after_value = False
        elif kind == "close":
            if trailing_comma:
                pieces.pop()
            append(token.group(kind))
            after_value = True
        elif kind in ("string", "number", "literal"):
            if after_value:
                append(",")
            append(token.group(kind))
            after_value = True
        elif kind == "open":
            if after_value:
                append(",")
            append(token.group(kind))
            after_value = False
        elif kind == "comma":
            append(",")
            trailing_comma = after_value
            after_value = False
            continue
        elif kind == "equals":
            append(":")
            after_value = False
        elif kind == "raw":
            if after_value:
                append(",")
            append(json.dumps(token.group(kind)[3:-3]))
            after_value = True
        elif kind == "comment":
            continue
        else:  # end of text
            break
        trailing_comma = False
    if braceless:
        if trailing_comma:
            pieces.pop()
        append("}")
    return "".join(pieces)
