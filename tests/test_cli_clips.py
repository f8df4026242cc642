"""``loligo inspect``, ``convert`` and ``diff``: in-process through typer, and the real command for exit codes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import DATA, REFERENCE
from typer.testing import CliRunner

from loligo.cli.main import app
from loligo.io.acl import read_acl_clip, read_acl_tracks

ACL = DATA / "acl"
CLIP_104 = ACL / "104_30.acl.sjson"
DECODED_104 = REFERENCE / "acl-decoded" / "104_30.decoded.acl.sjson"
runner = CliRunner()


def run(*args: str) -> str:
    result = runner.invoke(app, [str(a) for a in args], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return result.stdout  # warnings go to stderr


def run_real(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "loligo", *map(str, args)], capture_output=True, text=True, timeout=120
    )


def test_inspect_shows_the_hierarchy_and_track_counts_of_104_30() -> None:
    out = run("inspect", CLIP_104)
    clip = read_acl_clip(CLIP_104)
    assert "44 bones" in out and "273" in out and "24 Hz" in out and "480,480 bytes" in out
    for name in clip.skeleton.names:
        assert f"{name} #{clip.skeleton.index(name)}" in out
    # lFoot hangs under lShin, five levels under the hip: the tree indents it deeper than the hip.
    lines = out.splitlines()
    depth = {n: next(len(ln) - len(ln.lstrip(" │├└─")) for ln in lines if f" {n} #" in ln) for n in ("hip", "lFoot")}
    assert depth["lFoot"] > depth["hip"]
    counts = clip.classify_tracks().counts()
    for sub in ("rotation", "translation", "scale"):
        row = next(ln.split() for ln in lines if ln.split()[:1] == [sub])
        assert row[1:] == [str(counts[sub][k]) for k in ("default", "constant", "animated")]
    assert "156.3 file units = 1.563 m" in out


def test_inspect_json_for_machines() -> None:
    summary = json.loads(run("inspect", CLIP_104, "--json"))
    (clip,) = summary["clips"]
    assert clip["bones"] == 44 and clip["samples"] == 273 and clip["sample_rate_hz"] == 24.0
    assert clip["sub_tracks"] == read_acl_clip(CLIP_104).classify_tracks().counts()
    assert clip["skeleton"][1] == {"name": "hip", "parent": "104_30"}
    assert clip["height_file_units"] == pytest.approx(156.3, abs=0.1) and clip["unit_m"] == 0.01
    in_mm = json.loads(run("inspect", CLIP_104, "--json", "--unit", "mm"))["clips"][0]
    assert in_mm["height_m"] == pytest.approx(clip["height_m"] / 10)


def test_inspect_track_lists() -> None:
    path = ACL / "track_list_vector4f.acl.sjson"
    summary = json.loads(run("inspect", path, "--json"))
    (tracks,) = summary["track_lists"]
    expect = read_acl_tracks(path)
    assert [t["type"] for t in tracks["tracks"]] == expect.types
    assert tracks["samples"] == 26 and tracks["constant_tracks"] == expect.count_constant()
    out = run("inspect", path)
    assert "track list" in out and all(name in out for name in expect.names)


def test_inspect_other_formats() -> None:
    (fox_walk,) = [
        c for c in json.loads(run("inspect", DATA / "gltf" / "Fox.glb", "--json"))["clips"] if c["name"] == "Walk"
    ]
    assert fox_walk["bones"] > 0
    bvh = json.loads(run("inspect", DATA / "bvh" / "01_01.bvh", "--json", "--unit", "0.056444"))["clips"][0]
    assert 1.0 < bvh["height_m"] < 2.2


def test_diff_reports_acl_error_worst_bones_first() -> None:
    summary = json.loads(run("diff", CLIP_104, DECODED_104, "--json"))
    assert summary["max_error_m"] * 100 == pytest.approx(0.0225232, rel=0.005)
    assert summary["worst_bone"]["name"] == "lFoot" and summary["worst_sample"]["time_s"] == pytest.approx(
        10.7917, abs=1e-4
    )
    errors = [b["max_error_m"] for b in summary["bones"]]
    assert errors == sorted(errors, reverse=True) and len(errors) == 44
    out = run("diff", CLIP_104, DECODED_104, "--top", "3", "--local")
    assert "max    0.022536 cm (lFoot at 10.7917 s, sample 259)" in out
    assert "rotation (deg)" in out and out.index("lFoot") < out.index("rFoot")
    # A larger shell moves the vertices further out: more error.
    wider = json.loads(run("diff", CLIP_104, DECODED_104, "--json", "--shell", "10cm"))
    assert wider["max_error_m"] > summary["max_error_m"]


def test_convert_round_trips(tmp_path: Path) -> None:
    mm = tmp_path / "104_30.acl.sjson"
    out = run("convert", CLIP_104, "-o", mm, "--out-unit", "mm")
    assert "44 bones, 273 samples at 24 Hz" in out
    assert "bind_translation = [ 0, 206.881" in mm.read_text()  # centimetres became millimetres
    same = json.loads(run("diff", CLIP_104, mm, "--candidate-unit", "mm", "--json"))
    assert same["max_error_m"] < 1e-12
    bvh = tmp_path / "104_30.bvh"
    run("convert", CLIP_104, "-o", bvh)
    assert json.loads(run("diff", CLIP_104, bvh, "--json"))["max_error_m"] < 1e-8


def test_bad_input_is_one_line_and_exit_code_2(tmp_path: Path) -> None:
    cases = [
        ("inspect", ACL / "format_reference.acl.sjson"),
        ("diff", CLIP_104, ACL / "49_15.acl.sjson"),
        ("convert", CLIP_104, "-o", tmp_path / "out.gltf"),
        ("convert", CLIP_104, "-o", tmp_path / "missing" / "out.acl.sjson"),
    ]
    for args in cases:
        result = run_real(*args)
        assert result.returncode == 2, result
        assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1, result.stderr
        assert "Traceback" not in result.stderr
    assert "line 212, column 10" in run_real(*cases[0]).stderr
    assert list(tmp_path.iterdir()) == []  # nothing written, nothing half-written


def test_help_explains_every_option() -> None:
    for command, options in {
        "inspect": ["--unit", "--rate", "--json", "--tree"],
        "convert": ["--unit", "--out-unit", "--rate", "--clip"],
        "diff": ["--shell", "--unit", "--candidate-unit", "--composition", "--local", "--top", "--json"],
    }.items():
        text = run(command, "--help")
        for option in options:
            assert option in text
