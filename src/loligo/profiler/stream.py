"""The profiler's TCP stream: the engine serves each frame to every connected viewer.

Wire format (see docs/profiler.md): a sequence of records, each a 4-byte little-endian unsigned length
followed by that many bytes of UTF-8 JSON (one object with a ``"type"``):

- ``{"type": "hello", "format": "loligo-profile", "version": 1, "pid": 123}`` first, once per connection;
- ``{"type": "frame", "index": i, "start_ns": t0, "end_ns": t1, "threads": [{"tid": n, "name": s,
  "scopes": [[name, start_ns, end_ns, core], ...], "counters": [[name, time_ns, value], ...]}, ...]}``;
- ``{"type": "dropped", "frames": n}`` before a frame when frames were dropped for this viewer (``n`` in total).

The engine thread only appends the frame to a bounded queue; one sender thread per server encodes it and
writes it to non-blocking sockets. A viewer that reads too slowly has frames dropped (and counted); a viewer
that disconnects is removed. Neither ever blocks or fails the engine.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import selectors
import socket
import struct
import threading
import time
from collections import deque
from collections.abc import Iterator
from typing import Any, NoReturn

from loligo.errors import FormatError, LoligoError
from loligo.io.json_limits import parse_json
from loligo.profiler.recorder import Frame, ThreadTrack

FORMAT_NAME = "loligo-profile"
FORMAT_VERSION = 1
MAX_RECORD_BYTES = 64 << 20  # a frame of a million scopes is ~50 MB; anything larger is a corrupt length
MAX_RECORD_DEPTH = 8  # a frame record nests 5 deep (record, threads, thread, scopes, scope)
MAX_VIEWERS = 64
ACCEPT_BACKOFF_SECONDS = 0.1
_LENGTH = struct.Struct("<I")


def encode_record(record: dict[str, Any]) -> bytes:
    """One wire record: length prefix + compact UTF-8 JSON."""
    body = json.dumps(record, separators=(",", ":"), ensure_ascii=False).encode()
    return _LENGTH.pack(len(body)) + body


def hello_record() -> dict[str, Any]:
    return {"type": "hello", "format": FORMAT_NAME, "version": FORMAT_VERSION, "pid": os.getpid()}


def frame_record(frame: Frame) -> dict[str, Any]:
    """The JSON record of a frame (scopes and counters as arrays to keep records small); a counter sample that
    is NaN or infinite is left out (JSON has no such number and a plot no such point)."""
    return {
        "type": "frame",
        "index": frame.index,
        "start_ns": frame.start_ns,
        "end_ns": frame.end_ns,
        "threads": [
            {
                "tid": t.tid,
                "name": t.name,
                "scopes": [list(s) for s in t.scopes],
                "counters": [list(c) for c in t.counters if math.isfinite(c[2])],
            }
            for t in frame.threads
        ],
    }


class RecordDecoder:
    """Split a byte stream into records; ``source`` names the stream in error messages."""

    def __init__(self, source: str) -> None:
        self.source = source
        self._buffer = bytearray()
        self._offset = 0  # stream offset of the start of _buffer
        self.records = 0

    def feed(self, data: bytes) -> list[dict[str, Any]]:
        """Add received bytes; return the records completed by them (a partial record waits for more)."""
        self._buffer += data
        out = []
        while len(self._buffer) >= _LENGTH.size:
            (length,) = _LENGTH.unpack_from(self._buffer)
            if length > MAX_RECORD_BYTES:
                raise FormatError(
                    f"record length {length} is over the {MAX_RECORD_BYTES}-byte limit",
                    self.source,
                    f"offset {self._offset}",
                )
            end = _LENGTH.size + length
            if len(self._buffer) < end:
                break
            out.append(self._parse(bytes(self._buffer[_LENGTH.size : end])))
            del self._buffer[:end]
            self._offset += end
            self.records += 1
        return out

    def _parse(self, body: bytes) -> dict[str, Any]:
        where = f"record at offset {self._offset}"
        record = parse_json(body, self.source, where, max_depth=MAX_RECORD_DEPTH)
        if not isinstance(record, dict) or not isinstance(record.get("type"), str):
            raise FormatError('expected a JSON object with a string "type"', self.source, where)
        return record


def _is_int(value: object) -> bool:
    return type(value) is int


def _is_number(value: object) -> bool:
    return type(value) in (int, float)


def frame_from_record(record: dict[str, Any], source: str) -> Frame:
    """Check a ``"frame"`` record and build the Frame; a bad field raises FormatError with its JSON pointer."""

    def fail(pointer: str, expected: str) -> NoReturn:
        raise FormatError(f"expected {expected}", source, f"frame {record.get('index', '?')} {pointer}")

    for key in ("index", "start_ns", "end_ns"):
        if not _is_int(record.get(key)):
            fail(f"/{key}", "an integer")
    if record["index"] < 0:
        fail("/index", "a non-negative integer")
    if record["end_ns"] < record["start_ns"]:
        fail("/end_ns", "end_ns >= start_ns")
    threads_in = record.get("threads")
    if not isinstance(threads_in, list):
        fail("/threads", "an array")
    threads = []
    for i, t in enumerate(threads_in):
        at = f"/threads/{i}"
        if not isinstance(t, dict):
            fail(at, "an object")
        if not _is_int(t.get("tid")):
            fail(f"{at}/tid", "an integer")
        if not isinstance(t.get("name"), str):
            fail(f"{at}/name", "a string")
        scopes_in, counters_in = t.get("scopes"), t.get("counters")
        if not isinstance(scopes_in, list):
            fail(f"{at}/scopes", "an array")
        if not isinstance(counters_in, list):
            fail(f"{at}/counters", "an array")
        scopes = []
        for j, s in enumerate(scopes_in):
            ok = (
                isinstance(s, list)
                and len(s) == 4
                and isinstance(s[0], str)
                and all(_is_int(v) for v in s[1:])
                and s[2] >= s[1]
            )
            if not ok:
                fail(f"{at}/scopes/{j}", "[name, start_ns, end_ns >= start_ns, core]")
            scopes.append(tuple(s))
        counters = []
        for j, c in enumerate(counters_in):
            ok = isinstance(c, list) and len(c) == 3 and isinstance(c[0], str) and _is_int(c[1]) and _is_number(c[2])
            if not ok:
                fail(f"{at}/counters/{j}", "[name, time_ns, value]")
            counters.append(tuple(c))
        threads.append(ThreadTrack(t["tid"], t["name"], scopes, counters))
    return Frame(record["index"], record["start_ns"], record["end_ns"], threads)


class _Client:
    __slots__ = ("sock", "peer", "queue", "pending", "dropped", "dropped_reported")

    def __init__(self, sock: socket.socket, peer: str) -> None:
        self.sock = sock
        self.peer = peer
        self.queue: deque[bytes] = deque()
        self.pending = memoryview(b"")  # the record being written (never dropped half-way)
        self.dropped = 0
        self.dropped_reported = 0


class ProfileServer:
    """Serve frames to every viewer that connects to ``host:port`` (port 0 picks a free one: see ``port``).

    ``max_queued`` bounds both the frames waiting to be encoded and the records waiting for each viewer;
    at most ``max_viewers`` are served at once, further connections are closed and counted in ``refused``
    (as are those the process has no file descriptor for: accepting pauses briefly and resumes).
    Use as a sink: ``recorder.add_sink(server.publish)``; ``close()`` (or ``with``) stops it.
    """

    def __init__(
        self, host: str = "127.0.0.1", port: int = 0, max_queued: int = 64, max_viewers: int = MAX_VIEWERS
    ) -> None:
        try:
            self._listener = socket.create_server((host, port))
        except OSError as exc:
            raise LoligoError(f"cannot listen for profiler viewers on {host}:{port}: {exc.strerror or exc}") from None
        self._listener.setblocking(False)
        self.host = host
        self.port: int = self._listener.getsockname()[1]
        self.max_queued = max_queued
        self.dropped = 0  # frames dropped before encoding (sender thread behind); per viewer: client_stats()
        self.max_viewers = max_viewers
        self.refused = 0  # connections refused: over max_viewers, or no file descriptor left to accept them
        self._accept_paused_until = 0.0
        self._inbox: deque[Frame] = deque()
        self._wake_recv, self._wake_send = socket.socketpair()
        self._wake_recv.setblocking(False)
        self._wake_send.setblocking(False)
        self._clients: dict[socket.socket, _Client] = {}
        self._closing = False
        # Made here, not on the thread: with no descriptor left this fails now, as one error, not in the thread.
        self._selector = selectors.DefaultSelector()
        self._selector.register(self._listener, selectors.EVENT_READ, "accept")
        self._selector.register(self._wake_recv, selectors.EVENT_READ, "wake")
        self._thread = threading.Thread(target=self._run, name="profiler-stream", daemon=True)
        self._thread.start()

    def __enter__(self) -> ProfileServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def client_count(self) -> int:
        return len(self._clients)

    def client_stats(self) -> list[dict[str, Any]]:
        """Per connected viewer: its ``"peer"`` address ``"host:port"``, frames ``"dropped"`` for it and records
        still ``"queued"``."""
        return [{"peer": c.peer, "dropped": c.dropped, "queued": len(c.queue)} for c in list(self._clients.values())]

    def publish(self, frame: Frame) -> None:
        """Queue a frame for every viewer; never blocks (when the queue is full the frame is dropped and counted)."""
        if self._closing:
            return
        if len(self._inbox) >= self.max_queued:
            self.dropped += 1
            return
        self._inbox.append(frame)
        self._wake()

    def _wake(self) -> None:
        # A full socketpair buffer means a wake-up is already pending.
        with contextlib.suppress(BlockingIOError, OSError):
            self._wake_send.send(b"\0")

    def close(self) -> None:
        """Stop the sender thread and close every connection."""
        if self._closing:
            return
        self._closing = True
        self._wake()
        self._thread.join()
        for sock in list(self._clients):
            sock.close()
        self._clients.clear()
        self._listener.close()
        self._wake_recv.close()
        self._wake_send.close()

    def _run(self) -> None:
        selector = self._selector
        try:
            while not self._closing:
                timeout = 1.0
                if self._accept_paused_until:
                    timeout = self._accept_paused_until - time.monotonic()
                    if timeout <= 0:
                        selector.register(self._listener, selectors.EVENT_READ, "accept")
                        self._accept_paused_until = 0.0
                        timeout = 1.0
                for key, mask in selector.select(timeout=timeout):
                    if key.data == "accept":
                        self._accept(selector)
                    elif key.data == "wake":
                        with contextlib.suppress(BlockingIOError):
                            self._wake_recv.recv(4096)
                    else:
                        client = key.data
                        if mask & selectors.EVENT_READ:
                            self._read(selector, client)
                        if mask & selectors.EVENT_WRITE and client.sock in self._clients:
                            self._write(selector, client)
                self._distribute(selector)
        finally:
            selector.close()

    def _accept(self, selector: selectors.BaseSelector) -> None:
        try:
            sock, address = self._listener.accept()
        except BlockingIOError:
            return
        except OSError:
            # Out of file descriptors (EMFILE) or kernel memory: the pending connection stays queued and the
            # listener readable, so stop watching it for a while instead of spinning; then accept again.
            self.refused += 1
            selector.unregister(self._listener)
            self._accept_paused_until = time.monotonic() + ACCEPT_BACKOFF_SECONDS
            return
        if len(self._clients) >= self.max_viewers:
            self.refused += 1
            sock.close()
            return
        sock.setblocking(False)
        client = _Client(sock, f"{address[0]}:{address[1]}")
        client.queue.append(encode_record(hello_record()))
        self._clients[sock] = client
        selector.register(sock, selectors.EVENT_READ | selectors.EVENT_WRITE, client)

    def _remove(self, selector: selectors.BaseSelector, client: _Client) -> None:
        selector.unregister(client.sock)
        del self._clients[client.sock]
        client.sock.close()

    def _read(self, selector: selectors.BaseSelector, client: _Client) -> None:
        # Viewers send nothing; a readable socket means it closed (b"") or reset.
        try:
            data = client.sock.recv(4096)
        except BlockingIOError:
            return
        except OSError:
            data = b""
        if not data:
            self._remove(selector, client)

    def _write(self, selector: selectors.BaseSelector, client: _Client) -> None:
        try:
            while True:
                if not client.pending:
                    if not client.queue:
                        selector.modify(client.sock, selectors.EVENT_READ, client)
                        return
                    client.pending = memoryview(client.queue.popleft())
                sent = client.sock.send(client.pending)
                client.pending = client.pending[sent:]
        except BlockingIOError:
            return
        except OSError:
            self._remove(selector, client)

    def _distribute(self, selector: selectors.BaseSelector) -> None:
        while self._inbox:
            frame = self._inbox.popleft()
            if not self._clients:
                continue
            data = encode_record(frame_record(frame))
            for client in list(self._clients.values()):
                if len(client.queue) >= self.max_queued:
                    client.dropped += 1
                    continue
                if client.dropped != client.dropped_reported:
                    client.queue.append(encode_record({"type": "dropped", "frames": client.dropped}))
                    client.dropped_reported = client.dropped
                client.queue.append(data)
                selector.modify(client.sock, selectors.EVENT_READ | selectors.EVENT_WRITE, client)


def read_stream(host: str, port: int, timeout: float = 5.0) -> Iterator[dict[str, Any]]:
    """Connect to an engine's profiler stream and yield its records until it closes.

    Checks the hello record; raises LoligoError when the connection fails and FormatError on a bad stream.
    """
    source = f"profiler stream {host}:{port}"
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as exc:
        raise LoligoError(f"cannot connect to the {source}: {exc.strerror or exc}") from None
    decoder = RecordDecoder(source)
    with sock:
        sock.settimeout(None)
        first = True
        while True:
            try:
                data = sock.recv(1 << 16)
            except OSError:
                return
            if not data:
                return
            for record in decoder.feed(data):
                if first:
                    if record.get("type") != "hello" or record.get("format") != FORMAT_NAME:
                        raise FormatError(f'expected a "{FORMAT_NAME}" hello record first', source, "offset 0")
                    if record.get("version") != FORMAT_VERSION:
                        raise FormatError(
                            f"unsupported version {record.get('version')!r}; expected {FORMAT_VERSION}",
                            source,
                            "offset 0",
                        )
                    first = False
                yield record
