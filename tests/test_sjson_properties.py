"""Property tests of loligo.sjson: round trips, plain JSON, the fast path against the exact parser, and hostile input."""

from __future__ import annotations

import json

from conftest import DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from json_values import same_value

from loligo import sjson
from loligo.sjson.parser import parse
from loligo.sjson.translate import to_json

FAST = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def json_values(huge_integers: bool) -> st.SearchStrategy:
    """Any JSON value; with ``huge_integers``, also integers beyond int()'s 4300-digit limit (json cannot write them)."""
    integers = st.integers()
    if huge_integers:
        integers |= st.integers(min_value=-(10**5000), max_value=10**5000)
    scalars = (
        st.none()
        | st.booleans()
        | integers
        | st.floats(allow_nan=False, allow_infinity=False)  # includes -0.0 and subnormals
        | st.text()  # hypothesis text has no surrogates
    )
    return st.recursive(
        scalars,
        lambda children: st.lists(children, max_size=20) | st.dictionaries(st.text(), children, max_size=8),
        max_leaves=60,
    )


@FAST
@given(json_values(huge_integers=True), st.sampled_from(["\t", 2, 0]), st.booleans())
def test_loads_of_dumps_is_the_value(value, indent, sort_keys):
    text = sjson.dumps(value, indent=indent, sort_keys=sort_keys)
    assert same_value(sjson.loads(text), value, ordered=not sort_keys)


@FAST
@given(json_values(huge_integers=False), st.sampled_from([None, 1, "\t"]), st.booleans())
def test_plain_json_reads_as_json_loads_reads_it(value, indent, ensure_ascii):
    text = json.dumps(value, indent=indent, ensure_ascii=ensure_ascii)
    expected = json.loads(text)
    assert same_value(sjson.loads(text), expected)
    # loads hands plain JSON to json itself; the SJSON paths must read it the same way.
    assert same_value(parse(text), expected)
    assert same_value(json.loads(to_json(text)), expected)


# Token soup: fragments of SJSON, valid and invalid, glued with or without whitespace and comments.
TOKENS = st.sampled_from(
    [
        "[", "]", "{", "}", ",", "=", ":", "1", "-2", "0", "01", "1.5", "2e3", "1E+2", ".5", "1.", "-", "+1", "e",
        "true", "false", "null", "nul", "truex", "a", "b-c", "_k", '"s"', '"a b"', '""', '"\\n"', '"\\u00e9"',
        '"\\ud83d\\ude00"', '"\\x"', '"""raw"""', '"""', '"', "/* c */", "//c\n", "/", "#", "\f", "NaN",
    ]
)  # fmt: skip
GLUE = st.sampled_from(["", "", " ", "\n", "\t", "\r\n", " " * 40, "\n\t" * 20])
REJECTED = object()
soup = st.lists(st.tuples(TOKENS, GLUE), max_size=30).map(lambda pairs: "".join(t + g for t, g in pairs))


@settings(max_examples=1500, deadline=None)
@given(soup)
def test_the_fast_path_agrees_with_the_exact_parser(text):
    try:
        expected = parse(text)
    except sjson.SJSONDecodeError:
        expected = REJECTED
    for commas_after_numbers in (False, True):
        json_text = to_json(text, commas_after_numbers)
        if json_text is None:
            continue
        try:
            fast = json.loads(json_text)
        except ValueError:
            continue
        assert expected is not REJECTED, f"fast path accepts what the parser rejects: {json_text!r}"
        assert same_value(fast, expected)
    try:
        assert same_value(sjson.loads(text), expected)
    except sjson.SJSONDecodeError:
        assert expected is REJECTED


@FAST
@given(st.text(alphabet=st.characters(codec="utf-8") | st.sampled_from('[]{},=:"/*\n -.0123456789eE'), max_size=80))
def test_random_text_gives_a_value_or_our_error(text):
    try:
        sjson.loads(text)
    except sjson.SJSONDecodeError as error:
        assert "\n" not in str(error) and error.lineno >= 1 and error.colno >= 1


@FAST
@given(st.binary(max_size=80))
def test_random_bytes_give_a_value_or_our_error(data):
    try:
        sjson.loads(data)
    except sjson.SJSONDecodeError as error:
        assert 0 <= error.pos <= len(data)


CLIP = (DATA / "acl" / "103_01.acl.sjson").read_text(encoding="utf-8")[:6000]


@FAST
@given(st.integers(0, len(CLIP)))
def test_truncated_clips_give_a_value_or_our_error(cut):
    try:
        sjson.loads(CLIP[:cut])
    except sjson.SJSONDecodeError as error:
        assert error.pos <= cut


@FAST
@given(
    st.lists(
        st.tuples(st.integers(0, len(CLIP) - 1), st.integers(0, 2), st.sampled_from('[]{},=:"/*\n -.0e\\x')),
        min_size=1,
        max_size=4,
    )
)
def test_edited_clips_give_a_value_or_our_error(edits):
    text = CLIP
    for where, how, char in edits:
        text = (
            text[:where] + char + text[where:],
            text[:where] + text[where + 1 :],
            text[:where] + char + text[where + 1 :],
        )[how]
    try:
        value = sjson.loads(text)
    except sjson.SJSONDecodeError:
        return
    assert same_value(value, parse(text))
