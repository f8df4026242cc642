"""`loligo demo --gameplay` and `loligo bench gameplay` end to end: the table's gameplay rows, the JSON objects,
the profiler trace's island jobs and counters, and bad options."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from loligo.profiler.chrome_trace import load_chrome_trace


def _loligo(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "loligo", *args], capture_output=True, text=True, env=env, timeout=300)


@pytest.mark.parametrize("handlers", ["numba", "lua"])
def test_demo_gameplay_json_and_trace(env: dict[str, str], tmp_path, handlers: str) -> None:
    trace = tmp_path / "run.json"
    done = _loligo(env, "demo", "--gameplay", "--gameplay-handlers", handlers, "--characters", "200", "--frames",
                   "30", "--threads", "2", "--json", "--profile", str(trace))  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["frames"] == 30 and result["handlers"] == handlers
    assert result["gameplay_ms_median"] > 0 and result["islands_median"] >= 1 and result["events_median"] > 0
    assert 0 < result["largest_share_median"] <= 1 and result["pickups"] == result["effects"] > 0
    events = load_chrome_trace(trace)
    names = {e["name"] for e in events if e.get("ph") == "X"}
    assert {"Gameplay::update", "Gameplay::islands", "Gameplay::events", "Gameplay::commands"} <= names
    assert any(n.startswith("gameplay_islands[") for n in names)
    counters = {e["name"] for e in events if e.get("ph") == "C"}
    assert {"islands", "largest_island_share"} <= counters


def test_demo_gameplay_table_and_bad_handlers(env: dict[str, str]) -> None:
    done = _loligo(env, "demo", "--gameplay", "--characters", "100", "--frames", "10")
    assert done.returncode == 0, done.stderr
    for row in ("gameplay_ms, median (numba handlers)", "islands per frame, median", "largest island's share"):
        assert row in done.stdout
    bad = _loligo(env, "demo", "--gameplay", "--gameplay-handlers", "python")
    assert bad.returncode == 2 and "python" in bad.stderr and "Traceback" not in bad.stderr


def test_bench_gameplay_json(env: dict[str, str]) -> None:
    done = _loligo(env, "bench", "gameplay", "--characters", "100", "--frames", "4", "--block", "2", "--repeats",
                   "3", "--json")  # fmt: skip
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert [b["events"] for b in result["build"]] == [10_000, 100_000]
    assert all(b["cpu_ms"] > 0 and b["islands"] >= 1 for b in result["build"])
    scenes = {(r["scene"], r["handlers"], r["threads"]) for r in result["scenes"]}
    assert len(scenes) == 5 * 2 * 2
    island = [r for r in result["scenes"] if r["scene"] == "player island"]
    remedied = [r for r in result["scenes"] if r["scene"] in ("player global", "player commutes")]
    assert min(r["largest_share"] for r in island) > max(r["largest_share"] for r in remedied)
    assert all(r["threads"] != 1 or r["speedup"] == 1.0 for r in result["scenes"])
