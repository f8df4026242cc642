"""Units on the command line, as a new user meets them: the round trip keeps the source's unit, lengths carry
theirs, implausible sizes are named, and every result says which unit it is in."""

from __future__ import annotations

import json
import re

import numpy as np
from cli_run import loligo
from conftest import DATA

CMU = "0.056444"  # metres per unit of the CMU-style BVH files
TEST2 = DATA / "bvh" / "pybvh_bvh_test2.bvh"


def _offsets(path) -> np.ndarray:
    return np.array([[float(v) for v in row.split()] for row in re.findall(r"OFFSET ([^\n]+)", path.read_text())])


def test_decompress_writes_the_source_unit_so_diff_of_the_round_trip_gives_the_true_error(tmp_path):
    loligo("compress", TEST2, "--unit", CMU, "-o", "t.lanim", cwd=tmp_path)
    loligo("decompress", "t.lanim", "-o", "t.bvh", cwd=tmp_path)
    # The numbers of the source (to the float32 of the bind pose): its unit, not centimetres.
    np.testing.assert_allclose(_offsets(tmp_path / "t.bvh")[:3], _offsets(TEST2)[:3], atol=1e-3)
    report = json.loads(loligo("diff", TEST2, "t.bvh", "--unit", CMU, "--json", cwd=tmp_path).stdout)
    assert report["max_error_m"] <= 1e-4
    # Another unit only when asked.
    loligo("decompress", "t.lanim", "-o", "cm.bvh", "--unit", "cm", cwd=tmp_path)
    np.testing.assert_allclose(_offsets(tmp_path / "cm.bvh")[:3], _offsets(TEST2)[:3] * 5.6444, atol=1e-2)
