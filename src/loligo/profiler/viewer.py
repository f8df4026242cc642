"""The profiler's web viewer: a local HTTP server for the static page (``static/``) and the trace events.

The page polls ``/api/events?since=SEQ&generation=G`` and gets the Chrome trace events it has not seen yet.
For a file they are all there at once; for a live engine a relay thread reads the engine's TCP stream and
turns every frame into events as it arrives (reconnecting when the engine restarts).
"""

from __future__ import annotations

import threading
from collections import deque
from http import HTTPStatus
from typing import Any

from loligo.errors import FormatError, LoligoError
from loligo.localhttp import LocalServer, Query, Reply, Route, json_reply, packaged, text_reply
from loligo.profiler.chrome_trace import TraceEventWriter, load_chrome_trace
from loligo.profiler.stream import frame_from_record, read_stream


class EventStore:
    """Trace events in numbered chunks (one per frame when live), the last ``max_chunks`` kept.

    ``generation`` changes when the data starts over (the engine reconnected); the page then drops what it has.
    """

    def __init__(self, source: str, live: bool, max_chunks: int = 2000) -> None:
        self.source = source
        self.live = live
        self.status = "starting"
        self.dropped = 0
        self.generation = 0
        self._chunks: deque[tuple[int, list[dict[str, Any]]]] = deque(maxlen=max_chunks)
        self._next = 0
        self._lock = threading.Lock()

    def add(self, events: list[dict[str, Any]]) -> None:
        with self._lock:
            self._chunks.append((self._next, events))
            self._next += 1

    def restart(self) -> None:
        with self._lock:
            self._chunks.clear()
            self.generation += 1
            self.dropped = 0

    def since(self, seq: int, generation: int | None) -> dict[str, Any]:
        """The reply to a poll: events of chunks numbered ``seq`` and later (all of them after a restart)."""
        with self._lock:
            reset = generation != self.generation
            if reset:
                seq = 0
            events = [e for n, chunk in self._chunks if n >= seq for e in chunk]
            return {
                "generation": self.generation,
                "reset": reset,
                "next": self._next,
                "events": events,
                "live": self.live,
                "source": self.source,
                "status": self.status,
                "dropped": self.dropped,
            }


def file_store(path: str) -> EventStore:
    """A store holding the events of a Chrome trace file (raises FormatError for a bad file)."""
    events = load_chrome_trace(path)
    store = EventStore(path, live=False)
    store.add(events)
    store.status = f"{sum(e['ph'] == 'X' for e in events)} scopes from {path}"
    return store


class StreamRelay:
    """Reads an engine's profiler stream on a thread and fills ``store`` with each frame's events."""

    def __init__(self, host: str, port: int, store: EventStore, retry_seconds: float = 0.5) -> None:
        self.host, self.port, self.store = host, port, store
        self.retry_seconds = retry_seconds
        self.attempts = 0  # connections tried that ended (failed or closed by the engine)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="profiler-relay", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()

    def _run(self) -> None:
        source = f"profiler stream {self.host}:{self.port}"
        address = f"{self.host}:{self.port}"
        waiting, problem = f"waiting for the engine at {address}", ""
        while not self._stop.is_set():
            try:
                for record in read_stream(self.host, self.port):
                    kind = record["type"]
                    if kind == "hello":
                        self.store.restart()
                        writer = TraceEventWriter(pid=record.get("pid"))
                        self.store.status = f"connected to {address}"
                        waiting = f"the engine closed the stream; waiting for it at {address}"
                    elif kind == "frame":
                        self.store.add(writer.frame_events(frame_from_record(record, source)))
                    elif kind == "dropped" and isinstance(record.get("frames"), int):
                        self.store.dropped = record["frames"]
            except FormatError as exc:
                problem = f" (last error: {exc})"
            except LoligoError as exc:
                # Nothing listens there (yet, or any more): say so, and try again.
                waiting, problem = f"the engine at {address} is unreachable", f" ({str(exc).rsplit(': ', 1)[-1]})"
            except Exception as exc:  # a bug here must not leave the page saying "connected"
                problem = f" (the relay failed: {type(exc).__name__}: {exc}; reconnecting)"
            self.attempts += 1
            self.store.status = f"{waiting}{problem}; retrying every {self.retry_seconds:g} s (attempt {self.attempts})"
            self._stop.wait(self.retry_seconds)


def _events_route(store: EventStore) -> Route:
    def events(query: Query) -> Reply:
        try:
            seq = int(query.get("since", ["0"])[0])
            generation = int(query["generation"][0]) if "generation" in query else None
        except ValueError:
            return text_reply("since and generation must be integers", HTTPStatus.BAD_REQUEST)
        return json_reply(store.since(seq, generation))

    return events


class ViewerServer(LocalServer):
    """Serve the page and ``store`` on ``host:port`` (port 0 picks a free one) from a background thread."""

    def __init__(self, store: EventStore, host: str = "127.0.0.1", port: int = 0) -> None:
        static = "loligo.profiler"
        page = packaged(static, "static/index.html")
        routes = {"/": page, "/index.html": page, "/api/events": _events_route(store)}
        routes |= {f"/{name}": packaged(static, f"static/{name}") for name in ("viewer.js", "viewer.css")}
        super().__init__(routes, host, port, what="the viewer")
        self.store = store
