"""Job-system benchmark: a Numba ``nogil`` quaternion kernel fanned out by ``parallel_for`` on 1 and 2 threads.

Also measures the cost of one empty job (submit + run + wait). All figures come from one run, with the thread
counts interleaved and the best of several repeats kept, so that load from other processes affects them alike.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence

import numpy as np
from numba import njit

from loligo.jobs import JobSystem


@njit(nogil=True, cache=True)
def spin_quaternions(q: np.ndarray, step: np.ndarray, steps: int, out: np.ndarray, start: int, stop: int) -> None:
    """``out[i] = q[i] * step * step ...`` (``steps`` products, renormalised after each) for ``start <= i < stop``.

    ``q`` and ``out`` are ``(n, 4)`` quaternions ``x, y, z, w``; ``step`` is one quaternion ``(4,)``.
    """
    sx, sy, sz, sw = step[0], step[1], step[2], step[3]
    for i in range(start, stop):
        x, y, z, w = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        for _ in range(steps):
            x, y, z, w = (
                w * sx + x * sw + y * sz - z * sy,
                w * sy - x * sz + y * sw + z * sx,
                w * sz + x * sy - y * sx + z * sw,
                w * sw - x * sx - y * sy - z * sz,
            )
            inv = 1.0 / np.sqrt(x * x + y * y + z * z + w * w)
            x, y, z, w = x * inv, y * inv, z * inv, w * inv
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = x, y, z, w


def make_inputs(elements: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random unit quaternions ``(elements, 4)`` and one small rotation ``(4,)`` to multiply them by."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(elements, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    half = 0.01
    step = np.array([np.sin(half), 0.0, 0.0, np.cos(half)])
    return q, step


def _noop() -> None:
    pass


def run(
    elements: int = 200_000,
    steps: int = 24,
    repeats: int = 7,
    thread_counts: Sequence[int] = (1, 2),
    empty_jobs: int = 20_000,
    on_step: Callable[[], None] | None = None,
) -> dict:
    """Time ``spin_quaternions`` over ``elements`` via ``parallel_for`` for each thread count (best of ``repeats``).

    Returns ``{"elements", "steps", "repeats", "empty_jobs", "cpu_count", "direct_seconds", "outputs_match",
    "runs": [{"threads", "seconds", "speedup", "overhead_us_per_job"}, ...]}``: ``seconds`` is one full pass,
    ``speedup`` is relative to the first thread count, ``direct_seconds`` calls the kernel once without the job
    system, ``overhead_us_per_job`` is the wall time per empty job in microseconds. ``on_step`` is called after
    each measurement (``repeats * (2 * len(thread_counts) + 1)`` calls), e.g. to advance a progress bar.
    """
    q, step = make_inputs(elements)
    reference = np.empty_like(q)
    spin_quaternions(q[:1], step, steps, reference, 0, 1)  # compile (or load the cache) outside the timings
    outputs = {t: np.empty_like(q) for t in thread_counts}
    best = {t: np.inf for t in thread_counts}
    overhead = {t: np.inf for t in thread_counts}
    direct = np.inf
    systems = {t: JobSystem(t) for t in thread_counts}
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            spin_quaternions(q, step, steps, reference, 0, elements)
            direct = min(direct, time.perf_counter() - t0)
            if on_step:
                on_step()
            for threads, system in systems.items():
                out = outputs[threads]

                def chunk(start: int, stop: int, out: np.ndarray = out) -> None:
                    spin_quaternions(q, step, steps, out, start, stop)

                t0 = time.perf_counter()
                system.parallel_for(elements, chunk, name="spin_quaternions")
                best[threads] = min(best[threads], time.perf_counter() - t0)
                if on_step:
                    on_step()
                t0 = time.perf_counter()
                system.wait([system.submit(_noop) for _ in range(empty_jobs)])
                overhead[threads] = min(overhead[threads], (time.perf_counter() - t0) / empty_jobs * 1e6)
                if on_step:
                    on_step()
    finally:
        for system in systems.values():
            system.close()
    base = best[thread_counts[0]]
    return {
        "elements": elements,
        "steps": steps,
        "repeats": repeats,
        "empty_jobs": empty_jobs,
        "cpu_count": os.cpu_count(),
        "direct_seconds": direct,
        "outputs_match": all(np.array_equal(out, reference) for out in outputs.values()),
        "runs": [
            {"threads": t, "seconds": best[t], "speedup": base / best[t], "overhead_us_per_job": overhead[t]}
            for t in thread_counts
        ],
    }
