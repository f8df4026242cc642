"""Integers of any size to and from decimal digits.

Python refuses ``int(s)`` and ``str(n)`` beyond ``sys.get_int_max_str_digits()`` (4300 digits by default) as a
guard against slow quadratic conversions; SJSON promises integers of any size, so long ones are converted in
halves (each half under the limit) without touching the interpreter-wide setting.
"""

from __future__ import annotations


def int_from_digits(text: str) -> int:
    """The integer written as decimal ``text`` (optional leading '-'), of any length."""
    try:
        return int(text)
    except ValueError:
        pass
    if text[0] == "-":
        return -int_from_digits(text[1:])
    split = len(text) // 2
    low_digits = len(text) - split
    return int_from_digits(text[:split]) * 10**low_digits + int_from_digits(text[split:])


def int_to_digits(value: int) -> str:
    """The decimal digits of ``value`` (with '-' when negative), of any length."""
    try:
        return int.__repr__(value)
    except ValueError:
        pass
    if value < 0:
        return "-" + int_to_digits(-value)
    # Split by a power of ten of about half the number of digits (bit_length * log10(2) estimates the count).
    half = max(int(value.bit_length() * 0.30103) // 2, 1)
    high, low = divmod(value, 10**half)
    return int_to_digits(high) + int_to_digits(low).rjust(half, "0")
