"""The profiler's stream and relay against hostile input: deep or NaN records, foreign Host headers, a local
user who opens connections until the process has no file descriptor left."""

from __future__ import annotations

import http.client
import json
import math
import socket
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Iterator

import pytest

from loligo.errors import FormatError
from loligo.profiler import Frame, ThreadTrack
from loligo.profiler.stream import FORMAT_NAME, FORMAT_VERSION, ProfileServer, RecordDecoder, frame_record, read_stream
from loligo.profiler.viewer import EventStore, StreamRelay, ViewerServer


def _wait_for(condition, timeout: float = 15.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.02)


def _record(body: bytes) -> bytes:
    return len(body).to_bytes(4, "little") + body


_HELLO = _record(json.dumps({"type": "hello", "format": FORMAT_NAME, "version": FORMAT_VERSION, "pid": 1}).encode())
_GOOD_FRAME = _record(
    json.dumps({"type": "frame", "index": 0, "start_ns": 0, "end_ns": 10, "threads": [
        {"tid": 1, "name": "main", "scopes": [["tick", 0, 10, 0]], "counters": [["n", 5, 1.5]]}]}).encode()
)  # fmt: skip


class _FakeEngine:
    """A TCP server that sends each connection the next script of bytes (the last one repeats), then closes."""

    def __init__(self, scripts: list[bytes]) -> None:
        self.scripts = scripts
        self.connections = 0
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                sock, _ = self.listener.accept()
            except OSError:
                return
            with sock:
                sock.sendall(self.scripts[min(self.connections, len(self.scripts) - 1)])
                self.connections += 1
                time.sleep(0.2)

    def close(self) -> None:
        self.listener.close()


@pytest.fixture
def engine() -> Iterator[type[_FakeEngine]]:
    made: list[_FakeEngine] = []

    def make(scripts: list[bytes]) -> _FakeEngine:
        made.append(_FakeEngine(scripts))
        return made[-1]

    yield make  # type: ignore[misc]
    for e in made:
        e.close()


@pytest.mark.parametrize(
    ("record", "message"),
    [
        (b"[" * 200_000 + b"]" * 200_000, "nested deeper than"),
        (b'{"type": "frame", "index": 0, "start_ns": 0, "end_ns": 1, "threads": [{"tid": 1, "name": "m", '
         b'"scopes": [], "counters": [["c", 0, NaN]]}]}', "NaN is not a JSON number"),
        (b'{"type": "frame", "index": 0, "start_ns": 0, "end_ns": 1, "threads": [{"tid": 1, "name": "m", '
         b'"scopes": [], "counters": [["c", 0, 1e999]]}]}', "beyond the float range"),
        (b'{"type": "frame", "index": ' + b"9" * 5000 + b"}", "beyond the 64-bit range"),
        (b'{"type": "frame\\ud800"}', "lone surrogate"),
    ],
)  # fmt: skip
def test_a_hostile_record_is_a_format_error_and_the_relay_reconnects(engine, record: bytes, message: str) -> None:
    with pytest.raises(FormatError, match=message):
        RecordDecoder("test").feed(_HELLO + _record(record))
    fake = engine([_HELLO + _record(record), _HELLO + _GOOD_FRAME])
    store = EventStore("test", live=True)
    relay = StreamRelay("127.0.0.1", fake.port, store, retry_seconds=0.05)
    try:
        # The page is told what went wrong, then the relay connects again and the good frame arrives.
        _wait_for(lambda: message in store.status or store.since(0, None)["events"])
        _wait_for(lambda: fake.connections >= 2 and store.since(0, None)["events"])
        reply = store.since(0, None)
        assert any(e["name"] == "tick" for e in reply["events"])
        json.dumps(reply, allow_nan=False)
    finally:
        relay.close()


def test_the_relay_status_says_when_it_failed(engine) -> None:
    fake = engine([_HELLO + _record(b'{"type": "frame", "index": 0, "threads": []}')])
    store = EventStore("test", live=True)
    relay = StreamRelay("127.0.0.1", fake.port, store, retry_seconds=0.05)
    try:
        _wait_for(lambda: "last error" in store.status)
        assert store.status.startswith(f"the engine closed the stream; waiting for it at 127.0.0.1:{fake.port}")
    finally:
        relay.close()


def test_a_nan_counter_never_reaches_the_wire() -> None:
    frame = Frame(0, 0, 10, [ThreadTrack(1, "main", [], [("a", 1, math.nan), ("b", 2, math.inf), ("c", 3, 2.0)])])
    record = frame_record(frame)
    assert record["threads"][0]["counters"] == [["c", 3, 2.0]]
    json.dumps(record, allow_nan=False)


def test_the_viewer_refuses_a_foreign_host_header() -> None:
    with ViewerServer(EventStore("test", live=True)) as server:
        for host, status in (("evil.example", 403), (f"evil.example:{server.port}", 403), ("localhost", 200)):
            connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
            connection.putrequest("GET", "/api/events", skip_host=True)
            connection.putheader("Host", host)
            connection.endheaders()
            assert connection.getresponse().status == status
            connection.close()
        assert server.refused_hosts == 2


_EMFILE_SCRIPT = textwrap.dedent(
    """
    import resource, socket, time
    from loligo.profiler.stream import ProfileServer, read_stream

    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    resource.setrlimit(resource.RLIMIT_NOFILE, (64, hard))
    with ProfileServer(max_viewers=1000) as server:
        hogs = []
        try:
            while True:
                hogs.append(socket.create_connection(("127.0.0.1", server.port), timeout=1))
        except OSError:
            pass
        deadline = time.monotonic() + 10
        while server.refused == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        refused = server.refused
        for sock in hogs:
            sock.close()
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                record = next(read_stream("127.0.0.1", server.port, timeout=2))
                break
            except Exception:
                time.sleep(0.05)
        print(refused > 0, record["type"], server._thread.is_alive())
    """
)


def test_running_out_of_file_descriptors_does_not_stop_the_stream() -> None:
    result = subprocess.run([sys.executable, "-c", _EMFILE_SCRIPT], capture_output=True, text=True, timeout=40)
    assert result.stdout.split() == ["True", "hello", "True"], result.stderr


def test_viewers_over_the_cap_are_refused_and_counted() -> None:
    with ProfileServer(max_viewers=1) as server:
        first = socket.create_connection(("127.0.0.1", server.port))
        _wait_for(lambda: server.client_count == 1)
        second = socket.create_connection(("127.0.0.1", server.port))
        second.settimeout(10)
        assert second.recv(1) == b""
        assert server.refused == 1
        first.close()
        second.close()
        _wait_for(lambda: server.client_count == 0)
        assert next(read_stream("127.0.0.1", server.port))["type"] == "hello"
