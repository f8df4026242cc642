"""loligo.sjson against JSONTestSuite: JSON documents read exactly as json.loads reads them, invalid ones are rejected
unless they are valid SJSON (each such exception is listed below with its reason)."""

from __future__ import annotations

import json

import pytest
from conftest import DATA
from json_values import same_value

from loligo import sjson
from loligo.sjson.parser import parse
from loligo.sjson.translate import to_json

SUITE = DATA / "JSONTestSuite" / "test_parsing"
CASES = sorted(SUITE.glob("*.json"))

# n_ documents that are valid SJSON, with the rule that makes them so.
VALID_SJSON = {
    "n_array_1_true_without_comma.json": "commas between array elements are optional",
    "n_array_inner_array_no_comma.json": "commas between array elements are optional",
    "n_array_extra_comma.json": "one trailing comma before ']' is allowed",
    "n_array_number_and_comma.json": "one trailing comma before ']' is allowed",
    "n_object_trailing_comma.json": "one trailing comma before '}' is allowed",
    "n_object_unquoted_key.json": "keys may be bare identifiers",
    "n_object_repeated_null_null.json": "keys may be bare identifiers, 'null' too (a word before ':' is a key)",
    "n_object_trailing_comment.json": "/* */ comments may stand wherever whitespace may",
    "n_object_trailing_comment_slash_open.json": "// comments run to the end of the line (or of the text)",
    "n_structure_object_with_comment.json": "/* */ comments may stand wherever whitespace may",
    "n_structure_no_data.json": "an empty document is an empty brace-less root object",
    "n_single_space.json": "an empty document is an empty brace-less root object",
    "n_structure_UTF8_BOM_no_data.json": "a leading byte order mark is ignored, and the rest is empty",
}


def test_the_suite_is_complete():
    kinds = [path.name[0] for path in CASES]
    assert (kinds.count("y"), kinds.count("n"), kinds.count("i")) == (95, 188, 35)
    assert set(VALID_SJSON) <= {path.name for path in CASES}


@pytest.mark.parametrize("path", [p for p in CASES if p.name.startswith("y_")], ids=lambda p: p.name)
def test_accepted_documents_read_as_json_reads_them(path):
    data = path.read_bytes()
    expected = json.loads(data)
    assert same_value(sjson.loads(data), expected)
    # loads hands plain JSON to json itself; the SJSON paths must read it the same way.
    text = data.decode("utf-8")
    assert same_value(parse(text), expected)
    json_text = to_json(text)
    assert json_text is not None and same_value(json.loads(json_text), expected)


@pytest.mark.parametrize("path", [p for p in CASES if p.name.startswith("n_")], ids=lambda p: p.name)
def test_invalid_documents_are_rejected_unless_valid_sjson(path):
    data = path.read_bytes()
    if path.name in VALID_SJSON:
        sjson.loads(data)
        return
    with pytest.raises(sjson.SJSONDecodeError) as caught:
        sjson.loads(data)
    error = caught.value
    assert "\n" not in str(error) and "expected" in str(error)
    assert error.lineno >= 1 and error.colno >= 1 and 0 <= error.pos <= len(data)


@pytest.mark.parametrize("path", [p for p in CASES if p.name.startswith("i_")], ids=lambda p: p.name)
def test_implementation_defined_documents_give_a_value_or_our_error(path):
    data = path.read_bytes()
    try:
        value = sjson.loads(data)
    except sjson.SJSONDecodeError:
        # Only text that is not UTF-8 (or starts with a UTF-16 BOM) is refused; json would guess an encoding.
        with pytest.raises(UnicodeDecodeError):
            data.decode("utf-8")
        return
    expected = json.loads(data.decode("utf-8").removeprefix("\ufeff"))
    assert same_value(value, expected)
