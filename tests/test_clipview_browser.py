"""End to end in headless Chromium: `loligo view` on a BVH, a glTF with a skin, an ACL clip and a .lanim; the page
draws both skeletons, plays, scrubs, shows the error heat map and the sizes, and talks only to its own server.

Set LOLIGO_UPDATE_DOCS=1 to also save the screenshot of 01_01 as docs/images/clipview.png.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from conftest import DATA, ROOT
from playwright.sync_api import BrowserContext, Page
from test_profiler_browser import chromium_context, loligo_page  # noqa: F401 (a fixture)

import loligo
from loligo.anim.error import measure_error
from loligo.io import load_clip

READY = "window.clipView && (clipView.ready || clipView.error)"
CLEAR_COLOUR = (0x16, 0x18, 0x1D)
# Pixels around a joint of the 3D view that differ from the clear colour: drawn, located and read in one task (the
# WebGL canvas is copied right after the render, while its drawing buffer is still there, and before playback moves).
COUNT_DRAWN = """([name, bone, r, clear]) => {
  clipView.redraw();
  const { x, y } = clipView.screenPoint(name, bone);
  const scene = document.getElementById('scene'), dpr = window.devicePixelRatio;
  const copy = Object.assign(document.createElement('canvas'), { width: scene.width, height: scene.height });
  const ctx = copy.getContext('2d');
  ctx.drawImage(scene, 0, 0);
  const data = ctx.getImageData(Math.round(x * dpr) - r, Math.round(y * dpr) - r, 2 * r + 1, 2 * r + 1).data;
  let drawn = 0;
  for (let i = 0; i < data.length; i += 4) {
    const d = Math.abs(data[i] - clear[0]) + Math.abs(data[i + 1] - clear[1]) + Math.abs(data[i + 2] - clear[2]);
    if (d > 30) drawn += 1;
  }
  return drawn;
}"""


@pytest.fixture(scope="module")
def context(tmp_path_factory: pytest.TempPathFactory) -> Iterator[BrowserContext]:
    with chromium_context(tmp_path_factory.mktemp("chromium-profile"), 1400, 980) as context:
        yield context


@pytest.fixture()
def page(context: BrowserContext) -> Iterator[Page]:
    """A page whose requests and console errors are logged; the test ends by checking both."""
    page = context.new_page()
    page.requests, page.errors = [], []
    page.on("request", lambda request: page.requests.append(request.url))
    page.on("console", lambda msg: page.errors.append(msg.text) if msg.type == "error" else None)
    page.on("pageerror", lambda exc: page.errors.append(str(exc)))
    yield page
    assert page.errors == []
    assert page.requests and all(re.match(r"http://127\.0\.0\.1:\d+/", url) for url in page.requests), page.requests
    page.close()


@pytest.fixture()
def viewer(loligo_page: Callable[..., str]) -> Callable[..., str]:  # noqa: F811 (the fixture imported above)
    return lambda *args: loligo_page("view", *args, "--no-browser")


def _open(page: Page, url: str) -> dict:
    page.goto(url)
    page.wait_for_function(READY, timeout=60_000)
    assert page.evaluate("clipView.error") is None
    return page.evaluate("clipView.meta")


def _drawn_at_joint(page: Page, skeleton: str, bone: int, radius: int = 3) -> int:
    """How many pixels in the square of ``radius`` around the joint are not the clear colour."""
    return page.evaluate(COUNT_DRAWN, [skeleton, bone, radius, CLEAR_COLOUR])


def _check_heat_map(page: Page, meta: dict, reference, candidate, shell: float) -> None:
    """One column per sample, one row per bone, and its maximum is the library's measure_error maximum."""
    report = measure_error(reference, candidate, shell=shell)
    heat = page.evaluate("clipView.heatmap()")
    assert (heat["columns"], heat["rows"]) == (meta["samples"], meta["parents"].__len__()) == report.errors.shape
    assert heat["max"] == pytest.approx(report.max, abs=1e-6)
    assert (heat["maxSample"], heat["maxBone"]) == (report.worst_sample, report.worst_bone)


def test_a_bvh_compressed_at_1cm_plays_both_skeletons_with_the_heat_map(page: Page, viewer, tmp_path: Path) -> None:
    path = DATA / "bvh" / "01_01.bvh"
    meta = _open(page, viewer(str(path), "--error", "1cm"))
    clip = load_clip(path)
    assert (meta["samples"], len(meta["parents"])) == (2752, 31)
    print(f"\n01_01 (2752 samples x 31 bones): page loaded its data in {page.evaluate('clipView.loadMs'):.0f} ms")
    _check_heat_map(page, meta, clip, loligo.compress(clip, error=0.01).decompress(), shell=0.03)
    assert page.locator("#error-caption").text_content().startswith("max 0.99")
    assert "bound 1.000 cm" in page.locator("#heat-legend").text_content()

    # Both skeletons stand where the page says they are.
    worst = meta["error"]["worst_bone"]
    assert _drawn_at_joint(page, "reference", 0) > 5 and _drawn_at_joint(page, "candidate", worst) > 5
    assert meta["bone_names"][worst] in page.locator("#legend").text_content()

    # It plays; pausing holds the frame; scrubbing the slider moves the pose.
    page.wait_for_function("clipView.frame() > 10", timeout=60_000)
    page.click("#play")
    held = page.evaluate("clipView.frame()")
    page.wait_for_timeout(200)
    assert page.evaluate("clipView.frame()") == held
    box = page.locator("#scrub").bounding_box()
    page.mouse.click(box["x"] + box["width"] * 0.25, box["y"] + box["height"] / 2)
    early, early_pose = page.evaluate("clipView.frame()"), page.evaluate("clipView.pose('reference')")
    page.mouse.click(box["x"] + box["width"] * 0.75, box["y"] + box["height"] / 2)
    late, late_pose = page.evaluate("clipView.frame()"), page.evaluate("clipView.pose('reference')")
    assert early == pytest.approx(0.25 * 2751, abs=30) and late == pytest.approx(0.75 * 2751, abs=30)
    assert max(abs(a - b) for a, b in zip(early_pose, late_pose, strict=True)) > 0.01
    assert f"frame {late} / 2751" in page.locator("#clock").text_content()
    page.click("#step-forward")
    assert page.evaluate("clipView.frame()") == late + 1
    page.click("#step-back")
    assert page.evaluate("clipView.frame()") == late

    # Hovering a heat map cell moves the timeline to its sample and names the bone.
    heat = page.locator("#heatmap-overlay").bounding_box()
    sample, bone = 1000, 7
    page.mouse.move(heat["x"] + (sample + 0.5) / 2752 * heat["width"], heat["y"] + (bone + 0.5) / 31 * heat["height"])
    page.wait_for_function(f"clipView.frame() === {sample}", timeout=60_000)
    assert page.locator("#tooltip").text_content().startswith(f"{meta['bone_names'][bone]}\nsample {sample}")

    # Side by side: the compressed skeleton stands apart from the raw one.
    page.check("input[name=layout][value=side]")
    page.evaluate("clipView.setFrame(clipView.frame())")
    ref, cand = (page.evaluate(f"clipView.screenPoint('{s}', 0)") for s in ("reference", "candidate"))
    assert abs(ref["x"] - cand["x"]) > 50
    page.check("input[name=layout][value=overlay]")
    # The size panel: raw against compressed and the ratio, as `loligo stats` counts them.
    assert "ratio" in page.locator("#ratio").text_content() and page.locator(".parts tr").count() >= 5

    page.evaluate("clipView.setFrame(1500)")
    page.mouse.move(heat["x"] + 1500.5 / 2752 * heat["width"], heat["y"] + (worst + 0.5) / 31 * heat["height"])
    page.wait_for_timeout(100)
    shot = tmp_path / "clipview.png"
    page.screenshot(path=str(shot))
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if os.environ.get("LOLIGO_UPDATE_DOCS") == "1":
        (ROOT / "docs" / "images").mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shot, ROOT / "docs" / "images" / "clipview.png")


def test_a_lanim_against_its_source_and_alone(page: Page, viewer, tmp_path: Path) -> None:
    path = DATA / "bvh" / "12_01.bvh"
    clip = load_clip(path)
    lanim = tmp_path / "12_01.lanim"
    loligo.compress(clip, error=0.002, source=path.name).save(lanim)
    compressed = loligo.CompressedClip.load(lanim)
    meta = _open(page, viewer(str(path), "--compare", str(lanim)))
    assert meta["candidate"]["label"] == "12_01.lanim"
    _check_heat_map(page, meta, clip, compressed.decompress(), shell=compressed.shell)
    assert _drawn_at_joint(page, "candidate", 0) > 5

    meta = _open(page, viewer(str(lanim)))
    assert meta["format"] == "lanim" and meta["candidate"] is None
    assert page.locator("#errors").is_hidden() and page.evaluate("clipView.heatmap()") is None
    ratio = clip.raw_size / compressed.sizes()["compressed"]
    assert f"ratio {ratio:.2f} : 1" in page.locator("#ratio").text_content()
    assert _drawn_at_joint(page, "reference", 0) > 5


def test_a_gltf_with_a_skin_draws_its_mesh(page: Page, viewer) -> None:
    path = DATA / "gltf" / "cesium_man.gltf"
    meta = _open(page, viewer(str(path), "--error", "1cm"))
    assert meta["skin"]["vertices"] > 1000 and page.locator("#mesh-label").is_visible()
    clip = load_clip(path)
    _check_heat_map(page, meta, clip, loligo.compress(clip, error=0.01).decompress(), shell=0.03)
    # The mesh covers more of the view than the skeleton alone: turning it off clears pixels around the hips.
    page.evaluate("clipView.setFrame(10)")
    with_mesh = _drawn_at_joint(page, "reference", 0, radius=40)
    page.uncheck("#mesh")
    without_mesh = _drawn_at_joint(page, "reference", 0, radius=40)
    assert with_mesh > without_mesh > 0
    # Lines instead of capsules still draw the skeleton.
    page.uncheck("#capsules")
    assert _drawn_at_joint(page, "reference", 0) > 0


def test_an_acl_clip_and_a_folder_to_pick_from(page: Page, viewer, tmp_path: Path) -> None:
    acl = DATA / "acl" / "09_02.acl.sjson"
    shutil.copy(acl, tmp_path / acl.name)
    shutil.copy(DATA / "bvh" / "pybvh_bvh_test2.bvh", tmp_path / "walk.bvh")
    meta = _open(page, viewer(str(tmp_path), "--error", "1cm"))
    assert meta["file"] == acl.name and meta["format"] == "acl"
    clip = load_clip(acl)
    _check_heat_map(page, meta, clip, loligo.compress(clip, error=0.01).decompress(), shell=0.03)
    assert _drawn_at_joint(page, "reference", 0) > 5
    assert page.locator("#clip-picker option").all_text_contents() == [acl.name, "walk.bvh"]
    page.select_option("#clip-picker", label="walk.bvh")
    page.wait_for_function("clipView.ready && clipView.meta.file === 'walk.bvh'", timeout=60_000)
    assert page.evaluate("clipView.heatmap().columns") == load_clip(tmp_path / "walk.bvh").num_samples
