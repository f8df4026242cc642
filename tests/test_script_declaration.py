"""The one declaration: every function implemented with the arguments it declares, the docs generated from it."""

from __future__ import annotations

import inspect

from script_helpers import ROOT

from loligo.script import declaration as decl
from loligo.script.calls import spread_names
from loligo.script.engine import ScriptEngine
from loligo.script.reference import reference_markdown


def test_every_function_has_an_engine_method_taking_its_spread_arguments_or_a_field() -> None:
    for f in decl.functions():
        if f.impl:
            params = list(inspect.signature(getattr(ScriptEngine, f.impl)).parameters)[1:]
            assert len(params) == sum(len(spread_names(p)) for p in f.params), f.qualified
        elif f.field:
            assert f.params[0].type is decl.UNIT and len(f.params) == (1 if f.returns else 2), f.qualified
        else:
            assert f.returns == (decl.BUFFER,), f.qualified  # the only native function: a buffer constructor
    names = [f.qualified for f in decl.functions()]
    assert len(names) == len(set(names))


def test_the_api_reference_in_docs_is_generated_from_the_declaration() -> None:
    page = (ROOT / "docs" / "script-api.md").read_text()
    assert page == reference_markdown(), "regenerate: python -m loligo.script.reference > docs/script-api.md"
    for m in decl.MODULES:
        assert f"\n## {m.name}\n" in page
