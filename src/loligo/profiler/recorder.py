"""Scopes, counters and frames: the in-process side of the thread profiler.

Every thread appends finished scopes to its own buffer (no lock on the hot path); ``frame_end`` moves what
every buffer holds into one :class:`Frame` and hands it to the sinks (the TCP stream, a trace recorder).
Times are ``time.perf_counter_ns()`` nanoseconds, one clock for the whole process.
"""

from __future__ import annotations

import ctypes
import functools
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from time import perf_counter_ns
from typing import ParamSpec, TypeVar

P = ParamSpec("P")
R = TypeVar("R")


def _load_getcpu() -> Callable[[], int]:
    """``sched_getcpu`` from the C library, or a function returning -1 where it does not exist."""
    try:
        getcpu = ctypes.CDLL(None).sched_getcpu
    except (OSError, AttributeError):
        return lambda: -1
    getcpu.restype = ctypes.c_int
    getcpu.argtypes = []
    return getcpu


#: ``current_core()``: the CPU the calling thread runs on now (``sched_getcpu``), -1 where that is unknown.
current_core = _load_getcpu()


#: One finished scope: ``(name, start_ns, end_ns, core)``; times on the perf_counter_ns clock, ``core`` the
#: CPU it started on (-1: unknown). Plain tuples: a NamedTuple per scope would add a third to its cost.
ScopeEvent = tuple[str, int, int, int]

#: One counter sample: ``(name, time_ns, value)``.
CounterEvent = tuple[str, int, float]


@dataclass
class ThreadTrack:
    """What one thread recorded during a frame; scopes in the order they ended (children before parents)."""

    tid: int
    name: str
    scopes: list[ScopeEvent] = field(default_factory=list)
    counters: list[CounterEvent] = field(default_factory=list)


@dataclass
class Frame:
    """One frame: ``index`` counts from 0 after ``enable``; ``start_ns``..``end_ns`` are the frame markers."""

    index: int
    start_ns: int
    end_ns: int
    threads: list[ThreadTrack]

    def scope_count(self) -> int:
        return sum(len(t.scopes) for t in self.threads)


class _ThreadBuffer:
    """A thread's scopes and counters since the last frame end; only that thread appends."""

    __slots__ = ("thread", "tid", "name", "scopes", "counters")

    def __init__(self) -> None:
        self.thread = threading.current_thread()
        self.tid = threading.get_native_id()
        self.name = self.thread.name
        self.scopes: list[ScopeEvent] = []
        self.counters: list[CounterEvent] = []


class _NullScope:
    """The shared scope handed out while the profiler is off: entering and leaving it does nothing."""

    __slots__ = ()

    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


NULL_SCOPE = _NullScope()


class _Scope:
    __slots__ = ("_scopes", "_name", "_start", "_core")

    def __init__(self, scopes: list[ScopeEvent], name: str) -> None:
        self._scopes = scopes
        self._name = name

    def __enter__(self) -> None:
        self._core = current_core()
        self._start = perf_counter_ns()

    def __exit__(self, *exc: object) -> None:
        end = perf_counter_ns()
        self._scopes.append((self._name, self._start, end, self._core))


def _take(items: list) -> list:
    # Another thread may append while we read: copy then delete exactly the first n (each step is atomic
    # under the GIL), so an item appended in between stays for the next frame instead of being lost.
    n = len(items)
    taken = items[:n]
    del items[:n]
    return taken


class Recorder:
    """The profiler state: on/off, the per-thread buffers, the frame counter and the sinks that receive frames."""

    def __init__(self) -> None:
        self.enabled = False
        self._local = threading.local()
        self._buffers: list[_ThreadBuffer] = []
        self._lock = threading.Lock()
        self._sinks: list[Callable[[Frame], None]] = []
        self._frame_index = 0
        self._frame_start = 0

    def enable(self) -> None:
        """Start recording: drop anything buffered and begin frame 0 now."""
        with self._lock:
            for buf in self._buffers:
                _take(buf.scopes)
                _take(buf.counters)
            self._frame_index = 0
            self._frame_start = perf_counter_ns()
            self.enabled = True

    def disable(self) -> None:
        """Stop recording; ``scope`` returns the shared no-op scope again."""
        self.enabled = False

    def _buffer(self) -> _ThreadBuffer:
        try:
            return self._local.buffer
        except AttributeError:
            buf = self._local.buffer = _ThreadBuffer()
            with self._lock:
                self._buffers.append(buf)
            return buf

    def scope(self, name: str) -> _Scope | _NullScope:
        """A context manager timing the block as scope ``name`` on this thread (nested blocks nest)."""
        if not self.enabled:
            return NULL_SCOPE
        try:
            scopes = self._local.buffer.scopes
        except AttributeError:
            scopes = self._buffer().scopes
        return _Scope(scopes, name)

    def profiled(self, name: str | None = None) -> Callable[[Callable[P, R]], Callable[P, R]]:
        """Decorator: every call of the function is a scope named ``name`` (default: its qualified name)."""

        def decorate(fn: Callable[P, R]) -> Callable[P, R]:
            label = name or fn.__qualname__

            @functools.wraps(fn)
            def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
                if not self.enabled:
                    return fn(*args, **kwargs)
                with self.scope(label):
                    return fn(*args, **kwargs)

            return wrapper

        return decorate

    def counter(self, name: str, value: float) -> None:
        """Record ``value`` for counter ``name`` now, on this thread (e.g. ``counter("bones", 90000)``).

        Any real number (NumPy scalars too) is stored as a float; NaN and infinities raise ValueError, since
        neither JSON nor the trace viewers can carry them.
        """
        if self.enabled:
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"counter {name!r}: expected a finite number, got {value}")
            self._buffer().counters.append((name, perf_counter_ns(), value))

    def set_thread_name(self, name: str) -> None:
        """Name the calling thread in traces and the viewer (default: its ``threading`` name)."""
        self._buffer().name = name

    def add_sink(self, sink: Callable[[Frame], None]) -> None:
        """Call ``sink(frame)`` at every ``frame_end`` (on the thread that ends the frame; it must not block)."""
        with self._lock:
            self._sinks.append(sink)

    def remove_sink(self, sink: Callable[[Frame], None]) -> None:
        with self._lock:
            self._sinks.remove(sink)

    def frame_end(self) -> Frame | None:
        """Close the current frame: flush every thread's buffer into a Frame, give it to the sinks, return it.

        Returns None (and does nothing) while the profiler is off.
        """
        if not self.enabled:
            return None
        end = perf_counter_ns()
        with self._lock:
            threads = []
            alive = []
            for buf in self._buffers:
                scopes = _take(buf.scopes)
                counters = _take(buf.counters)
                if scopes or counters:
                    threads.append(ThreadTrack(buf.tid, buf.name, scopes, counters))
                if buf.thread.is_alive() or buf.scopes or buf.counters:
                    alive.append(buf)
            self._buffers = alive
            frame = Frame(self._frame_index, self._frame_start, end, threads)
            self._frame_index += 1
            self._frame_start = end
            sinks = list(self._sinks)
        for sink in sinks:
            sink(frame)
        return frame


#: The process-wide recorder behind ``loligo.profiler.scope`` and friends.
recorder = Recorder()
