"""Strict equality of JSON values for the SJSON tests: types, -0.0 against 0.0 and key order all count."""

from __future__ import annotations

import math


def same_value(a: object, b: object, ordered: bool = True) -> bool:
    """Equal values of equal types all the way down, with -0.0 and 0.0 told apart (and dict order if ``ordered``)."""
    pending = [(a, b)]
    while pending:
        x, y = pending.pop()
        if type(x) is not type(y):
            return False
        if isinstance(x, dict):
            if (list(x) if ordered else set(x)) != (list(y) if ordered else set(y)):
                return False
            pending.extend((x[k], y[k]) for k in x)
        elif isinstance(x, list):
            if len(x) != len(y):
                return False
            pending.extend(zip(x, y, strict=True))
        elif isinstance(x, float):
            if x != y or math.copysign(1, x) != math.copysign(1, y):
                return False
        elif x != y:
            return False
    return True
