"""The recorder: nested scopes per thread, cores, thread names, counters, frames, and nothing recorded when off."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import numpy as np
import pytest

from loligo import profiler
from loligo.data import compiled_clips
from loligo.engine.crowd import run_crowd
from loligo.profiler import NULL_SCOPE, Recorder, current_core


def _allowed_cores() -> set[int]:
    return set(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else set(range(os.cpu_count() or 1))


def _scopes_by_name(frame: profiler.Frame) -> dict[str, list[tuple[str, tuple]]]:
    out: dict[str, list] = {}
    for track in frame.threads:
        for s in track.scopes:
            out.setdefault(s[0], []).append((track.name, s))
    return out


def test_off_hands_out_the_shared_no_op_scope_and_records_nothing() -> None:
    rec = Recorder()
    assert rec.scope("a") is NULL_SCOPE
    with rec.scope("a"):
        rec.counter("bones", 1)
    assert rec.frame_end() is None
    rec.enable()
    frame = rec.frame_end()
    assert frame is not None and frame.index == 0 and frame.threads == []


def test_nested_scopes_nest_in_time_and_record_the_core() -> None:
    rec = Recorder()
    rec.enable()
    with rec.scope("Application::update"):
        with rec.scope("AnimationPlayer::update"):
            np.linalg.inv(np.eye(50) * 2)
        with rec.scope("SceneGraphManager::update"):
            pass
    frame = rec.frame_end()
    (track,) = frame.threads
    assert track.tid == threading.get_native_id() and track.name == threading.current_thread().name
    by_name = {s[0]: s for s in track.scopes}
    outer = by_name["Application::update"]
    for child in ("AnimationPlayer::update", "SceneGraphManager::update"):
        _, start, end, _ = by_name[child]
        assert outer[1] <= start <= end <= outer[2]
    assert by_name["AnimationPlayer::update"][2] <= by_name["SceneGraphManager::update"][1]
    assert {s[3] for s in track.scopes} <= _allowed_cores()
    assert frame.start_ns <= outer[1] and outer[2] <= frame.end_ns


def test_current_core_is_a_core_this_process_may_run_on() -> None:
    assert current_core() in _allowed_cores()


def test_a_scope_left_by_an_exception_is_still_recorded() -> None:
    rec = Recorder()
    rec.enable()
    with pytest.raises(ZeroDivisionError), rec.scope("fails"):
        _ = 1 / 0
    assert [s[0] for s in rec.frame_end().threads[0].scopes] == ["fails"]


def test_decorator_names_scopes_and_passes_results_and_errors_through() -> None:
    rec = Recorder()

    @rec.profiled()
    def double(x: int) -> int:
        return 2 * x

    @rec.profiled("custom name")
    def fail() -> None:
        raise KeyError("x")

    assert double(4) == 8  # off: a plain call
    rec.enable()
    assert double(5) == 10
    with pytest.raises(KeyError):
        fail()
    names = [s[0] for s in rec.frame_end().threads[0].scopes]
    assert names == [double.__qualname__, "custom name"]
    assert double.__name__ == "double"


def test_frames_count_up_share_markers_and_carry_counters() -> None:
    rec = Recorder()
    rec.enable()
    frames = []
    rec.add_sink(frames.append)
    for i in range(3):
        rec.counter("bones", 90000 + i)
        rec.frame_end()
    assert [f.index for f in frames] == [0, 1, 2]
    assert frames[0].end_ns == frames[1].start_ns and frames[1].end_ns == frames[2].start_ns
    assert [[c[0], c[2]] for f in frames for c in f.threads[0].counters] == [["bones", 90000 + i] for i in range(3)]
    rec.counter("joints", np.int64(3))  # NumPy scalars become floats that JSON can carry
    with pytest.raises(ValueError, match="counter 'bad': expected a finite number, got nan"):
        rec.counter("bad", float("nan"))
    assert rec.frame_end().threads[0].counters[0][2] == 3.0
    rec.enable()  # starts over
    assert rec.frame_end().index == 0


def test_thread_names_come_from_threading_or_set_thread_name() -> None:
    rec = Recorder()
    rec.enable()

    def work(rename: bool) -> None:
        if rename:
            rec.set_thread_name("render thread")
        with rec.scope("job"):
            pass

    threads = [threading.Thread(target=work, args=(r,), name=f"t{r}") for r in (False, True)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    frame = rec.frame_end()
    assert sorted(t.name for t in frame.threads) == ["render thread", "tFalse"]
    assert len({t.tid for t in frame.threads}) == 2


def test_no_scope_is_lost_or_doubled_when_frames_end_while_threads_record() -> None:
    rec = Recorder()
    rec.enable()
    frames = []
    rec.add_sink(frames.append)
    per_thread, workers = 20_000, 3
    go = threading.Event()

    def work(k: int) -> None:
        go.wait()
        for i in range(per_thread):
            with rec.scope(f"w{k}:{i}"):
                pass

    threads = [threading.Thread(target=work, args=(k,)) for k in range(workers)]
    for t in threads:
        t.start()
    go.set()
    while any(t.is_alive() for t in threads):
        rec.frame_end()
    for t in threads:
        t.join()
    rec.frame_end()
    names = [s[0] for f in frames for track in f.threads for s in track.scopes]
    assert len(names) == per_thread * workers
    assert len(set(names)) == len(names)
    assert len(frames) > 1


def test_the_crowd_fans_kernels_out_to_threads_inside_their_parent_scope(tmp_path: Path) -> None:
    rec = Recorder()
    rec.enable()
    frames = []
    rec.add_sink(frames.append)
    run = run_crowd(compiled_clips(tmp_path), characters=50, frames=3, threads=2, recorder=rec)
    assert len(frames) == 3
    for frame in frames:
        scopes = _scopes_by_name(frame)
        (player,) = [s for _, s in scopes["AnimationPlayer::update"]]
        (scene,) = [s for _, s in scopes["SceneGraphManager::update"]]
        kernels = scopes["animation_player_kernel"]
        assert len(kernels) == 10 and len(scopes["scene_graph_kernel"]) == 10
        # The calling thread runs kernel jobs too while it waits for them.
        assert {thread for thread, _ in kernels} <= {threading.current_thread().name, "loligo-worker-0"}
        for _, (_, start, end, core) in kernels:
            assert player[1] <= start <= end <= player[2]
            assert core in _allowed_cores()
        for _, (_, start, end, _) in scopes["scene_graph_kernel"]:
            assert scene[1] <= start <= end <= scene[2]
        assert [c[2] for t in frame.threads for c in t.counters] == [run.bones]


def test_module_level_functions_drive_the_process_recorder() -> None:
    assert not profiler.is_enabled() and profiler.scope("x") is NULL_SCOPE
    with profiler.session() as run:
        assert run.port is None and profiler.is_enabled()
        with profiler.scope("x"):
            pass
        frame = profiler.frame_end()
    assert not profiler.is_enabled()
    assert [s[0] for s in frame.threads[0].scopes] == ["x"]


def test_overhead_benchmark_reports_every_case_and_on_costs_more_than_off() -> None:
    from loligo.bench import profiler_bench

    result = profiler_bench.run(iterations=3000, repeats=1)
    by_case = {row["case"]: row for row in result["cases"]}
    assert set(by_case) == {
        "empty loop",
        "scope, profiler off",
        "scope, profiler on",
        "plain function call",
        "decorated call, profiler off",
        "decorated call, profiler on",
        "counter, profiler on",
    }
    assert by_case["scope, profiler on"]["ns_per_op"] > by_case["scope, profiler off"]["ns_per_op"] > 0
    assert result["scope_on_us"] == pytest.approx(by_case["scope, profiler on"]["ns_over_loop"] / 1000, abs=1e-3)
    assert not profiler.is_enabled()  # the benchmark uses its own recorder
