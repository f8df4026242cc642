"""Chrome trace export of a real multi-threaded run: structure Perfetto relies on, round trip, bad files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from collections import defaultdict
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.data import compiled_clips
from loligo.engine.crowd import run_crowd
from loligo.errors import FormatError, LoligoError
from loligo.profiler import Recorder
from loligo.profiler.chrome_trace import chrome_trace, load_chrome_trace, write_chrome_trace


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A cache folder holding the compiled shipped clips."""
    folder = tmp_path_factory.mktemp("cache")
    compiled_clips(folder)
    return folder


@pytest.fixture(scope="module")
def crowd(cache: Path) -> tuple[list, int]:
    """The frames of a real crowd run on 2 threads, and its bone count."""
    rec = Recorder()
    out: list = []
    rec.add_sink(out.append)
    rec.enable()
    run = run_crowd(compiled_clips(cache), characters=40, frames=4, threads=2, recorder=rec)
    return out, run.bones


@pytest.fixture(scope="module")
def frames(crowd: tuple[list, int]) -> list:
    return crowd[0]


def _ns(us: float) -> int:
    return round(us * 1000)


def check_nesting(events: list[dict]) -> None:
    """Per thread, complete events either nest or follow each other: never partly overlap."""
    by_thread = defaultdict(list)
    for e in events:
        if e["ph"] == "X":
            assert e["dur"] >= 0
            by_thread[(e["pid"], e["tid"])].append((_ns(e["ts"]), _ns(e["ts"]) + _ns(e["dur"]), e["name"]))
    for spans in by_thread.values():
        spans.sort(key=lambda s: (s[0], -(s[1] - s[0])))
        open_ends: list[int] = []
        for start, end, name in spans:
            while open_ends and open_ends[-1] <= start:
                open_ends.pop()
            assert not open_ends or end <= open_ends[-1], f"{name} overlaps its parent"
            open_ends.append(end)


def test_trace_has_scopes_thread_names_and_cores_that_perfetto_reads(crowd: tuple[list, int], tmp_path: Path) -> None:
    frames = crowd[0]
    path = tmp_path / "trace.json"
    write_chrome_trace(path, frames)
    trace = json.loads(path.read_text())
    events = trace["traceEvents"]
    scopes = [e for e in events if e["ph"] == "X"]
    assert len(scopes) == sum(f.scope_count() for f in frames)
    for e in scopes:
        assert set(e) == {"ph", "name", "ts", "dur", "pid", "tid", "args"}
        assert isinstance(e["ts"], float | int) and isinstance(e["args"]["core"], int)
    names = {e["tid"]: e["args"]["name"] for e in events if e["ph"] == "M" and e["name"] == "thread_name"}
    assert {e["tid"] for e in scopes} <= set(names)
    caller = threading.current_thread().name  # it runs kernel jobs too while it waits for them
    # Which thread takes which job depends on timing (on a busy machine the caller may run them all), but every
    # thread that recorded a scope is named, and by its real name.
    assert caller in set(names.values()) and set(names.values()) <= {caller, "loligo-worker-0"}
    kernels = [e for e in scopes if e["name"] == "animation_player_kernel"]
    assert len(kernels) == 10 * len(frames) and {names[e["tid"]] for e in kernels} <= {caller, "loligo-worker-0"}
    check_nesting(events)
    markers = [e for e in events if e["ph"] == "i"]
    assert [m["args"]["index"] for m in markers] == list(range(len(frames))) and all(m["s"] == "g" for m in markers)
    counters = [e for e in events if e["ph"] == "C"]
    assert [c["args"]["value"] for c in counters] == [crowd[1]] * len(frames)
    # Times are microseconds from the first frame, exact to the nanosecond.
    first = frames[0]
    (main,) = [t for t in first.threads if any(s[0] == "AnimationPlayer::update" for s in t.scopes)]
    app = next(s for s in main.scopes if s[0] == "AnimationPlayer::update")
    exported = next(e for e in scopes if e["name"] == "AnimationPlayer::update")
    assert _ns(exported["ts"]) == app[1] - first.start_ns and _ns(exported["dur"]) == app[2] - app[1]


def test_written_trace_loads_back_to_the_same_events(frames: list, tmp_path: Path) -> None:
    path = tmp_path / "trace.json"
    write_chrome_trace(path, frames, pid=7)
    assert load_chrome_trace(path) == chrome_trace(frames, pid=7)["traceEvents"]
    assert [p.name for p in tmp_path.iterdir()] == ["trace.json"]  # no temporary left behind


def test_nesting_check_catches_a_partial_overlap() -> None:
    bad = [
        {"ph": "X", "name": "a", "ts": 0.0, "dur": 10.0, "pid": 1, "tid": 1},
        {"ph": "X", "name": "b", "ts": 5.0, "dur": 10.0, "pid": 1, "tid": 1},
    ]
    with pytest.raises(AssertionError, match="b overlaps"):
        check_nesting(bad)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{", r"line 1, column 2: invalid JSON"),
        ("[1]", r"/0: expected an event object"),
        ('{"traceEvents": 3}', r"/traceEvents: expected a \"traceEvents\" array"),
        (
            '{"traceEvents": [{"ph": "X", "name": "a", "ts": 1, "dur": -1}]}',
            r"/traceEvents/0/dur: expected a finite non-negative",
        ),
        ('[{"ph": "X", "name": "a", "ts": "1", "dur": 1}]', r"/0/ts: expected a finite number"),
        ('[{"ph": "X", "name": "a", "ts": 1, "dur": NaN}]', r"invalid JSON: NaN is not a JSON number"),
        ('[{"ph": "M", "name": "thread_name", "args": {}}]', r"/0/args/name: expected a string"),
    ],
)
def test_bad_trace_files_name_the_place(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(FormatError, match=message) as info:
        load_chrome_trace(path)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_random_edits_give_events_or_format_error(frames: list, tmp_path: Path, data: st.DataObject) -> None:
    text = bytearray(json.dumps(chrome_trace(frames[:1], pid=1)).encode())
    for _ in range(data.draw(st.integers(1, 4))):
        pos = data.draw(st.integers(0, len(text) - 1))
        kind = data.draw(st.sampled_from(["flip", "cut", "insert"]))
        if kind == "flip":
            text[pos] = data.draw(st.integers(0, 255))
        elif kind == "cut":
            del text[pos:]
            if not text:
                break
        else:
            text[pos:pos] = data.draw(st.sampled_from([b"-", b"]", b"{", b'"x"', b"null", b",", b"1e999"]))
    path = tmp_path / "edited.json"
    path.write_bytes(bytes(text))
    try:
        assert isinstance(load_chrome_trace(path), list)
    except FormatError as exc:
        assert "\n" not in str(exc)


def _loligo(*args: str, timeout: float = 120, cache: Path | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "LOLIGO_CACHE_DIR": str(cache)} if cache else None
    return subprocess.run(
        [sys.executable, "-m", "loligo", *args], capture_output=True, text=True, timeout=timeout, env=env
    )


def test_cli_demo_writes_a_trace_and_view_rejects_a_bad_one(cache: Path, tmp_path: Path) -> None:
    out = tmp_path / "demo.json"
    done = _loligo("demo", "--frames", "5", "--characters", "20", "--profile", str(out), cache=cache)
    assert done.returncode == 0, done.stderr
    events = load_chrome_trace(out)
    assert sum(e["name"] == "animation_player_kernel" for e in events) == 50
    check_nesting(events)

    nowhere = tmp_path / "missing" / "out.json"
    refused = _loligo("demo", "--frames", "1", "--profile", str(nowhere), cache=cache)
    assert refused.returncode == 2
    assert refused.stderr.strip() == f"error: {nowhere}: cannot write: the folder does not exist"
    with pytest.raises(LoligoError, match=r"missing/out.json: cannot write: No such file or directory"):
        write_chrome_trace(nowhere, [])

    bad = tmp_path / "bad.json"
    bad.write_text('{"traceEvents": [{"ph": "X"}]}')
    failed = _loligo("profile", "view", str(bad))
    assert failed.returncode == 2
    assert failed.stderr.strip() == f"error: {bad}: /traceEvents/0/name: expected a string"
