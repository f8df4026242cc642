"""`loligo run` end to end: the crowd game headless in both languages, the trace, --strict, bad input."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from script_helpers import CROWD_GAME

from loligo.profiler.chrome_trace import load_chrome_trace


def loligo(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "loligo", *args], capture_output=True, text=True, env=env, timeout=300)


def test_the_crowd_game_runs_300_frames_headless(env: dict[str, str]) -> None:
    done = loligo(env, "run", str(CROWD_GAME / "game.lua"), "--frames", "300", "--headless")
    assert done.returncode == 0, done.stderr
    assert "crowd_game: 200 characters after 300 frames" in done.stdout
    assert "game.lua: 300 frames, 200 units at the end" in done.stdout and "whole frame" in done.stdout


def test_json_and_trace_of_the_python_game(env: dict[str, str], tmp_path: Path) -> None:
    trace = tmp_path / "game.json"
    done = loligo(env, "run", str(CROWD_GAME / "game.py"), "--frames", "5", "--headless", "--set", "characters=30",
                  "--json", "--profile", str(trace))  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.splitlines()[-1])
    assert summary["frames"] == 5 and summary["units"] == 30 and summary["error_frames"] == 0
    names = [e["name"] for e in load_chrome_trace(trace) if e["ph"] == "X"]
    assert names.count("Script::update") == 5 and names.count("AnimationPlayer::update") == 5


def test_errors_are_reported_per_frame_and_strict_stops_with_exit_2(env: dict[str, str], tmp_path: Path) -> None:
    game = tmp_path / "game.lua"
    game.write_text("function update(dt)\n  local u = nil\n  return u.x\nend\n")
    done = loligo(env, "run", str(game), "--frames", "3", "--headless")
    assert done.returncode == 0
    assert done.stderr.count("game.lua:3: attempt to index local 'u' (a nil value)") == 3
    assert "frame 0: game.lua:3:" in done.stderr and "stack traceback:" in done.stderr
    done = loligo(env, "run", str(game), "--frames", "3", "--headless", "--strict")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1].startswith("error: game.lua: stopped (--strict): update: game.lua:3:")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["missing.lua"], "missing.lua: no such game script"),
        (["NOTES"], "expected a game script ending in .lua or .py"),
        (["GAME", "--gc-step", "64"], "--gc-step '64': expected a size with its unit, like 64KB or 1MB"),
        (["GAME", "--set", "characters"], "--set 'characters': expected NAME=NUMBER"),
        (["BROKEN"], "game.lua:1: unexpected symbol near"),
        (["GAME", "--render", "null", "--video", "out.mp4"], "--video needs pictures: use --render gl"),
        (["GAME", "--video", "out.avi"], "expected a .png, .gif, .mp4 file"),
        (["GAME", "--size", "big"], "--size 'big': expected WIDTHxHEIGHT"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(env: dict[str, str], tmp_path: Path, args: list[str], message: str) -> None:
    (tmp_path / "notes.txt").write_text("x")
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "game.lua").write_text("}\n")
    paths = {
        "NOTES": tmp_path / "notes.txt",
        "GAME": CROWD_GAME / "game.lua",
        "BROKEN": tmp_path / "broken" / "game.lua",
    }
    done = loligo(env, "run", *[str(paths.get(a, a)) for a in args], "--headless")
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and message in done.stderr


def test_ctrl_c_ends_an_endless_run_after_the_current_frame(env: dict[str, str], tmp_path: Path) -> None:
    game = tmp_path / "game.lua"
    game.write_text("function update(dt)\n  if World.frame() == 3 then print('running') end\nend\n")
    command = [sys.executable, "-m", "loligo", "run", str(game), "--frames", "0", "--headless", "--json"]
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          env={**env, "PYTHONUNBUFFERED": "1"}) as proc:  # fmt: skip
        assert proc.stdout.readline().strip() == "running"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert json.loads(out.splitlines()[-1])["frames"] >= 4


def test_video_of_the_crowd_game_drawn_with_gl(env: dict[str, str], tmp_path: Path) -> None:
    from PIL import Image

    film = tmp_path / "crowd.gif"
    done = loligo(env, "run", str(CROWD_GAME / "game.lua"), "--frames", "6", "--headless", "--set", "characters=12",
                  "--video", str(film), "--size", "96x54")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert f"wrote {film}" in done.stdout
    with Image.open(film) as gif:
        assert gif.size == (96, 54) and gif.n_frames == 6
