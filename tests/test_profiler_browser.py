"""End to end in headless Chromium: the crowd (`loligo demo`) streams over TCP to `loligo profile view --connect`,
and the page draws its animation_player_kernel bars (then the same for the trace file of that run).

Set LOLIGO_UPDATE_DOCS=1 to also save the screenshot as docs/images/profiler.png.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from conftest import ROOT
from playwright.sync_api import BrowserContext, Page, sync_playwright

from loligo.data import compiled_clips

# As the project asks for a browser run on a shared machine: no GPU, no network, no first-run work.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
KERNEL_DRAWN = "profilerView.drawnBars().some(b => b.name === 'animation_player_kernel')"


@contextlib.contextmanager
def chromium_context(profile: Path, width: int, height: int) -> Iterator[BrowserContext]:
    """Debian's headless chromium with a fresh profile folder and a viewport of ``width`` x ``height``."""
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.fail("Debian's chromium is not installed: `make test` installs it (apt-get install -y chromium)")
    with sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(profile),
            executable_path=chromium,
            headless=True,
            args=CHROMIUM_FLAGS,
            viewport={"width": width, "height": height},
        )
        yield context
        context.close()


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Page]:
    with chromium_context(tmp_path_factory.mktemp("chromium-profile"), 1400, 640) as context:
        page = context.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        yield page
    assert errors == [], errors


@pytest.fixture()
def loligo_page() -> Iterator[Callable[..., str]]:
    """Start `loligo ARGS...` commands that serve a page; each call returns the URL that its first line prints."""
    processes = []

    def start(*args: str) -> str:
        proc = subprocess.Popen(
            [sys.executable, "-m", "loligo", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        processes.append(proc)
        line = proc.stdout.readline()
        found = re.search(r"http://127\.0\.0\.1:\d+/", line)
        assert found, f"no URL in {line!r}; stderr: {proc.stderr.read() if proc.poll() is not None else ''}"
        return found.group(0)

    yield start
    for proc in processes:
        proc.terminate()
        proc.wait(10)


@pytest.fixture()
def viewer(loligo_page: Callable[..., str]) -> Callable[..., str]:
    return lambda *args: loligo_page("profile", "view", *args)


@pytest.fixture()
def crowd(tmp_path: Path) -> Iterator:
    """Start `loligo demo` on an endless run streaming on a free port; returns (port, trace path, process)."""
    cache = tmp_path / "cache"
    compiled_clips(cache)  # compile the shipped clips before the engine starts, not while the page waits
    trace = tmp_path / "live.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "loligo", "demo", "--characters", "1000", "--frames", "0", "--fps", "30",
         "--threads", "2", "--profile-port", "0", "--profile", str(trace)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "LOLIGO_CACHE_DIR": str(cache)},
    )  # fmt: skip
    line = proc.stdout.readline()
    found = re.search(r"profiler stream on 127\.0\.0\.1:(\d+)", line)
    assert found, f"no port in {line!r}; stderr: {proc.stderr.read() if proc.poll() is not None else ''}"
    yield int(found.group(1)), trace, proc
    if proc.poll() is None:
        proc.kill()
        proc.wait(10)


def test_live_view_of_the_crowd_shows_kernel_bars(page: Page, viewer, crowd, tmp_path: Path) -> None:
    port, trace, engine = crowd
    page.goto(viewer("--connect", f"127.0.0.1:{port}"))
    page.wait_for_function(KERNEL_DRAWN, timeout=90_000)  # the first frame may wait for Numba to compile
    drawn_names = page.locator("#drawn-bars li").all_text_contents()
    assert {"AnimationPlayer::update", "SceneGraphManager::update", "scene_graph_kernel"} <= set(drawn_names)
    assert page.locator("#source").text_content() == f"live: 127.0.0.1:{port}"
    # Which thread takes a job depends on timing; as frames keep streaming in, the worker's kernels show up.
    page.wait_for_function(
        "profilerView.find('animation_player_kernel').some(b => b.thread === 'loligo-worker-0')", timeout=60_000
    )
    threads = {t["name"] for t in page.evaluate("profilerView.threads()")}
    assert {"MainThread", "loligo-worker-0"} <= threads
    # The player's ten kernel jobs run on the main thread (it helps while it waits) and on the worker.
    kernel_threads = page.evaluate("profilerView.find('animation_player_kernel').map(b => b.thread)")
    assert set(kernel_threads) == {"MainThread", "loligo-worker-0"}

    # Zooming with the wheel leaves follow mode and narrows the view around the pointer.
    box = page.locator("#canvas").bounding_box()
    before = page.evaluate("profilerView.range()")
    page.mouse.move(box["x"] + box["width"] * 0.6, box["y"] + 60)
    page.mouse.wheel(0, -400)
    page.wait_for_function(f"profilerView.range()[1] - profilerView.range()[0] < {before[1] - before[0]} * 0.7")
    assert not page.locator("#follow").is_checked()

    # Frame on one whole frame (the player's update to the end of the scene graph's) where the worker ran kernel
    # jobs too, then hover a kernel: the tooltip names it.
    page.evaluate(
        """() => {
             const onWorker = profilerView.find('animation_player_kernel').filter(k => k.thread !== 'MainThread');
             const graphs = profilerView.find('SceneGraphManager::update');
             const p = profilerView.find('AnimationPlayer::update').filter(p =>
               onWorker.some(k => k.ts >= p.ts && k.ts <= p.ts + p.dur) && graphs.some(g => g.ts > p.ts)).at(-1);
             const g = graphs.find(b => b.ts > p.ts);
             const pad = (g.ts + g.dur - p.ts) * 0.05;
             profilerView.setRange(p.ts - pad, g.ts + g.dur + pad);
           }"""
    )
    page.wait_for_timeout(200)
    bar = page.evaluate(
        "profilerView.drawnBars().filter(b => b.name === 'animation_player_kernel').sort((a, b) => b.w - a.w)[0]"
    )
    assert bar["w"] > 3
    box = page.locator("#canvas").bounding_box()
    page.mouse.move(box["x"] + bar["x"] + bar["w"] / 2, box["y"] + bar["y"] + bar["h"] / 2)
    tooltip = page.locator("#tooltip")
    tooltip.wait_for(state="visible")
    text = tooltip.text_content()
    assert text.startswith("animation_player_kernel\nduration: ") and f"\ncore: {bar['core']}\n" in text

    # Dragging pans by the distance moved, keeping the zoom.
    t0, t1 = page.evaluate("profilerView.range()")
    page.mouse.move(box["x"] + 700, box["y"] + 30)
    page.mouse.down()
    page.mouse.move(box["x"] + 500, box["y"] + 30, steps=5)
    page.mouse.up()
    u0, u1 = page.evaluate("profilerView.range()")
    assert u1 - u0 == pytest.approx(t1 - t0) and u0 - t0 == pytest.approx(200 / (box["width"] - 150) * (t1 - t0))
    page.mouse.move(box["x"] + 700, box["y"] + 30, steps=5)
    page.mouse.down()
    page.mouse.move(box["x"] + 900, box["y"] + 30, steps=5)
    page.mouse.up()
    page.mouse.move(box["x"] + bar["x"] + bar["w"] / 2, box["y"] + bar["y"] + bar["h"] / 2)
    tooltip.wait_for(state="visible")

    shot = tmp_path / "profiler.png"
    bottom = page.evaluate(
        "Math.max(...['canvas', 'tooltip'].map(id => document.getElementById(id).getBoundingClientRect().bottom))"
    )
    page.screenshot(path=str(shot), clip={"x": 0, "y": 0, "width": 1400, "height": bottom + 8})
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if os.environ.get("LOLIGO_UPDATE_DOCS") == "1":
        (ROOT / "docs" / "images").mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shot, ROOT / "docs" / "images" / "profiler.png")

    # Ctrl-C ends the run cleanly; the trace it wrote opens in the file viewer.
    engine.send_signal(signal.SIGINT)
    _, err = engine.communicate(timeout=60)
    assert engine.returncode == 0, err
    page.goto(viewer(str(trace)))
    page.wait_for_function(KERNEL_DRAWN, timeout=90_000)  # the first frame may wait for Numba to compile
    assert page.locator("#source").text_content() == f"file: {trace}"
    assert page.locator("#follow-label").is_hidden()
    assert {"MainThread", "loligo-worker-0"} <= {t["name"] for t in page.evaluate("profilerView.threads()")}
