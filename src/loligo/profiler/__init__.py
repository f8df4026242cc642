"""The thread profiler: nested scopes per thread with the core each started on, counters and frame markers;
frames stream over TCP to the viewer and export to the Chrome trace-event format.

    from loligo import profiler

    with profiler.session(port=0, trace_path="out.json") as run:   # or profiler.enable()
        for _ in range(frames):
            with profiler.scope("AnimationPlayer::update"):
                ...
            profiler.counter("bones", 90000)
            profiler.frame_end()

While the profiler is off, ``scope`` returns one shared no-op context manager and nothing is recorded.
"""

from loligo.profiler.recorder import (
    NULL_SCOPE,
    CounterEvent,
    Frame,
    Recorder,
    ScopeEvent,
    ThreadTrack,
    current_core,
    recorder,
)
from loligo.profiler.session import Session, session

scope = recorder.scope
profiled = recorder.profiled
counter = recorder.counter
frame_end = recorder.frame_end
enable = recorder.enable
disable = recorder.disable
set_thread_name = recorder.set_thread_name
add_sink = recorder.add_sink
remove_sink = recorder.remove_sink


def is_enabled() -> bool:
    """True while the process-wide recorder is recording."""
    return recorder.enabled


__all__ = [
    "NULL_SCOPE",
    "CounterEvent",
    "Frame",
    "Recorder",
    "ScopeEvent",
    "Session",
    "ThreadTrack",
    "add_sink",
    "counter",
    "current_core",
    "disable",
    "enable",
    "frame_end",
    "is_enabled",
    "profiled",
    "recorder",
    "remove_sink",
    "scope",
    "session",
    "set_thread_name",
]
