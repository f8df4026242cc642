"""``loligo bench runtime`` runs end to end on a small crowd and reports what the issue asks for."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from loligo.cli.main import app

KEYS = ("bones", "ns_per_bone_1_thread", "ms_per_frame_2_threads", "ns_per_bone_seek", "numpy_baseline_ns_per_bone")


def test_bench_runtime_json_has_the_figures_of_the_issue():
    result = CliRunner().invoke(
        app, ["bench", "runtime", "--bones", "400", "--repeats", "1", "--frames", "2", "--no-compile-time", "--json"]
    )
    assert result.exit_code == 0, result.output
    figures = json.loads(result.stdout.strip().splitlines()[-1])
    assert figures["bones"] >= 400 and figures["instances"] >= 400 // 44
    for key in KEYS:
        assert figures[key] > 0, key
    assert figures["stream_bytes_per_frame_per_instance"] > 0
    assert figures["state_bytes_per_instance"] > figures["window_bytes_per_frame_per_instance"] / 2
    assert set(figures["targets_met"]) == {"ns_per_bone_1_thread", "ms_per_frame_2_threads", "speedup_vs_numpy"}
