"""Chrome trace-event JSON (what Perfetto and chrome://tracing open) from profiler frames, and back.

Scopes become complete events (``"ph": "X"``, ``ts``/``dur`` in microseconds, ``args.core``), thread names
``"ph": "M"`` metadata, counters ``"ph": "C"``, frame markers global instant events (``"ph": "i"``, ``"s": "g"``).
The same events feed the web viewer, for a file and for a live stream alike.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from typing import Any

from loligo.errors import FormatError, LoligoError
from loligo.io.atomic import atomic_write
from loligo.io.json_limits import parse_json
from loligo.profiler.recorder import Frame

#: Event kinds the viewer understands; others in a loaded file are skipped.
VIEWER_PHASES = ("X", "M", "C", "i", "I")


def _us(ns: int) -> float:
    # Microseconds with ns precision: exact enough that nesting survives the round trip.
    return round(ns / 1000, 3)


class TraceEventWriter:
    """Turns frames into trace events; times relative to ``epoch_ns`` (default: the first frame's start)."""

    def __init__(self, pid: int | None = None, epoch_ns: int | None = None) -> None:
        self.pid = os.getpid() if pid is None else pid
        self.epoch_ns = epoch_ns
        self._thread_names: dict[int, str] = {}

    def frame_events(self, frame: Frame) -> list[dict[str, Any]]:
        """The events of one frame, led by thread-name metadata for threads new (or renamed) since the last frame."""
        if self.epoch_ns is None:
            self.epoch_ns = frame.start_ns
        epoch, pid = self.epoch_ns, self.pid
        events: list[dict[str, Any]] = []
        for track in frame.threads:
            if self._thread_names.get(track.tid) != track.name:
                self._thread_names[track.tid] = track.name
                events.append(
                    {"ph": "M", "name": "thread_name", "pid": pid, "tid": track.tid, "args": {"name": track.name}}
                )
        events.append(
            {"ph": "i", "s": "g", "name": "frame", "ts": _us(frame.start_ns - epoch), "pid": pid, "tid": 0}
            | {"args": {"index": frame.index}}
        )
        for track in frame.threads:
            tid = track.tid
            for name, start, end, core in track.scopes:
                events.append(
                    {
                        "ph": "X",
                        "name": name,
                        "ts": _us(start - epoch),
                        "dur": _us(end - start),
                        "pid": pid,
                        "tid": tid,
                        "args": {"core": core},
                    }
                )
            for name, time_ns, value in track.counters:
                if not math.isfinite(value):
                    continue  # JSON has no NaN or infinity (the stream leaves them out too)
                events.append(
                    {"ph": "C", "name": name, "ts": _us(time_ns - epoch), "pid": pid, "tid": tid}
                    | {"args": {"value": value}}
                )
        return events


def chrome_trace(frames: Iterable[Frame], pid: int | None = None) -> dict[str, Any]:
    """The whole trace as a JSON-ready object ``{"traceEvents": [...], "displayTimeUnit": "ms"}``."""
    writer = TraceEventWriter(pid)
    events: list[dict[str, Any]] = [
        {"ph": "M", "name": "process_name", "pid": writer.pid, "tid": 0, "args": {"name": "loligo"}}
    ]
    for frame in frames:
        events.extend(writer.frame_events(frame))
    return {"traceEvents": events, "displayTimeUnit": "ms"}


def write_chrome_trace(path: str | os.PathLike[str], frames: Iterable[Frame], pid: int | None = None) -> None:
    """Write the frames as a Chrome trace JSON file (atomically: a failure leaves no partial file)."""
    trace = chrome_trace(frames, pid)
    try:
        with atomic_write(path) as f:
            json.dump(trace, f, separators=(",", ":"))
    except OSError as exc:
        raise LoligoError(f"{os.fspath(path)}: cannot write: {exc.strerror or exc}") from None


def _number(value: object) -> bool:
    return type(value) is int or (type(value) is float and math.isfinite(value))


def _id(value: object) -> bool:
    return type(value) in (int, str)


def check_trace_events(trace: object, source: str) -> list[dict[str, Any]]:
    """Check a parsed trace (``{"traceEvents": [...]}`` or a bare array) and return the events the viewer draws.

    A malformed event raises FormatError naming its JSON pointer.
    """
    if isinstance(trace, dict):
        events, prefix = trace.get("traceEvents"), "/traceEvents"
        if not isinstance(events, list):
            raise FormatError('expected a "traceEvents" array', source, "/traceEvents")
    elif isinstance(trace, list):
        events, prefix = trace, ""
    else:
        raise FormatError('expected an object with "traceEvents" or an array of events', source, "/")
    kept = []
    for i, event in enumerate(events):
        at = f"{prefix}/{i}"
        if not isinstance(event, dict) or not isinstance(event.get("ph"), str):
            raise FormatError('expected an event object with a string "ph"', source, at)
        ph = event["ph"]
        if ph not in VIEWER_PHASES:
            continue
        args = event.get("args", {})
        if not isinstance(args, dict):
            raise FormatError("expected an object", source, f"{at}/args")
        if not isinstance(event.get("name"), str):
            raise FormatError("expected a string", source, f"{at}/name")
        for key in ("pid", "tid"):
            if key in event and not _id(event[key]):
                raise FormatError("expected an integer or a string", source, f"{at}/{key}")
        if ph == "M":
            if event["name"] == "thread_name" and not isinstance(args.get("name"), str):
                raise FormatError("expected a string", source, f"{at}/args/name")
            kept.append(event)
            continue
        if not _number(event.get("ts")):
            raise FormatError("expected a finite number (microseconds)", source, f"{at}/ts")
        if ph == "X":
            if not _number(event.get("dur")) or event["dur"] < 0:
                raise FormatError("expected a finite non-negative number (microseconds)", source, f"{at}/dur")
            if "core" in args and type(args["core"]) is not int:
                raise FormatError("expected an integer", source, f"{at}/args/core")
        if ph == "C":
            for key, value in args.items():
                if not _number(value):
                    raise FormatError("expected a finite number", source, f"{at}/args/{key}")
        kept.append(event)
    return kept


def load_chrome_trace(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Read a Chrome trace JSON file and return its checked events (see ``check_trace_events``)."""
    source = os.fspath(path)
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise FormatError(f"cannot read the file: {exc.strerror or exc}", source) from None
    # The guard keeps NaN, huge integers and lone surrogates out: the viewer sends these events on as JSON.
    return check_trace_events(parse_json(data, source), source)
