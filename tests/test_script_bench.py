"""`loligo bench script`: every measurement of the issue is in the result, ratios against the same run's baseline."""

from __future__ import annotations

import pytest
from script_helpers import CROWD_GAME, shipped_clips

from loligo.bench import script_bench


def test_the_benchmark_reports_calls_games_and_the_collector() -> None:
    result = script_bench.run(list(shipped_clips()), CROWD_GAME, characters=30, frames=5, calls=2000, repeats=1)
    cases = {(r["language"], r["case"]) for r in result["calls"]}
    for language in ("Lua", "Python"):
        for case in ("World.nop", "Unit.position", "1000 x Unit.set_position", "World.set_positions (1000)"):
            assert (language, case) in cases
    lupa = next(r for r in result["calls"] if r["case"] == "plain Python function (lupa alone)")
    assert lupa["vs_baseline"] == 1.0
    nop = next(r for r in result["calls"] if r["language"] == "Lua" and r["case"] == "World.nop")
    assert nop["vs_baseline"] == pytest.approx(nop["us"] / lupa["us"])
    assert [r["language"] for r in result["crowd"]] == ["Lua", "Python", "NumPy"]
    assert result["crowd"][2]["vs_numpy"] == 1.0
    assert all(r["script_ms_median"] > 0 and r["frame_ms_p99"] >= r["frame_ms_median"] for r in result["crowd"])
    assert [r["collector"] for r in result["gc"]] == [
        "automatic (LuaJIT's pacing)", "budget 32 KB per frame", "budget 64 KB per frame", "budget 256 KB per frame"
    ]  # fmt: skip
    assert all(r["cpu_ms_max"] >= r["cpu_ms_p99"] >= r["cpu_ms_median"] > 0 for r in result["gc"])
    assert set(result["meets_targets"]) == {"lua_call", "script_layer"}
