"""The examples in the docstrings of the main public functions run and print what they say."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["loligo.anim.runtime.batch"]


@pytest.mark.parametrize("name", MODULES)
def test_the_docstring_examples_run(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0
    assert result.failed == 0
