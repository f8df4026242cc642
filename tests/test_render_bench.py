"""`loligo bench render`: the baseline draws the same display list as the renderer, and the command reports
every pass for both crowds, the baseline row first, and the GL demo frame rate."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from loligo.bench import render_bench
from loligo.cli.main import app
from loligo.data import compiled_clips
from loligo.engine import World
from loligo.engine.crowd import populate
from loligo.render import Renderer


def test_the_baseline_builds_the_renderers_display_list() -> None:
    with World(compiled_clips(), 2) as world:
        populate(world, 60)
        world.frame(0.3)
        with Renderer(world, "null") as renderer:
            renderer.render_frame()
            *seconds, packed, runs = render_bench.baseline_frame(renderer)
            assert all(s >= 0 for s in seconds)
            assert len(packed) == len(renderer.last.instances) - 1  # all but the ground
            assert render_bench._same_as_baseline(renderer, packed, runs)


def test_bench_render_reports_both_crowds_and_the_gl_frame_rate() -> None:
    args = ["bench", "render", "--characters", "30", "--bones", "2000", "--frames", "4", "--block", "2"]
    done = CliRunner().invoke(app, [*args, "--gl-frames", "1", "--size", "160x90", "--json"])
    assert done.exit_code == 0, done.output
    result = json.loads(done.output)
    first, second = result["crowds"]
    assert first["characters"] == 30 and second["bones"] >= 1500
    for case in (first, second):
        assert case["outputs_match"]
        assert [r["threads"] for r in case["runs"]] == ["baseline", 1, 2]
        for row in case["runs"]:
            assert row["front_end_ms"] > 0 and row["speedup"] > 0
            assert row["gather_ms"] + row["merge_sort_ms"] + row["build_ms"] <= 1.5 * row["front_end_ms"] + 1.0
    assert result["gl"]["fps"] > 0 and result["gl"]["size"] == [160, 90]
    table = CliRunner().invoke(app, [*args, "--gl-frames", "0"], env={"COLUMNS": "160"})
    assert table.exit_code == 0, table.output
    assert "baseline" in table.output and "merge-n-sort ms" in table.output and "the target" in table.output
