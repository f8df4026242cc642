"""The API reference of the script interface, generated from the declaration (``docs/script-api.md``).

Regenerate it with ``python -m loligo.script.reference > docs/script-api.md``; a test checks it is current.
"""

from __future__ import annotations

from loligo.script import declaration as decl
from loligo.script.calls import spread_names


def _signature(f: decl.Function) -> str:
    params = ", ".join(f"{p.name}: {p.type.name}" for p in f.params)
    returns = ", ".join(t.name for t in f.returns) or "nothing"
    return f"{f.qualified}({params}) -> {returns}"


def _call(f: decl.Function) -> str:
    args = ", ".join(n for p in f.params for n in spread_names(p))
    # Only spread results are spelled out: they are the several values a call returns.
    spread = [t for t in f.returns if t.width > 1]
    results = ", ".join("xyzw"[: spread[0].width]) if spread else ""
    return f"{results + ' = ' if results else ''}{f.qualified}({args})"


def reference_markdown() -> str:
    """The whole reference as Markdown."""
    lines = [
        "# Script API reference",
        "",
        "Generated from `loligo.script.declaration` (`python -m loligo.script.reference > docs/script-api.md`);",
        "how to write a game: docs/scripting.md. The same functions, with the same arguments, exist in Lua (global",
        "tables) and in Python (`from loligo.script.api import World, Unit, ...`). A `Vector3` is passed as three",
        "numbers and returned as three values (a tuple in Python); a `Quaternion` as four.",
        "",
        "| type | what crosses |",
        "|---|---|",
    ]
    lines += [f"| `{t.name}` | {t.doc}{f' ({t.width} numbers)' if t.width > 1 else ''} |" for t in decl.TYPES]
    for m in decl.MODULES:
        lines += ["", f"## {m.name}", "", m.doc, ""]
        for f in m.functions:
            how = " (a field: Lua reads it through the FFI)" if f.field else ""
            lines += [f"- `{_signature(f)}`{how}  ", f"  `{_call(f)}`: {f.doc}"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(reference_markdown(), end="")
