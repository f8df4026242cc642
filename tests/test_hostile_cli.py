"""The commands on hostile and broken input, as real subprocesses: a one-line error with exit code 2 or a
result, never a traceback; file text printed as plain text; strict JSON; errors that name the user's files."""

from __future__ import annotations

import base64
import copy
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import DATA
from test_hostile_files import _chain_bvh
from test_io_gltf import synthetic


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "loligo", *args], capture_output=True, text=True, timeout=300)


def _one_line_error(result: subprocess.CompletedProcess[str], *fragments: str) -> str:
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def _strict_json(text: str) -> object:
    def refuse(name: str) -> None:
        raise AssertionError(f"{name} is not JSON")

    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def markup_bvh(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small real clip whose joints are renamed ``[/x]`` and ``[bold]``."""
    text = (DATA / "bvh" / "pybvh_bvh_test2.bvh").read_text()
    names = [line.split()[1] for line in text.splitlines() if line.split()[:1] in (["ROOT"], ["JOINT"])]
    text = text.replace(f"ROOT {names[0]}", "ROOT [/x]", 1).replace(f"JOINT {names[1]}\n", "JOINT [bold]\n", 1)
    path = tmp_path_factory.mktemp("markup") / "markup.bvh"
    path.write_text(text)
    return path


def test_names_that_look_like_markup_print_as_they_are(markup_bvh: Path) -> None:
    result = _run("inspect", str(markup_bvh))
    assert result.returncode == 0, result.stderr
    assert "[/x] #0" in result.stdout and "[bold] #1" in result.stdout
    result = _run("diff", str(markup_bvh), str(markup_bvh), "--unit", "cm")
    assert result.returncode == 0, result.stderr
    assert "[/x]" in result.stdout


def test_huge_finite_values_are_one_line_naming_the_file_and_bone(markup_bvh: Path, tmp_path: Path) -> None:
    lines = markup_bvh.read_text().splitlines()
    first_frame = next(i for i, line in enumerate(lines) if line.startswith("Frame Time")) + 1
    lines[first_frame] = " ".join(["1e300", *lines[first_frame].split()[1:]])
    path = tmp_path / "huge.bvh"
    path.write_text("\n".join(lines) + "\n")
    result = _run("compress", str(path), "-o", str(tmp_path / "huge.lanim"), "--unit", "cm")
    _one_line_error(result, str(path), "bone '[/x]'", "magnitudes up to")
    assert "Warning" not in result.stderr and not (tmp_path / "huge.lanim").exists()
    # inspect shows it all the same, and its JSON stays JSON (the height is beyond the float range: null).
    result = _run("inspect", "--json", str(path), "--unit", "m")
    assert result.returncode == 0, result.stderr
    summary = _strict_json(result.stdout)
    assert summary["clips"][0]["bones"] > 1


def test_lone_surrogates_in_names_are_one_line_errors(tmp_path: Path) -> None:
    doc, data = synthetic()
    doc = copy.deepcopy(doc)
    doc["buffers"][0]["uri"] = "data:application/gltf-buffer;base64," + base64.b64encode(data).decode()
    doc["nodes"][0]["name"] = "\ud800"
    path = tmp_path / "surrogate.gltf"
    path.write_text(json.dumps(doc))
    _one_line_error(_run("inspect", str(path)), str(path), "/nodes/0/name", "lone surrogate")
    _one_line_error(_run("convert", str(path), "-o", str(tmp_path / "out.bvh")), "lone surrogate")
    assert not (tmp_path / "out.bvh").exists()


def test_outputs_that_cannot_be_written_are_named_in_one_line(tmp_path: Path) -> None:
    clip = DATA / "bvh" / "pybvh_bvh_test2.bvh"
    lanim = tmp_path / "clip.lanim"
    missing = tmp_path / "no" / "such" / "clip.lanim"
    message = _one_line_error(_run("compress", str(clip), "-o", str(missing)), str(missing), "cannot write")
    assert ".tmp" not in message
    assert _run("compress", str(clip), "-o", str(lanim)).returncode == 0
    missing_bvh = tmp_path / "no" / "clip.bvh"
    _one_line_error(_run("decompress", str(lanim), "-o", str(missing_bvh)), str(missing_bvh), "No such file")
    # A directory where the output file goes (-o DIR is a folder to write into: see docs/cli.md).
    folder = tmp_path / "clip.bvh"
    folder.mkdir()
    result = _run("decompress", str(lanim), "--output-dir", str(tmp_path), "--to", "bvh", "--force")
    _one_line_error(result, str(folder), "it is a directory")
    assert list(folder.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["clip.bvh", "clip.lanim"]


def test_a_deep_chain_inspects_in_bounded_time_and_output(tmp_path: Path) -> None:
    path = _chain_bvh(tmp_path / "chain.bvh", 10_000)
    start = time.perf_counter()
    result = _run("inspect", str(path))
    assert result.returncode == 0, result.stderr
    assert time.perf_counter() - start < 60
    assert "... 9984 more bones below" in " ".join(result.stdout.split()) and len(result.stdout) < 200_000


def test_bench_memory_measures_inspect_and_compress_per_bone_sample() -> None:
    result = _run("bench", "memory", "--json")
    assert result.returncode == 0, result.stderr
    report = _strict_json(result.stdout)
    assert report["clip"] == "01_01" and report["bones"] == 31 and report["samples"] == 2752
    rows = {row["command"]: row for row in report["commands"]}
    assert set(rows) == {"inspect", "compress"}
    for row in rows.values():
        assert row["bone_samples"] == 2752 * 31 and row["peak_bytes"] >= row["baseline_bytes"] > 0
    # compress holds more per bone sample than inspect (raw and decoded clips, shell vertices)
    assert rows["compress"]["bytes_per_bone_sample"] > rows["inspect"]["bytes_per_bone_sample"]


def test_compressing_a_10000_level_chain_ends_in_bounded_time(tmp_path: Path) -> None:
    """Linear per tightening round, and no rounds once they stop helping: a result or one line, in minutes at
    most (it was hours: the levers walked every subtree, and all 40 rounds ran)."""
    path = _chain_bvh(tmp_path / "chain.bvh", 10_000)
    start = time.perf_counter()
    result = _run("compress", str(path), "-o", str(tmp_path / "chain.lanim"), "--unit", "cm")
    assert time.perf_counter() - start < 240
    if result.returncode != 0:
        _one_line_error(result, "could not reach an object-space error")
