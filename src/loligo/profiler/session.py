"""One profiling run of an engine loop: enable the recorder, stream to viewers, export a Chrome trace at the end.

This is what an engine's ``--profile-port`` / ``--profile out.json`` options plug into.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from dataclasses import dataclass, field

from loligo.profiler.chrome_trace import write_chrome_trace
from loligo.profiler.recorder import Frame, Recorder
from loligo.profiler.recorder import recorder as process_recorder
from loligo.profiler.stream import ProfileServer


@dataclass
class Session:
    """A running session: ``server`` (None without a port; ``server.port`` is the real port), ``frames`` kept for
    the trace file (empty without one)."""

    server: ProfileServer | None
    frames: list[Frame] = field(default_factory=list)

    @property
    def port(self) -> int | None:
        return self.server.port if self.server else None


@contextlib.contextmanager
def session(
    port: int | None = None,
    host: str = "127.0.0.1",
    trace_path: str | os.PathLike[str] | None = None,
    recorder: Recorder = process_recorder,
) -> Iterator[Session]:
    """Record with ``recorder`` for the duration of the block.

    ``port``: serve frames over TCP on ``host:port`` (0 picks a free port); ``trace_path``: keep every frame and
    write them as Chrome trace JSON when the block ends. The caller calls ``frame_end()`` once per frame.
    """
    server = ProfileServer(host, port) if port is not None else None
    run = Session(server)
    if server:
        recorder.add_sink(server.publish)
    if trace_path is not None:
        recorder.add_sink(run.frames.append)
    recorder.enable()
    try:
        yield run
    finally:
        recorder.disable()
        if server:
            recorder.remove_sink(server.publish)
            server.close()
        if trace_path is not None:
            recorder.remove_sink(run.frames.append)
            write_chrome_trace(trace_path, run.frames)
