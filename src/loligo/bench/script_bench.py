"""Script benchmark: what a call into the engine costs from Lua and from Python, the crowd game's frame at
1000 characters in Lua, Python and NumPy, and the Lua collector's per-frame budget against its own pacing.

Call costs are per call in a loop of the script's own language, against a baseline in the same run: from Lua
a call of a plain Python function through lupa (what any Lua -> Python call costs), from Python a call of an
empty Python function; the ratio is the price of the checked entry point. Game frames are timed by the
game loop: the script's callbacks (the "script layer", the issue's target) and the whole frame.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from time import perf_counter, thread_time

import numpy as np

from loligo.anim.runtime import CompressedClip
from loligo.errors import LoligoError
from loligo.script import api
from loligo.script.loop import FrameTimes, GameLoop

LUA_CALL_TARGET_US = 0.5
SCRIPT_LAYER_TARGET_MS = 1.0

_LUA_CASES = """
local function empty() end
local u = World.spawn(0, 0, 0, 0, 0)
local units = {}
for i = 1, 1000 do units[i] = World.spawn(0, i, 0, 0, 0) end
local buf = World.buffer(3 * World.slot_count())
cases = {
  ["empty Lua function"] = function(n) for i = 1, n do empty() end end,
  ["plain Python function (lupa alone)"] = function(n) for i = 1, n do plain() end end,
  ["World.nop"] = function(n) for i = 1, n do World.nop() end end,
  ["Unit.position"] = function(n) for i = 1, n do local x, y, z = Unit.position(u) end end,
  ["1000 x Unit.set_position"] = function(n)
    for k = 1, n do for i = 1, 1000 do Unit.set_position(units[i], i, k, 0) end end
  end,
  ["World.set_positions (1000)"] = function(n)
    for k = 1, n do World.set_positions(buf, World.slot_count()) end
  end,
}
"""

# Allocates like a naive script (a table per character per frame), and keeps a second of them alive, so the
# collector has old and new garbage to trace.
_GARBAGE_GAME = """
local kept, frame = {}, 0
function update(dt)
  frame = frame + 1
  local batch = {}
  for i = 1, 1000 do batch[i] = {x = i, y = frame, z = dt} end
  kept[frame % 60] = batch
end
"""


def _empty() -> None:
    return None


def _quiet(line: str) -> None:
    return None


def _python_cases() -> dict[str, Callable[[int], None]]:
    u = api.World.spawn(0, 0.0, 0.0, 0.0, 0.0)
    units = [api.World.spawn(0, float(i), 0.0, 0.0, 0.0) for i in range(1000)]
    buf = api.World.buffer(3 * api.World.slot_count())

    def one_by_one(n: int) -> None:
        for k in range(n):
            for i, unit in enumerate(units):
                api.Unit.set_position(unit, float(i), float(k), 0.0)

    return {
        "empty Python function": lambda n: [_empty() for _ in range(n)] and None,
        "World.nop": lambda n: [api.World.nop() for _ in range(n)] and None,
        "Unit.position": lambda n: [api.Unit.position(u) for _ in range(n)] and None,
        "1000 x Unit.set_position": one_by_one,
        "World.set_positions (1000)": lambda n: (
            [api.World.set_positions(buf, api.World.slot_count()) for _ in range(n)] and None
        ),
    }


def _best_us(cases: dict[str, Callable[[int], None]], calls: int, repeats: int) -> dict[str, float]:
    """Microseconds per call of each case, the best of ``repeats`` rounds; the cases take turns within a round
    so that load from other processes falls on all of them alike."""
    best = dict.fromkeys(cases, float("inf"))
    for _ in range(repeats):
        for name, run in cases.items():
            n = calls if "1000" not in name else max(1, calls // 1000)
            t0 = perf_counter()
            run(n)
            best[name] = min(best[name], (perf_counter() - t0) / n * 1e6)
    return best


def call_costs(clips: list[CompressedClip], calls: int, repeats: int, folder: Path) -> list[dict]:
    """Microseconds per call of each case from Lua and from Python (the 1000-position cases: per 1000
    positions), and the ratio to the language's baseline call (to 1000 of them for the 1000-position cases)."""
    (folder / "calls.lua").write_text(_LUA_CASES.replace("cases =", "function init() cases =") + "end\n")
    (folder / "calls.py").write_text("")
    rows = []
    with GameLoop(folder / "calls.lua", clips, log=_quiet) as loop:
        loop.game.state.lua.globals().plain = _empty  # the baseline: lupa's own cost of a Lua -> Python call
        lua_cases = loop.game.env.cases
        names = ("empty Lua function", "plain Python function (lupa alone)", "World.nop", "Unit.position",
                 "1000 x Unit.set_position", "World.set_positions (1000)")  # fmt: skip
        timed = _best_us({name: lua_cases[name] for name in names}, calls, repeats)
        rows += [{"language": "Lua", "case": name, "us": us} for name, us in timed.items()]
    with GameLoop(folder / "calls.py", clips, log=_quiet):
        timed = _best_us(_python_cases(), calls, repeats)
        rows += [{"language": "Python", "case": name, "us": us} for name, us in timed.items()]
    baseline = {"Lua": "plain Python function (lupa alone)", "Python": "empty Python function"}
    for row in rows:
        base = next(r for r in rows if r["language"] == row["language"] and r["case"] == baseline[row["language"]])
        # The 1000-position cases against 1000 baseline calls.
        row["vs_baseline"] = row["us"] / (base["us"] * (1000 if "1000" in row["case"] else 1))
    return rows


def crowd_frames(clips: list[CompressedClip], game_dir: Path, characters: int, frames: int) -> list[dict]:
    """The crowd game in each language: medians and p99 of the script layer and the frame, in ms."""
    rows = []
    for language, file in (("Lua", "game.lua"), ("Python", "game.py"), ("NumPy", "game_numpy.py")):
        with GameLoop(game_dir / file, clips, settings={"characters": characters}, gc_step_kb=64, log=_quiet) as loop:
            loop.step()  # builds the animation pools and the scene graph: not a frame of the game
            loop.times = FrameTimes()
            loop.run(frames)
            s = loop.times.summary()
        rows.append({"language": language, "script_ms_median": s["script_ms_median"],
                     "script_ms_p99": s["script_ms_p99"], "frame_ms_median": s["frame_ms_median"],
                     "frame_ms_p99": s["frame_ms_p99"]})  # fmt: skip
    base = rows[2]["script_ms_median"]
    for row in rows:
        row["vs_numpy"] = row["script_ms_median"] / base
    return rows


def gc_budget(clips: list[CompressedClip], frames: int, budgets_kb: Sequence[int], folder: Path) -> list[dict]:
    """The garbage game's frame time (script + collector) with LuaJIT's own pacing and with the budget: wall
    milliseconds, and the thread's CPU milliseconds per frame (which other processes' load does not inflate)."""
    (folder / "garbage.lua").write_text(_GARBAGE_GAME)
    rows = []
    runs = [("automatic (LuaJIT's pacing)", 0)] + [(f"budget {kb} KB per frame", kb) for kb in budgets_kb]
    for label, kb in runs:
        with GameLoop(folder / "garbage.lua", clips, gc_step_kb=kb, log=_quiet) as loop:
            cpu = []
            for _ in range(frames):
                t0 = thread_time()
                loop.step()
                cpu.append((thread_time() - t0) * 1e3)
            wall = np.array(loop.times.script) + np.array(loop.times.gc)
            cpu_ms = np.array(cpu)
            rows.append({"collector": label, "ms_median": float(np.median(wall)),
                         "ms_p99": float(np.percentile(wall, 99)), "ms_max": float(wall.max()),
                         "cpu_ms_median": float(np.median(cpu_ms)), "cpu_ms_p99": float(np.percentile(cpu_ms, 99)),
                         "cpu_ms_max": float(cpu_ms.max()), "memory_kb": loop.game.memory_kb()})  # fmt: skip
    return rows


def default_game_dir() -> Path:
    """``examples/crowd_game`` of the checkout this package runs from."""
    folder = Path(__file__).resolve().parents[3] / "examples" / "crowd_game"
    if not (folder / "game.lua").is_file():
        raise LoligoError(f"{folder}: the crowd game is missing (run the benchmark from a checkout, or --game-dir)")
    return folder


def run(
    clips: list[CompressedClip],
    game_dir: Path | None = None,
    characters: int = 1000,
    frames: int = 300,
    calls: int = 200_000,
    repeats: int = 5,
    budgets_kb: Sequence[int] = (32, 64, 256),
) -> dict:
    """Every measurement: ``{"calls": [...], "crowd": [...], "gc": [...], "characters", "frames", "targets",
    "meets_targets": {"lua_call", "script_layer"}}``."""
    game_dir = game_dir or default_game_dir()
    with tempfile.TemporaryDirectory() as tmp:
        calls_rows = call_costs(clips, calls, repeats, Path(tmp))
        gc_rows = gc_budget(clips, frames, budgets_kb, Path(tmp))
    crowd_rows = crowd_frames(clips, game_dir, characters, frames)
    lua_call = next(r["us"] for r in calls_rows if r["language"] == "Lua" and r["case"] == "World.nop")
    return {
        "characters": characters,
        "frames": frames,
        "calls": calls_rows,
        "crowd": crowd_rows,
        "gc": gc_rows,
        "targets": {"lua_call_us": LUA_CALL_TARGET_US, "script_layer_ms": SCRIPT_LAYER_TARGET_MS},
        "meets_targets": {
            "lua_call": lua_call < LUA_CALL_TARGET_US,
            "script_layer": crowd_rows[0]["script_ms_median"] < SCRIPT_LAYER_TARGET_MS,
        },
    }
