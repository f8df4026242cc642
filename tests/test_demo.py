"""`loligo demo` end to end: the crowd's table, its JSON object, the Chrome trace of the run, Ctrl-C, bad options."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from loligo.data import compiled_clips
from loligo.engine import World
from loligo.engine.crowd import populate
from loligo.profiler.chrome_trace import load_chrome_trace


def _demo(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "loligo", "demo", *args], capture_output=True, text=True, env=env, timeout=300
    )


def _expected_bones(env: dict[str, str], characters: int, seed: int = 0) -> int:
    with World(compiled_clips(env["LOLIGO_CACHE_DIR"]), 1) as world:
        populate(world, characters, seed)
        return world.num_bones


def _frame_markers(events: list[dict]) -> int:
    return sum(e["ph"] in "iI" and e["name"] == "frame" for e in events)


def test_json_gives_the_crowd_the_run_and_each_system(env: dict[str, str]) -> None:
    done = _demo(env, "--characters", "60", "--frames", "7", "--threads", "2", "--seed", "3", "--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["characters"] == 60 and result["frames"] == 7 and result["threads"] == 2
    assert result["bones"] == _expected_bones(env, 60, seed=3)
    for key in ("frame_ms_median", "frame_ms_p95", "animation_player_ms_median", "scene_graph_ms_median"):
        assert result[key] > 0
    assert result["frame_ms_p95"] >= result["frame_ms_median"]
    assert result["animation_player_ms_median"] + result["scene_graph_ms_median"] <= result["frame_ms_p95"]
    assert result["bones_per_second"] == pytest.approx(result["bones"] / (result["frame_ms_median"] / 1000))


def test_table_and_trace_of_a_profiled_run(env: dict[str, str], tmp_path: Path) -> None:
    trace = tmp_path / "crowd.json"
    done = _demo(env, "--characters", "40", "--frames", "5", "--threads", "2", "--profile", str(trace))
    assert done.returncode == 0, done.stderr
    for row in ("frame time, median", "frame time, p95", "AnimationPlayer::update", "SceneGraphManager::update",
                "bones per second", "threads used", f"{_expected_bones(env, 40)} bones"):  # fmt: skip
        assert row in done.stdout
    assert f"wrote {trace}" in done.stdout
    # The shipped clips it played, each with its compiled size (the cache was filled by the fixture).
    for clip in compiled_clips(env["LOLIGO_CACHE_DIR"]):
        assert f"{clip.sizes()['compressed']:,}" in done.stdout and clip.source in done.stdout
    assert done.stdout.count("from cache") == len(compiled_clips(env["LOLIGO_CACHE_DIR"]))
    events = load_chrome_trace(trace)
    assert _frame_markers(events) == 5
    names = [e["name"] for e in events if e["ph"] == "X"]
    assert names.count("AnimationPlayer::update") == 5 and names.count("SceneGraphManager::update") == 5
    # 40 characters in jobs of 4 (10 kernel jobs per system and frame)
    assert names.count("animation_player_kernel") == 50 and names.count("scene_graph_kernel") == 50


def test_ctrl_c_ends_an_endless_run_with_its_table(env: dict[str, str], tmp_path: Path) -> None:
    trace = tmp_path / "endless.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "loligo", "demo", "--characters", "20", "--frames", "0", "--fps", "100",
         "--profile-port", "0", "--profile", str(trace), "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    line = proc.stdout.readline()
    assert line.startswith("profiler stream on 127.0.0.1:"), proc.stderr.read() if proc.poll() is not None else line
    time.sleep(1.0)  # some frames
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    result = json.loads(out.splitlines()[0])
    assert result["characters"] == 20 and result["frames"] >= 1
    assert _frame_markers(load_chrome_trace(trace)) == result["frames"]


def test_bad_options_are_one_line_and_exit_code_2(env: dict[str, str], tmp_path: Path) -> None:
    done = _demo(env, "--frames", "1", "--profile", str(tmp_path / "missing" / "out.json"))
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.strip().count("\n") == 0 and "the folder does not exist" in done.stderr
    assert _demo(env, "--characters", "0").returncode == 2
    unwritable = tmp_path / "file"
    unwritable.write_text("")
    done = _demo({**env, "LOLIGO_CACHE_DIR": str(unwritable / "cache")}, "--frames", "1")
    assert done.returncode == 2 and "cannot write the compiled clips under" in done.stderr
    assert "Traceback" not in done.stderr


def test_bench_crowd_prints_each_thread_count_and_the_verdict(env: dict[str, str]) -> None:
    args = [sys.executable, "-m", "loligo", "bench", "crowd", "--bones", "3000", "--frames", "4", "--block", "2"]
    done = subprocess.run([*args, "--json"], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert [r["threads"] for r in result["runs"]] == [1, 2] and result["frames"] == 4
    table = subprocess.run([*args, "-t", "2"], capture_output=True, text=True, env=env, timeout=300)
    assert table.returncode == 0, table.stderr
    assert "both ms" in table.stdout and "the 3.0 ms target" in table.stdout
