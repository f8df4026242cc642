"""The job-system benchmark: its Numba kernel is right, fans out over threads unchanged, and the command reports."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from loligo.bench.jobs_bench import make_inputs, run, spin_quaternions
from loligo.cli.main import app
from loligo.jobs import JobSystem
from loligo.math.quat import quat_mul, quat_normalize


def test_kernel_matches_the_numpy_quaternion_product():
    q, step = make_inputs(500, seed=3)
    out = np.full_like(q, np.nan)
    spin_quaternions(q, step, 7, out, 0, len(q))
    expected = q
    for _ in range(7):
        expected = quat_normalize(quat_mul(expected, step))
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)


def test_kernel_writes_only_its_range():
    q, step = make_inputs(100)
    out = np.zeros_like(q)
    spin_quaternions(q, step, 3, out, 40, 60)
    assert np.all(out[:40] == 0) and np.all(out[60:] == 0)
    np.testing.assert_allclose(np.linalg.norm(out[40:60], axis=1), 1.0)


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_parallel_for_over_the_nogil_kernel_gives_the_single_call_result(threads):
    q, step = make_inputs(10_000, seed=1)
    direct = np.empty_like(q)
    spin_quaternions(q, step, 5, direct, 0, len(q))
    out = np.full_like(q, np.nan)
    with JobSystem(threads) as js:
        js.parallel_for(len(q), lambda start, stop: spin_quaternions(q, step, 5, out, start, stop), grain=333)
    assert np.array_equal(out, direct)


def test_run_reports_consistent_figures():
    result = run(elements=4000, steps=4, repeats=2, thread_counts=(1, 2), empty_jobs=300)
    assert result["outputs_match"] is True
    runs = result["runs"]
    assert [row["threads"] for row in runs] == [1, 2]
    assert runs[0]["speedup"] == 1.0
    assert runs[1]["speedup"] == pytest.approx(runs[0]["seconds"] / runs[1]["seconds"])
    for row in runs:
        assert row["seconds"] > 0 and row["overhead_us_per_job"] > 0


def test_bench_jobs_command_prints_json_and_a_table():
    args = ["bench", "jobs", "--elements", "3000", "--steps", "2", "--repeats", "1", "--empty-jobs", "200"]
    result = CliRunner().invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["elements"] == 3000 and report["steps"] == 2
    assert [row["threads"] for row in report["runs"]] == [1, 2]
    assert set(report["runs"][1]) == {"threads", "seconds", "speedup", "overhead_us_per_job"}

    result = CliRunner().invoke(app, [*args, "-t", "1", "-t", "3"])
    assert result.exit_code == 0, result.output
    assert "speed-up" in result.stdout and "us per empty job" in result.stdout
    rows = [line for line in result.stdout.splitlines() if line.startswith("│")]
    assert [row.split("│")[1].strip() for row in rows] == ["1", "3"]
