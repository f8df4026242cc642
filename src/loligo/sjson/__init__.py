"""SJSON, the simplified JSON notation of the BitSquid engine: a strict, fast reader and an idiomatic writer.

``loads``/``load`` and ``dumps``/``dump`` mirror the ``json`` module. Every JSON document reads exactly as
``json.loads`` reads it; SJSON adds (the full grammar with the reasons is in ``docs/sjson.md``):

- The root may be an object without braces (``version = 1``); an empty document is an empty object.
- Keys may be bare: ``[A-Za-z_][A-Za-z0-9_-]*`` (``true`` too: a word followed by ``=`` or ``:`` is a key).
- ``=`` or ``:`` between key and value.
- Commas between members and between array elements are optional; one trailing comma before ``]``, ``}``
  or the end of a brace-less root is allowed. An empty slot is not: ``[,1]``, ``[1,,2]`` and ``[,]`` are errors.
- ``// line`` and ``/* block */`` comments wherever whitespace may be.
- ``\"\"\"raw\"\"\"`` strings: everything up to the next ``\"\"\"``, verbatim (no escapes, newlines kept).
- A leading byte order mark is ignored.

Everything else is JSON and as strict: whitespace is space, tab, CR, LF only; strings take the JSON escapes
(``\\uXXXX`` and surrogate pairs, as ``json``) and no raw control characters; numbers are JSON numbers (no
``01``, ``.5``, ``1.``, ``+1``, hex, NaN or Infinity) and integers may have any number of digits; the literals
are ``true false null``. A number or literal must not run into a letter, digit, ``_ - . +``.
Any invalid input raises :class:`SJSONDecodeError` (a ``ValueError`` and a :class:`loligo.errors.FormatError`)
naming the line and column; nesting depth is unlimited. This package does not import NumPy.
"""

from loligo.sjson.decoder import load, loads
from loligo.sjson.encoder import dump, dumps
from loligo.sjson.errors import SJSONDecodeError, SJSONEncodeError

__all__ = ["SJSONDecodeError", "SJSONEncodeError", "dump", "dumps", "load", "loads"]
