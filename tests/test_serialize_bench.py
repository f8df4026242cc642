"""``loligo bench serialize``: runs end to end, checks its own round trips, and reports consistent figures."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from loligo.bench import serialize_bench
from loligo.cli.main import app


def test_bench_reports_exact_round_trips_and_consistent_ratios() -> None:
    result = serialize_bench.run(array_mb=0.25, values=2000, repeats=1)
    assert result["round_trips_exact"] is True
    assert result["array_bytes"] == 64 * 4096 and result["values"] == 2000
    a, s = result["arrays"], result["small"]
    # Ratios are derived from the timings (in another order of operations: approx, not ==).
    assert a["dumps_vs_copy"] == pytest.approx(a["dumps_seconds"] / a["copy_seconds"])
    assert a["loads_gb_per_s"] == pytest.approx(result["array_bytes"] / 1e9 / a["loads_seconds"])
    assert s["read_vs_struct"] == pytest.approx(s["read_ns"] / s["struct_read_ns"])
    assert all(v > 0 for v in (*a.values(), *s.values()))


def test_bench_command_prints_json() -> None:
    out = CliRunner().invoke(
        app, ["bench", "serialize", "--array-mb", "0.1", "--values", "100", "--repeats", "1", "--json"]
    )
    assert out.exit_code == 0, out.output
    result = json.loads(out.stdout)
    assert result["round_trips_exact"] is True and result["values"] == 100


def test_bench_command_prints_tables() -> None:
    out = CliRunner().invoke(app, ["bench", "serialize", "--array-mb", "0.1", "--values", "100", "--repeats", "1"])
    assert out.exit_code == 0, out.output
    assert "ns per value" in out.stdout and "np.save" in out.stdout and "round trips exact: True" in out.stdout
