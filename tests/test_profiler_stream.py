"""The TCP stream: record format round trip and failure modes, and a server that never lets a viewer stall it."""

from __future__ import annotations

import json
import socket
import struct
import threading
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from loligo.data import compiled_clips
from loligo.engine.crowd import run_crowd
from loligo.errors import FormatError, LoligoError
from loligo.profiler import Frame, Recorder, ThreadTrack
from loligo.profiler.stream import (
    ProfileServer,
    RecordDecoder,
    encode_record,
    frame_from_record,
    frame_record,
    read_stream,
)

_ints = st.integers(min_value=0, max_value=2**62)
_names = st.text(max_size=20)


@st.composite
def frames(draw: st.DrawFn) -> Frame:
    start = draw(_ints)
    threads = []
    for tid in draw(st.lists(st.integers(1, 2**31), unique=True, max_size=3)):
        scopes = []
        for name, a, d, core in draw(st.lists(st.tuples(_names, _ints, _ints, st.integers(-1, 255)), max_size=5)):
            scopes.append((name, a, a + d, core))
        counters = draw(
            st.lists(
                st.tuples(
                    _names,
                    _ints,
                    st.one_of(st.integers(-(2**40), 2**40), st.floats(allow_nan=False, allow_infinity=False)),
                ),
                max_size=3,
            )
        )
        threads.append(ThreadTrack(tid, draw(_names), scopes, counters))
    return Frame(draw(st.integers(0, 2**31)), start, start + draw(_ints), threads)


def _wait_for(condition, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.01)


@settings(max_examples=60, deadline=None)
@given(st.lists(frames(), max_size=4), st.lists(st.integers(1, 50), min_size=1))
def test_records_round_trip_however_the_bytes_are_split(frame_list: list[Frame], cuts: list[int]) -> None:
    data = b"".join(encode_record(frame_record(f)) for f in frame_list)
    decoder = RecordDecoder("<test>")
    records, pos, i = [], 0, 0
    while pos < len(data):
        step = cuts[i % len(cuts)]
        records += decoder.feed(data[pos : pos + step])
        pos, i = pos + step, i + 1
    assert [frame_from_record(r, "<test>") for r in records] == frame_list


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=300))
def test_random_bytes_give_records_or_format_error(data: bytes) -> None:
    try:
        for record in RecordDecoder("<random>").feed(data):
            if record["type"] == "frame":
                frame_from_record(record, "<random>")
    except FormatError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("<random>: ")


@settings(max_examples=200, deadline=None)
@given(frames(), st.data())
def test_edited_frame_records_give_a_frame_or_format_error(frame: Frame, data: st.DataObject) -> None:
    record = json.loads(json.dumps(frame_record(frame)))
    # Replace one value anywhere in the record by a random JSON value.
    paths = []

    def walk(node: object, path: tuple) -> None:
        paths.append(path)
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, (*path, k))
        elif isinstance(node, list):
            for k, v in enumerate(node):
                walk(v, (*path, k))

    walk(record, ())
    path = data.draw(st.sampled_from(paths[1:]))
    value = data.draw(
        st.one_of(
            st.none(), st.booleans(), st.integers(-5, 5), st.text(max_size=3), st.lists(st.integers(), max_size=2)
        )
    )
    node = record
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    try:
        assert isinstance(frame_from_record(record, "<edited>"), Frame)
    except FormatError as exc:
        assert "\n" not in str(exc) and "<edited>: frame" in str(exc)


def test_truncated_stream_waits_and_oversized_length_is_an_error() -> None:
    data = encode_record({"type": "hello"}) + encode_record({"type": "frame"})
    decoder = RecordDecoder("<t>")
    assert decoder.feed(data[:-1]) == [{"type": "hello"}]
    assert decoder.feed(data[-1:]) == [{"type": "frame"}]
    with pytest.raises(FormatError, match=r"<t>: offset 0: record length 4294967295"):
        RecordDecoder("<t>").feed(struct.pack("<I", 0xFFFFFFFF))
    with pytest.raises(FormatError, match=r'offset 0: expected a JSON object with a string "type"'):
        RecordDecoder("<t>").feed(encode_record([1, 2]))  # type: ignore[arg-type]


def _collect(port: int, out: list, stop_after: int | None = None) -> threading.Thread:
    def run() -> None:
        for record in read_stream("127.0.0.1", port):
            out.append(record)
            if stop_after is not None and len(out) >= stop_after:
                return

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def test_every_viewer_gets_the_crowd_frames_in_order(tmp_path: Path) -> None:
    clips = compiled_clips(tmp_path)
    rec = Recorder()
    with ProfileServer() as server:
        assert server.port > 0
        a, b = [], []
        readers = [_collect(server.port, a, stop_after=6), _collect(server.port, b, stop_after=6)]
        _wait_for(lambda: server.client_count == 2)
        rec.add_sink(server.publish)
        rec.enable()
        run_crowd(clips, characters=20, frames=5, threads=2, recorder=rec)
        for reader in readers:
            reader.join(10)
    for records in (a, b):
        assert records[0]["type"] == "hello"
        got = [frame_from_record(r, "<t>") for r in records[1:]]
        assert [f.index for f in got] == [0, 1, 2, 3, 4]
        assert all(sum(s[0] == "animation_player_kernel" for t in f.threads for s in t.scopes) == 10 for f in got)


def _big_frame(index: int, scopes: int = 4000) -> Frame:
    return Frame(index, 0, 1, [ThreadTrack(1, "main", [(f"scope {i}", i, i + 1, 0) for i in range(scopes)], [])])


def test_a_stalled_viewer_has_frames_dropped_and_counted_while_others_keep_up() -> None:
    with ProfileServer(max_queued=4) as server:
        stalled = socket.socket()
        stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        stalled.connect(("127.0.0.1", server.port))
        live: list = []
        reader = _collect(server.port, live)
        _wait_for(lambda: server.client_count == 2)
        for i in range(60):
            server.publish(_big_frame(i))  # returns at once whatever the viewers do
            time.sleep(0.01)
        _wait_for(lambda: max(s["dropped"] for s in server.client_stats()) > 0)
        server.publish(_big_frame(60, scopes=1))
        _wait_for(lambda: any(r.get("index") == 60 for r in live))
        indices = [r["index"] for r in live if r["type"] == "frame"]
        assert indices == sorted(indices) and len(indices) + server.dropped >= 30

        # The stalled viewer reads again: it is told how many frames it missed, then gets new frames.
        stalled.settimeout(10)
        decoder, records = RecordDecoder("<stalled>"), []

        def read_stalled() -> None:
            while not any(r.get("index", 0) > 60 for r in records):
                records.extend(decoder.feed(stalled.recv(1 << 16)))

        catch_up = threading.Thread(target=read_stalled, daemon=True)
        catch_up.start()
        for i in range(61, 1000):
            if not catch_up.is_alive():
                break
            server.publish(_big_frame(i, scopes=1))
            time.sleep(0.02)
        catch_up.join()
        dropped = [r for r in records if r["type"] == "dropped"]
        peer = "{}:{}".format(*stalled.getsockname())
        (stats,) = [s for s in server.client_stats() if s["peer"] == peer]
        assert dropped and 0 < dropped[-1]["frames"] <= stats["dropped"]
        after = next(i for i, r in enumerate(records) if r is dropped[-1]) + 1
        # Frame 60 was published after the drops began: whether it is dropped too depends on the writer's timing.
        assert records[after]["type"] == "frame" and records[after]["index"] >= 60
        stalled.close()
        reader.join(0)


def test_a_vanished_viewer_is_removed_and_the_engine_goes_on() -> None:
    with ProfileServer() as server:
        gone = socket.create_connection(("127.0.0.1", server.port))
        live: list = []
        _collect(server.port, live)
        _wait_for(lambda: server.client_count == 2)
        gone.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))  # reset, not a clean close
        gone.close()
        for i in range(20):
            server.publish(_big_frame(i, scopes=200))
        _wait_for(lambda: server.client_count == 1)
        _wait_for(lambda: sum(r["type"] == "frame" for r in live) == 20)


def test_reader_errors_are_one_line_library_errors() -> None:
    with socket.create_server(("127.0.0.1", 0)) as listener:
        port = listener.getsockname()[1]

        def serve() -> None:
            conn, _ = listener.accept()
            with conn:
                conn.sendall(encode_record({"type": "frame"}))

        threading.Thread(target=serve, daemon=True).start()
        with pytest.raises(
            FormatError, match=rf'profiler stream 127.0.0.1:{port}: offset 0: expected a "loligo-profile" hello'
        ):
            list(read_stream("127.0.0.1", port))
    with pytest.raises(LoligoError, match=rf"cannot connect to the profiler stream 127.0.0.1:{port}"):
        list(read_stream("127.0.0.1", port, timeout=2))
