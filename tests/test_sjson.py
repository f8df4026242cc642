"""loligo.sjson: the grammar, the errors, files and the writer, on hand-written snippets and the real ACL clips."""

from __future__ import annotations

import io
import json
import math
import pickle
import subprocess
import sys
from collections import OrderedDict

import pytest
import sjson as pypi_sjson
from conftest import DATA

from loligo import sjson
from loligo.errors import FormatError, LoligoError
from loligo.sjson.parser import parse
from loligo.sjson.translate import to_json

ACL = DATA / "acl"
# format_reference.acl.sjson documents the format and is not valid SJSON itself (see the test about it).
SMALL_CLIPS = sorted(
    p for p in ACL.glob("*.acl.sjson") if p.stat().st_size < 300_000 and p.name != "format_reference.acl.sjson"
)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('ip = "127.0.0.1"\nport = 666', {"ip": "127.0.0.1", "port": 666}),  # the seed post's example
        ('{"ip": "127.0.0.1", "port": 666}', {"ip": "127.0.0.1", "port": 666}),
        ("a = 1, b = 2,", {"a": 1, "b": 2}),
        ("a: 1 b: 2", {"a": 1, "b": 2}),
        ('"quoted key" = 1 _x-y_2 = 2', {"quoted key": 1, "_x-y_2": 2}),
        ("true = 1 null = false", {"true": 1, "null": False}),
        ("a = [1 2, 3\n4]", {"a": [1, 2, 3, 4]}),
        ("a = [[1][2]-3]", {"a": [[1], [2], -3]}),
        ('a = [1"x"true{}[]null]', {"a": [1, "x", True, {}, [], None]}),
        ("a = [1, 2,] b = {c = 1,}", {"a": [1, 2], "b": {"c": 1}}),
        ("a = [\n\t[ 1.5, -0.0 ]\n\t[ 2e3, 1E-2 ]\n]", {"a": [[1.5, -0.0], [2000.0, 0.01]]}),
        ("a = { b = { c = [] } d = {} }", {"a": {"b": {"c": []}, "d": {}}}),
        ("// head\na /* why */ = /* not */ 1 // tail", {"a": 1}),
        ("a = [1 /* one */ 2 // two\n 3]", {"a": [1, 2, 3]}),
        ('s = """line 1\n  "line" \\n 2"""', {"s": 'line 1\n  "line" \\n 2'}),
        ('s = """"""', {"s": ""}),
        ('s = ["""a""" """b"""]', {"s": ["a", "b"]}),
        ('s = "\\u00e9\\ud83d\\ude00\\n\\"\\/"', {"s": 'é😀\n"/'}),
        ('s = "\\ud800"', {"s": "\ud800"}),  # a lone surrogate escape, as json keeps it
        ("", {}),
        (" // only a comment\n", {}),
        ("\ufeffa = 1", {"a": 1}),
        ("[1, 2]", [1, 2]),
        ('"text"', "text"),
        ("-12.5e-1", -1.25),
        ("a = 1 a = 2", {"a": 2}),  # duplicate keys: the last wins, like json
        # Long runs of whitespace and comments take linear time (a regex that backtracks into them would hang).
        (" " * 5000 + "[1]" + "\n" * 5000, [1]),
        ("//\n" * 5000 + "a" + " " * 5000 + "= 1" + " /**/" * 5000, {"a": 1}),
    ],
)
def test_grammar(text, expected):
    assert sjson.loads(text) == expected
    assert parse(text.replace("\ufeff", " ")) == expected  # the exact parser agrees (loads blanks the BOM)


@pytest.mark.parametrize(
    ("text", "line", "column", "message"),
    [
        ("a = [1,,2]", 1, 8, "expected a value or ']', found ','"),
        ("a = [,]", 1, 6, "expected a value or ']'"),
        ("a = {,}", 1, 6, "expected a key or '}'"),
        ("a = 1\nb", 2, 2, "expected '=' or ':' after the key, found end of document"),
        ("name 1", 1, 6, "expected '=' or ':' after the key, found '1'"),
        ("a = 1\n}", 2, 1, "expected ',', end of document or a key, found '}'"),
        ("a = hello", 1, 5, "expected a value, found 'hello' (strings need quotes)"),
        ("a = [1 2", 1, 9, "expected ',', ']' or a value, found end of document"),
        ("{\n  a = 1\n", 3, 1, "expected ',', '}' or a key, found end of document"),
        ("[1] [2]", 1, 5, "expected end of document, found '['"),
        ("a = 01", 1, 5, "invalid number '01'"),
        ("a = .5", 1, 5, "invalid number '.5'"),
        ("a = 1.", 1, 5, "invalid number '1.'"),
        ("a = +1", 1, 5, "invalid number '+1'"),
        ("a = 0x1F", 1, 5, "invalid number '0x1F'"),
        ("a = -", 1, 5, "invalid number '-'"),
        ("a = 1true", 1, 5, "invalid number '1true'"),
        ("a = NaN", 1, 5, "expected a value, found 'NaN'"),
        ("a = -Infinity", 1, 5, "invalid number '-Infinity'"),
        ("a = truex", 1, 5, "expected a value, found 'truex'"),
        ('a = "x\\q"', 1, 7, "invalid escape"),
        ('a = "\\u12G4"', 1, 7, "invalid \\u escape"),
        ('a = "line\nbreak"', 1, 10, "control character in a string"),
        ('a = "open', 1, 5, "unterminated string"),
        ('a = """open', 1, 5, "unterminated raw string"),
        ("a = 1 /* open", 1, 7, "unterminated comment"),
        ("a = 1 / 2", 1, 7, "expected '//' or '/*'"),
        ("a =\f1", 1, 4, "expected a value, found '\\x0c'"),
        ("a = [1 \u00a02]", 1, 8, "found '\\xa0'"),
        (" " * 5000 + "a" + " " * 5000 + "[", 1, 10002, "expected '=' or ':' after the key, found '['"),
    ],
)
def test_errors_name_the_place_and_what_was_expected(text, line, column, message):
    with pytest.raises(sjson.SJSONDecodeError) as caught:
        sjson.loads(text)
    error = caught.value
    assert (error.lineno, error.colno) == (line, column)
    assert message in error.msg
    assert str(error) == f"<string>: line {line}, column {column}: {error.msg}"
    assert "\n" not in str(error)
    assert error.doc == text and text.count("\n", 0, error.pos) == line - 1


def test_the_error_is_a_value_error_and_the_library_format_error():
    with pytest.raises(sjson.SJSONDecodeError) as caught:
        sjson.loads("a = ", source="config.sjson")
    assert isinstance(caught.value, ValueError)
    assert isinstance(caught.value, FormatError) and isinstance(caught.value, LoligoError)
    assert str(caught.value).startswith("config.sjson: line 1, column 5: expected a value")


def test_errors_survive_pickling():  # they cross process pools in batch jobs
    with pytest.raises(sjson.SJSONDecodeError) as decode:
        sjson.loads("a = [1,,2]", source="x.sjson")
    with pytest.raises(sjson.SJSONEncodeError) as encode:
        sjson.dumps({"a": math.nan})
    for error in (decode.value, encode.value):
        copy = pickle.loads(pickle.dumps(error))
        assert type(copy) is type(error) and str(copy) == str(error) and vars(copy) == vars(error)


def test_object_pairs_hook_sees_every_object_with_duplicates_in_order():
    seen = []

    def hook(pairs):
        seen.append(pairs)
        return OrderedDict(pairs)

    value = sjson.loads("b = 1 a = { x = 1 x = 2 } b = 3", object_pairs_hook=hook)
    assert seen == [[("x", 1), ("x", 2)], [("b", 1), ("a", OrderedDict(x=2)), ("b", 3)]]
    assert isinstance(value, OrderedDict) and list(value) == ["b", "a"]
    assert sjson.loads("", object_pairs_hook=hook) == OrderedDict()


def test_100000_nested_brackets_parse_without_recursion():
    depth = 100_000
    value = sjson.loads("a = " + "[" * depth + "]" * depth)["a"]
    levels = 0
    while value:
        (value,) = value
        levels += 1
    assert levels == depth - 1
    nested = sjson.loads("{a=" * depth + "1" + "}" * depth)
    for _ in range(depth):
        nested = nested["a"]
    assert nested == 1
    with pytest.raises(sjson.SJSONDecodeError, match="found end of document"):
        sjson.loads("[" * depth)


def test_integers_of_any_size():
    digits = "9" * 5000  # beyond int()'s default 4300-digit limit
    expected = 10**5000 - 1
    assert sjson.loads(f"a = [{digits}, -{digits}]") == {"a": [expected, -expected]}
    assert sjson.loads(sjson.dumps({"big": [expected, -expected]})) == {"big": [expected, -expected]}


def test_load_reads_text_and_binary_files_and_names_them(tmp_path):
    path = tmp_path / "settings.sjson"
    path.write_bytes(b'\xef\xbb\xbfname = "caf\xc3\xa9"\n')
    with open(path, "rb") as fp:
        assert sjson.load(fp) == {"name": "café"}
    with open(path, encoding="utf-8") as fp:
        assert sjson.load(fp) == {"name": "café"}
    path.write_bytes(b"a = 1\nb = [\n  2, 3 ]\nc = = 4\n")
    with open(path, "rb") as fp, pytest.raises(sjson.SJSONDecodeError) as caught:
        sjson.load(fp)
    assert str(caught.value) == f"{path}: line 4, column 5: expected a value, found '='"
    assert sjson.load(io.StringIO("a = 1")) == {"a": 1}
    with pytest.raises(sjson.SJSONDecodeError, match="^<stream>: "):
        sjson.load(io.StringIO("a ="))


def test_invalid_utf8_is_reported_with_its_byte_offset(tmp_path):
    path = tmp_path / "bad.sjson"
    path.write_bytes(b'a = 1\nname = "caf\xc3\xa9 \xff"\n')
    with open(path, "rb") as fp, pytest.raises(sjson.SJSONDecodeError) as caught:
        sjson.load(fp)
    error = caught.value
    assert error.pos == 20 and (error.lineno, error.colno) == (2, 14)
    assert "invalid UTF-8 byte 0xff at byte offset 20" in str(error)


@pytest.mark.parametrize("path", SMALL_CLIPS, ids=lambda p: p.name)
def test_acl_clips_read_as_the_pypi_peer_reads_them(path):
    text = path.read_text(encoding="utf-8")
    value = sjson.loads(text)
    assert value == pypi_sjson.loads(text)
    assert value == parse(text)
    assert value["version"] >= 1 and isinstance(value["tracks"] if "tracks" in value else value["bones"], list)


def test_acl_format_reference_is_refused_where_it_writes_a_bare_word_value():
    # "type = float4f": ACL's own clips write "float4f" in quotes; the PyPI peer refuses the same place.
    with open(ACL / "format_reference.acl.sjson", "rb") as fp, pytest.raises(sjson.SJSONDecodeError) as caught:
        sjson.load(fp)
    assert (caught.value.lineno, caught.value.colno) == (212, 10)
    assert str(caught.value).endswith(
        "format_reference.acl.sjson: line 212, column 10: expected a value, found 'float4f' (strings need quotes)"
    )
    fixed = (ACL / "format_reference.acl.sjson").read_text().replace("= float4f", '= "float4f"')
    assert sjson.loads(fixed)["tracks"][0]["type"] == "float4f"


def test_the_largest_acl_clip_takes_the_fast_path_and_matches_the_exact_parser():
    text = (ACL / "104_30.acl.sjson").read_text(encoding="utf-8")
    fast = json.loads(to_json(text, commas_after_numbers=False))
    assert fast == parse(text) == sjson.loads(text)
    assert len(fast["tracks"]) == len(fast["bones"]) == 44
    assert all(len(sample) == 4 for track in fast["tracks"] for sample in track["rotations"])


# The writer


def test_dumps_writes_idiomatic_sjson():
    value = {
        "version": 1,
        "clip": {"name": "49_15", "rate": 24.0, "enabled": True, "notes": None},
        "quat": [-0.7071067811865475, -0.0, 0.0, 0.7071067811865476],
        "samples": [[1, 2], [3, 4]],
        "long": list(range(17)),
        "mixed": [1, "a"],
        "not bare": {"9lives": "x", "a.b": 'quote " and \\ and \n'},
        "empty": [{}, []],
    }
    text = sjson.dumps(value)
    assert text == (
        "version = 1\n"
        "clip = {\n"
        '\tname = "49_15"\n'
        "\trate = 24.0\n"
        "\tenabled = true\n"
        "\tnotes = null\n"
        "}\n"
        "quat = [ -0.7071067811865475, -0.0, 0.0, 0.7071067811865476 ]\n"
        "samples = [\n"
        "\t[ 1, 2 ]\n"
        "\t[ 3, 4 ]\n"
        "]\n"
        "long = [\n" + "".join(f"\t{i}\n" for i in range(17)) + "]\n"
        "mixed = [\n"
        "\t1\n"
        '\t"a"\n'
        "]\n"
        '"not bare" = {\n'
        '\t"9lives" = "x"\n'
        '\t"a.b" = "quote \\" and \\\\ and \\n"\n'
        "}\n"
        "empty = [\n"
        "\t{}\n"
        "\t[]\n"
        "]\n"
    )
    assert sjson.loads(text) == value
    assert pypi_sjson.loads(text) == value  # another SJSON reader agrees


def test_dumps_options():
    value = {"b": {"y": 1, "x": [True]}, "a": 2, 3: "int key", None: "none key"}
    text = sjson.dumps(value, indent=2, sort_keys=True)
    assert text == '"3" = "int key"\na = 2\nb = {\n  x = [\n    true\n  ]\n  y = 1\n}\nnull = "none key"\n'
    assert sjson.dumps({}) == "" and sjson.loads("") == {}
    assert sjson.dumps([1, 2]) == "[ 1, 2 ]\n"
    assert sjson.dumps("x") == '"x"\n' and sjson.loads(sjson.dumps("x")) == "x"
    assert sjson.loads(sjson.dumps([{"a": [{}]}, "b"])) == [{"a": [{}]}, "b"]
    assert sjson.dumps({"t": (1.5, 2)}) == "t = [ 1.5, 2 ]\n"
    assert sjson.dumps({"s": "é\ud800"}) == 's = "\\u00e9\\ud800"\n'  # a lone surrogate: escaped, never raw
    buffer = io.StringIO()
    sjson.dump({"a": [1]}, buffer)
    assert buffer.getvalue() == "a = [ 1 ]\n"


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_and_infinity_are_refused_unless_allowed(bad):
    with pytest.raises(sjson.SJSONEncodeError, match=r"^at /bones/1/scale: .*allow_nan=True") as caught:
        sjson.dumps({"bones": [{}, {"scale": [1.0, bad]}]})
    assert isinstance(caught.value, LoligoError) and isinstance(caught.value, ValueError)
    assert sjson.dumps({"x": bad}, allow_nan=True) == f"x = {json.dumps(bad)}\n"
    with pytest.raises(sjson.SJSONDecodeError):
        sjson.loads(sjson.dumps({"x": bad}, allow_nan=True))


def test_values_that_cannot_be_written():
    loop: list = []
    loop.append({"again": loop})
    with pytest.raises(sjson.SJSONEncodeError, match="^at /0/again: circular reference"):
        sjson.dumps(loop)
    with pytest.raises(TypeError, match="^at /a: a set cannot be written"):
        sjson.dumps({"a": {1}})
    with pytest.raises(TypeError, match="keys must be"):
        sjson.dumps({(1, 2): 1})


def test_dumps_writes_deep_values_without_recursion():
    depth = 3_000  # far beyond the recursion limit; the indented text grows with the square of the depth
    value: list = []
    for _ in range(depth - 1):
        value = [value]
    text = sjson.dumps({"a": value})
    assert text.count("[") == depth and "\n" + "\t" * (depth - 1) + "[]\n" in text and text.endswith("\t\t]\n\t]\n]\n")
    value = sjson.loads(text)["a"]
    levels = 0
    while value:
        (value,) = value
        levels += 1
    assert levels == depth - 1


@pytest.mark.parametrize("path", SMALL_CLIPS[:4], ids=lambda p: p.name)
def test_acl_clips_round_trip_through_the_writer(path):
    value = sjson.loads(path.read_text(encoding="utf-8"))
    text = sjson.dumps(value)
    assert sjson.loads(text) == value
    assert "\tname = " in text and "rotations = [\n" in text


def test_the_package_does_not_import_numpy():
    code = "import sys, loligo.sjson; print('numpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout == "False\n"


def test_bench_command_prints_one_json_object(tmp_path):
    from typer.testing import CliRunner

    from loligo.cli.main import app

    clip = ACL / "82_01.acl.sjson"
    result = CliRunner().invoke(app, ["bench", "sjson", str(clip), "--repeats", "1", "--peer-repeats", "1", "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    (row,) = report["rows"]
    assert row["file"] == clip.name and row["mb"] == clip.stat().st_size / 1e6
    assert row["loligo_mb_s"] > 0 and row["json_mb_s"] > 0 and row["peer_mb_s"] > 0 and row["speedup_vs_peer"] > 0
    missing = CliRunner().invoke(app, ["bench", "sjson", str(tmp_path / "none.sjson")])
    assert missing.exit_code == 2 and "no such file" in missing.output
