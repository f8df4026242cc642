"""Profiler overhead: the cost of one scope (and decorator call, and counter) with the profiler on and off.

Each case runs the same loop ``iterations`` times; cases are interleaved and the best of ``repeats`` kept, so
that load from other processes affects them alike. ``ns_over_loop`` subtracts an empty loop measured in the
same run. "On" includes the per-scope share of flushing the buffers with ``frame_end`` every 1000 scopes.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from loligo.profiler.recorder import Recorder

TARGET_US = 2.0  # the bound on one scope with the profiler on
FRAME_SCOPES = 1000  # scopes per frame_end in the "on" cases


def _empty() -> None:
    pass


def _cases(recorder: Recorder, iterations: int) -> dict[str, tuple[bool, Callable[[], None]]]:
    """name -> (profiler on?, loop); each loop does ``iterations`` operations."""
    scope, counter, frame_end = recorder.scope, recorder.counter, recorder.frame_end
    decorated = recorder.profiled("decorated")(_empty)
    frames, rest = divmod(iterations, FRAME_SCOPES)

    def empty_loop() -> None:
        for _ in range(iterations):
            pass

    def plain_call() -> None:
        for _ in range(iterations):
            _empty()

    def scopes() -> None:
        for _ in range(iterations):
            with scope("AnimationPlayer::update"):
                pass

    def scopes_with_frames() -> None:
        for _ in range(frames):
            for _ in range(FRAME_SCOPES):
                with scope("AnimationPlayer::update"):
                    pass
            frame_end()
        for _ in range(rest):
            with scope("AnimationPlayer::update"):
                pass
        frame_end()

    def decorated_calls() -> None:
        for _ in range(iterations):
            decorated()

    def counters() -> None:
        for _ in range(frames):
            for _ in range(FRAME_SCOPES):
                counter("bones", 90000)
            frame_end()
        for _ in range(rest):
            counter("bones", 90000)
        frame_end()

    return {
        "empty loop": (False, empty_loop),
        "scope, profiler off": (False, scopes),
        "scope, profiler on": (True, scopes_with_frames),
        "plain function call": (False, plain_call),
        "decorated call, profiler off": (False, decorated_calls),
        "decorated call, profiler on": (True, decorated_calls),
        "counter, profiler on": (True, counters),
    }


def run(iterations: int = 200_000, repeats: int = 5, on_step: Callable[[], None] | None = None) -> dict:
    """Time every case (best of ``repeats``) on a private Recorder.

    Returns ``{"iterations", "repeats", "target_us", "scope_on_us", "meets_target", "cases": [{"case",
    "profiler", "ns_per_op", "ns_over_loop"}, ...]}``: ``ns_per_op`` is loop time / iterations in nanoseconds,
    ``ns_over_loop`` the same minus the empty loop's. ``on_step`` is called after each of the
    ``repeats * 7`` measurements.
    """
    recorder = Recorder()
    cases = _cases(recorder, iterations)
    best = dict.fromkeys(cases, float("inf"))
    for _ in range(repeats):
        for name, (on, loop) in cases.items():
            if on:
                recorder.enable()
            t0 = time.perf_counter_ns()
            loop()
            elapsed = time.perf_counter_ns() - t0
            recorder.disable()
            best[name] = min(best[name], elapsed / iterations)
            if on_step:
                on_step()
    loop_ns = best["empty loop"]
    rows = [
        {
            "case": name,
            "profiler": "on" if on else "off",
            "ns_per_op": round(best[name], 1),
            "ns_over_loop": round(best[name] - loop_ns, 1),
        }
        for name, (on, _) in cases.items()
    ]
    scope_on_us = (best["scope, profiler on"] - loop_ns) / 1000
    return {
        "iterations": iterations,
        "repeats": repeats,
        "target_us": TARGET_US,
        "scope_on_us": round(scope_on_us, 3),
        "meets_target": scope_on_us < TARGET_US,
        "cases": rows,
    }
