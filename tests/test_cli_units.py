"""Units on the command line, as a new user meets them: the round trip keeps the source's unit, lengths carry
theirs, implausible sizes are named, and every result says which unit it is in."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest
from cli_run import loligo
from conftest import DATA

CMU = "0.056444"  # metres per unit of the CMU-style BVH files
TEST2 = DATA / "bvh" / "pybvh_bvh_test2.bvh"


def _offsets(path) -> np.ndarray:
    return np.array([[float(v) for v in row.split()] for row in re.findall(r"OFFSET ([^\n]+)", path.read_text())])


@pytest.fixture(scope="module")
def compressed(tmp_path_factory) -> tuple:
    """TEST2 compressed as a CMU-style file (once: the slow step), and the table the command printed."""
    folder = tmp_path_factory.mktemp("cmu")
    table = loligo("compress", TEST2, "--unit", CMU, "-o", "t.lanim", cwd=folder).stdout
    return folder / "t.lanim", table


@pytest.fixture
def lanim(compressed, tmp_path) -> str:
    shutil.copy(compressed[0], tmp_path / "t.lanim")
    return "t.lanim"


def test_decompress_writes_the_source_unit_so_diff_of_the_round_trip_gives_the_true_error(tmp_path, lanim):
    loligo("decompress", "t.lanim", "-o", "t.bvh", cwd=tmp_path)
    # The numbers of the source (to the float32 of the bind pose): its unit, not centimetres.
    np.testing.assert_allclose(_offsets(tmp_path / "t.bvh")[:3], _offsets(TEST2)[:3], atol=1e-3)
    report = json.loads(loligo("diff", TEST2, "t.bvh", "--unit", CMU, "--json", cwd=tmp_path).stdout)
    assert report["max_error_m"] <= 1e-4
    # Another unit only when asked.
    loligo("decompress", "t.lanim", "-o", "cm.bvh", "--unit", "cm", cwd=tmp_path)
    np.testing.assert_allclose(_offsets(tmp_path / "cm.bvh")[:3], _offsets(TEST2)[:3] * 5.6444, atol=1e-2)


def test_diff_of_a_file_against_its_lanim_needs_no_unit_flag(tmp_path, lanim):
    done = loligo("diff", TEST2, "t.lanim", "--json", cwd=tmp_path)
    report = json.loads(done.stdout)
    assert report["reference_unit_m"] == float(CMU) and report["max_error_m"] <= 1e-4
    table = loligo("diff", TEST2, "t.lanim", cwd=tmp_path).stdout
    assert "units of 0.056444 m" in table and "t.lanim in m" in table


def test_a_length_without_its_unit_is_refused_by_every_command(tmp_path):
    for args in (("compress", TEST2, "--error", "1"), ("compress", TEST2, "--shell", "3"),
                 ("diff", TEST2, TEST2, "--shell", "3"), ("bench", "compression", "--error", "1")):  # fmt: skip
        done = loligo(*args, cwd=tmp_path, code=2)
        (line,) = done.stderr.strip().splitlines()
        assert "needs a unit: write" in line and "cm" in line and "Traceback" not in done.stderr
    assert list(tmp_path.iterdir()) == []
    # With its unit, the same length is accepted, whatever the command.
    figures = json.loads(loligo("compress", TEST2, "--error", "1mm", "--shell", "3cm", "--json", cwd=tmp_path).stdout)
    assert figures["error_bound_cm"] == 0.1 and figures["max_error_cm"] <= 0.1


def test_an_implausible_height_names_the_likely_unit(tmp_path):
    cmu = loligo("inspect", DATA / "bvh" / "12_01.bvh", "--json", cwd=tmp_path)
    (warning,) = cmu.stderr.strip().splitlines()
    assert "0.233 m tall" in warning and "--unit 0.056444" in warning
    fox = loligo("inspect", DATA / "gltf" / "Fox.glb", "--json", cwd=tmp_path).stderr
    assert "60.7 m tall" in fox and "--unit cm" in fox
    right = loligo("inspect", DATA / "bvh" / "12_01.bvh", "--unit", CMU, "--json", cwd=tmp_path)
    assert right.stderr == "" and json.loads(right.stdout)["clips"][0]["unit_m"] == float(CMU)


def test_every_result_says_its_unit(tmp_path, lanim, compressed):
    table = compressed[1]
    assert "│ unit" in table.replace("┃", "│") and "0.056444" in table
    stats = loligo("stats", "t.lanim", cwd=tmp_path).stdout
    assert "from pybvh_bvh_test2.bvh, bvh in units of 0.056444 m" in stats.replace("\n", " ")
    assert json.loads(loligo("stats", "t.lanim", "--json", cwd=tmp_path).stdout)["source_unit_m"] == float(CMU)
    written = loligo("decompress", "t.lanim", "-o", "t.bvh", cwd=tmp_path).stdout
    assert "unit units of 0.056444 m" in written


def test_the_bitsquid_profile_says_when_it_misses_the_bound(tmp_path):
    done = loligo("compress", TEST2, "--profile", "bitsquid", "--json", cwd=tmp_path, code=1)
    figures = json.loads(done.stdout)
    assert not figures["bound_met"] and figures["max_error_cm"] > figures["error_bound_cm"] == 0.01
    assert "bound missed" in done.stderr and "over the 0.01 cm asked" in done.stderr
    loligo("compress", TEST2, "--profile", "bitsquid", "--allow-miss", "--force", cwd=tmp_path, code=0)


def test_a_unit_map_gives_each_file_of_a_folder_its_unit(tmp_path):
    src = tmp_path / "mixed"
    (src / "cmu").mkdir(parents=True)
    (src / "cmu" / "walk.bvh").write_bytes(TEST2.read_bytes())
    (src / "other.bvh").write_bytes(TEST2.read_bytes())
    (tmp_path / "units.txt").write_text("# CMU captures\nmixed/cmu/*.bvh  0.056444\n*.bvh in\n")
    loligo("convert", "mixed", "-r", "--unit-map", "units.txt", "--to", "npz", "--output-dir", "out", "--quiet",
           cwd=tmp_path)  # fmt: skip
    from loligo.io import load_clip

    cmu, inches = load_clip(tmp_path / "out" / "cmu" / "walk.npz"), load_clip(tmp_path / "out" / "other.npz")
    np.testing.assert_allclose(cmu.translations, inches.translations * (0.056444 / 0.0254))
    (tmp_path / "bad.txt").write_text("*.bvh\n")
    done = loligo("convert", "mixed", "--unit-map", "bad.txt", "--to", "npz", cwd=tmp_path, code=2)
    assert done.stderr.strip() == "error: bad.txt: line 1: expected GLOB UNIT (e.g. '*.bvh cm')"
