"""The viewer's HTTP side: static page, event polling, and the live relay across an engine restart."""

from __future__ import annotations

import json
import re
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from typer.testing import CliRunner

from loligo.anim.runtime import CompressedClip
from loligo.cli.main import app
from loligo.data import compiled_clips
from loligo.engine.crowd import run_crowd
from loligo.profiler import Recorder
from loligo.profiler.chrome_trace import write_chrome_trace
from loligo.profiler.stream import ProfileServer
from loligo.profiler.viewer import EventStore, StreamRelay, ViewerServer, file_store


def _get(url: str) -> tuple[int, str, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=10) as reply:
            return reply.status, reply.headers["Content-Type"], reply.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.headers["Content-Type"], exc.read()


def _wait_for(condition, timeout: float = 15.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.02)


@pytest.fixture(scope="module")
def clips(tmp_path_factory: pytest.TempPathFactory) -> list[CompressedClip]:
    return compiled_clips(tmp_path_factory.mktemp("cache"))


def test_file_viewer_serves_the_page_and_the_trace_events(clips: list[CompressedClip], tmp_path: Path) -> None:
    rec = Recorder()
    frames: list = []
    rec.add_sink(frames.append)
    rec.enable()
    run_crowd(clips, characters=10, frames=2, threads=2, recorder=rec)
    trace = tmp_path / "run.json"
    write_chrome_trace(trace, frames)
    with ViewerServer(file_store(str(trace))) as server:
        status, kind, body = _get(server.url)
        assert status == 200 and kind.startswith("text/html") and b'<canvas id="canvas">' in body
        for name in ("viewer.js", "viewer.css"):
            assert _get(server.url + name)[0] == 200
        reply = json.loads(_get(server.url + "api/events?since=0")[2])
        assert reply["live"] is False and reply["source"] == str(trace) and reply["reset"] is True
        assert sum(e["ph"] == "X" for e in reply["events"]) == sum(f.scope_count() for f in frames)
        assert reply["status"] == f"{sum(f.scope_count() for f in frames)} scopes from {trace}"
        again = json.loads(_get(server.url + f"api/events?since={reply['next']}&generation={reply['generation']}")[2])
        assert again["events"] == [] and again["reset"] is False
        assert _get(server.url + "api/events?since=x")[0] == 400
        assert _get(server.url + "../pyproject.toml")[0] == 404


def test_live_relay_follows_the_engine_across_a_restart(clips: list[CompressedClip]) -> None:
    store = EventStore("test", live=True)
    rec = Recorder()
    with ProfileServer() as first:
        port = first.port
        relay = StreamRelay("127.0.0.1", port, store, retry_seconds=0.05)
        _wait_for(lambda: first.client_count == 1)
        rec.add_sink(first.publish)
        rec.enable()
        run_crowd(clips, characters=10, frames=3, threads=2, recorder=rec)
        _wait_for(lambda: store.since(0, None)["next"] == 3)
        reply = store.since(0, None)
        assert reply["status"] == f"connected to 127.0.0.1:{port}"
        kernels = [e for e in reply["events"] if e["name"] == "animation_player_kernel"]
        assert len(kernels) == 30 and all(e["ph"] == "X" and e["dur"] >= 0 for e in kernels)
        rec.remove_sink(first.publish)
    _wait_for(lambda: store.since(0, None)["status"].startswith("the engine closed the stream"))
    generation = store.generation

    # The engine comes back on the same port: the page is told to start over with the new run's events.
    with ProfileServer(port=port) as second:
        rec.add_sink(second.publish)
        _wait_for(lambda: store.generation == generation + 1)
        run_crowd(clips, characters=10, frames=1, threads=2, recorder=rec)
        _wait_for(lambda: len(store.since(0, store.generation)["events"]) > 0)
        reply = store.since(0, generation)
        assert reply["reset"] is True and reply["generation"] == generation + 1
        assert sum(e["name"] == "AnimationPlayer::update" for e in reply["events"]) == 1
    relay.close()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((), "give either a trace file or --connect HOST:PORT"),
        (("trace.json", "--connect", "127.0.0.1:1"), "give either a trace file or --connect HOST:PORT"),
        (("--connect", "nowhere"), "expected HOST:PORT (e.g. 127.0.0.1:7700), got 'nowhere'"),
    ],
)
def test_view_needs_exactly_one_valid_source(args: tuple[str, ...], message: str) -> None:
    result = CliRunner().invoke(app, ["profile", "view", *args])

    def squash(text: str) -> str:  # rich boxes and wraps the message: compare without layout
        return re.sub(r"[\s│╭╮╰╯─]+", "", text)

    assert result.exit_code == 2 and squash(message) in squash(result.output)
