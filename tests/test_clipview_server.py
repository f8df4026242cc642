"""The clip viewer's server and data: what the page receives, and what it refuses (paths, Host headers)."""

from __future__ import annotations

import json
import re
import shutil
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import loligo
from loligo.anim.clip import Clip
from loligo.anim.error import measure_error
from loligo.anim.skeleton import Skeleton
from loligo.cli.main import app
from loligo.clipview.data import ClipView, positions
from loligo.clipview.server import ClipLibrary, serve
from loligo.io import load_clip
from loligo.io.gltf_skin import read_gltf_skin
from loligo.localhttp import LocalServer
from loligo.math.quat import quat_normalize

BVH = DATA / "bvh" / "pybvh_bvh_test2.bvh"


def _request(port: int, target: str, host: str | None = None) -> tuple[int, bytes]:
    """Send one GET with exactly this request target and Host header (None: no Host); status and body."""
    head = (
        f"GET {target} HTTP/1.1\r\n" + (f"Host: {host}\r\n" if host is not None else "") + "Connection: close\r\n\r\n"
    )
    with socket.create_connection(("127.0.0.1", port), timeout=60) as conn:
        conn.sendall(head.encode())
        reply = b""
        while chunk := conn.recv(65536):
            reply += chunk
    status_line, _, rest = reply.partition(b"\r\n")
    return int(status_line.split()[1]), rest.partition(b"\r\n\r\n")[2]


@pytest.fixture(scope="module")
def lanim(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("lanim") / "test2.lanim"
    loligo.compress(load_clip(BVH), error=0.001, source=BVH.name).save(path)
    return path


@pytest.fixture(scope="module")
def server(lanim: Path) -> Iterator[LocalServer]:
    with serve(ClipLibrary([BVH], compare=lanim)) as running:
        yield running


def test_the_page_and_its_modules_are_served_from_the_package(server: LocalServer) -> None:
    port = server.port
    status, body = _request(port, "/", f"127.0.0.1:{port}")
    assert status == 200 and b'<canvas id="scene">' in body
    for name in ("clipview.js", "scene.js", "errors.js", "sizes.js", "clipview.css", "vendor/three.module.js"):
        assert _request(port, f"/{name}", f"127.0.0.1:{port}")[0] == 200, name
    # The vendored three.js is the pinned npm release, with its licence beside it.
    vendor = Path(loligo.__file__).parent / "clipview" / "static" / "vendor"
    assert "three 0.187.0 from npm" in (vendor / "VERSION.txt").read_text()
    assert "Copyright" in (vendor / "LICENSE-three.txt").read_text()
    assert "from './three.module.js'" in (vendor / "OrbitControls.js").read_text()


def test_the_error_buffer_is_measure_errors_errors_as_float32(server: LocalServer, lanim: Path) -> None:
    port = server.port
    meta = json.loads(_request(port, "/api/meta?clip=0", f"localhost:{port}")[1])
    clip = load_clip(BVH)
    compressed = loligo.CompressedClip.load(lanim)
    report = measure_error(clip, compressed.decompress(), shell=compressed.shell)
    assert meta["samples"] == clip.num_samples and meta["bone_names"] == clip.skeleton.names
    assert meta["buffers"]["errors"] == {"dtype": "float32", "shape": [clip.num_samples, clip.num_bones]}
    errors = np.frombuffer(_request(port, "/api/buffer?clip=0&name=errors", f"localhost:{port}")[1], dtype="<f4")
    np.testing.assert_allclose(errors.reshape(report.errors.shape), report.errors, rtol=1e-6, atol=1e-9)
    assert meta["error"]["max_m"] == pytest.approx(report.max, abs=1e-9)
    assert meta["error"]["bound_m"] == pytest.approx(0.001)
    reference = np.frombuffer(_request(port, "/api/buffer?clip=0&name=reference", f"[::1]:{port}")[1], dtype="<f4")
    np.testing.assert_array_equal(reference, positions(clip).ravel())
    # The size panel counts what `loligo stats` counts.
    result = CliRunner().invoke(app, ["stats", str(lanim), "--json"])
    stats = json.loads(result.stdout)
    assert meta["size"]["compressed_bytes"] == stats["bytes"]["compressed"]
    assert meta["size"]["raw_bytes"] == clip.raw_size
    assert sum(p["bytes"] for p in meta["size"]["parts"]) == pytest.approx(stats["bytes"]["compressed"], abs=1)


@pytest.mark.parametrize(
    "target",
    [
        "/../pyproject.toml",
        "/%2e%2e/%2e%2e/pyproject.toml",
        "/%2E%2E%2Fpyproject.toml",
        "/vendor/../../../../etc/passwd",
        "/etc/passwd",
        "//etc/passwd",
        "/static/index.html",
        "/index.html/../clipview.js",
        "/api/buffer/../../../etc/passwd",
        "/api/buffer?clip=0&name=../../pyproject.toml",
        "/api/buffer?clip=0&name=%2e%2e%2fpyproject.toml",
        "/api/buffer?clip=0&name=/etc/passwd",
        "/api/meta?clip=7",
        "http://127.0.0.1/",
        "file:///etc/passwd",
    ],
)
def test_no_url_path_reaches_the_file_system(server: LocalServer, target: str) -> None:
    port = server.port
    status, body = _request(port, target, f"127.0.0.1:{port}")
    assert status == 404 and b"root:" not in body and b"[project]" not in body


def test_a_clip_is_chosen_by_its_number_only(server: LocalServer) -> None:
    for query in ("clip=x", "clip=-1", "clip=0x0", "clip=%2e%2e", "name=reference"):
        assert _request(server.port, f"/api/meta?{query}", f"127.0.0.1:{server.port}")[0] == 400, query


@pytest.mark.parametrize(
    "host", ["evil.example", "evil.example:{port}", "127.0.0.2:{port}", "localhost.evil:{port}", "", None]
)
def test_a_host_header_other_than_the_served_address_is_refused(server: LocalServer, host: str | None) -> None:
    port = server.port
    status, body = _request(port, "/api/meta?clip=0", None if host is None else host.format(port=port))
    assert status == 403 and b"Host" in body


def test_the_server_binds_the_loopback_address_by_default(server: LocalServer) -> None:
    assert server.url.startswith("http://127.0.0.1:")


def test_a_folder_lists_its_clips_and_a_bad_one_answers_with_its_error(tmp_path: Path) -> None:
    shutil.copy(BVH, tmp_path / "a.bvh")
    (tmp_path / "b.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    (tmp_path / "notes.txt").write_text("not a clip")
    from loligo.clipview.data import folder_clips

    with serve(ClipLibrary(folder_clips(tmp_path))) as running:
        port = running.port
        listing = json.loads(_request(port, "/api/clips", f"127.0.0.1:{port}")[1])
        assert [c["file"] for c in listing] == ["a.bvh", "b.bvh"]
        meta = json.loads(_request(port, "/api/meta?clip=0", f"127.0.0.1:{port}")[1])
        assert meta["candidate"] is None and list(meta["buffers"]) == ["reference"]
        status, body = _request(port, "/api/meta?clip=1", f"127.0.0.1:{port}")
        assert status == 422 and b"b.bvh" in body


def test_the_skin_of_a_gltf_file_follows_its_joints() -> None:
    path = DATA / "gltf" / "cesium_man.gltf"
    skin = read_gltf_skin(path)
    clip = load_clip(path)
    assert skin is not None and skin.indices.size % 3 == 0 and skin.indices.max() < skin.positions.shape[0]
    np.testing.assert_allclose(skin.vertex_weights.sum(axis=1), 1.0, atol=1e-6)
    matrices = skin.skinning_matrices(clip)
    assert matrices.shape == (clip.num_samples, len(skin.joint_names), 12)
    # In the bind pose the mesh moves rigidly (every joint's skinning matrix is the same: the mesh node's place).
    bind = Clip(
        clip.skeleton,
        clip.sample_rate,
        clip.skeleton.bind_rotations[None],
        clip.skeleton.bind_translations[None],
        clip.skeleton.bind_scales[None],
    )
    at_bind = skin.skinning_matrices(bind).reshape(-1, 3, 4)
    np.testing.assert_allclose(at_bind, np.broadcast_to(at_bind[:1], at_bind.shape), atol=1e-4)
    np.testing.assert_allclose(at_bind[0, :, :3] @ at_bind[0, :, :3].T, np.eye(3), atol=1e-5)
    assert read_gltf_skin(DATA / "gltf" / "box_animated.gltf") is None


@settings(max_examples=30, deadline=None)
@given(
    samples=st.integers(1, 6),
    bones=st.integers(1, 5),
    seed=st.integers(0, 2**32 - 1),
)
def test_buffers_reach_the_page_as_described_little_endian_arrays(samples: int, bones: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    parents = [-1] + [int(rng.integers(0, b)) for b in range(1, bones)]
    skeleton = Skeleton([f"b{i}" for i in range(bones)], parents)
    clip = Clip(
        skeleton, 30.0, quat_normalize(rng.normal(size=(samples, bones, 4))), rng.normal(size=(samples, bones, 3))
    )
    view = ClipView({"buffers": {}})
    view.add_buffer("reference", positions(clip))
    view.add_buffer("joints", rng.integers(0, 65535, size=(samples, 4)).astype(np.uint16))
    for name, values in view.buffers.items():
        described = view.meta["buffers"][name]
        decoded = np.frombuffer(view.buffer_bytes(name), dtype=np.dtype(described["dtype"]).newbyteorder("<"))
        np.testing.assert_array_equal(decoded.reshape(described["shape"]), values)
    assert view.buffer_bytes("missing") is None


def _view(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "loligo", "view", *args, "--no-browser"], capture_output=True, text=True, timeout=120
    )


def test_the_command_rejects_bad_input_in_one_line(tmp_path: Path) -> None:
    missing = _view(str(tmp_path / "nothing.bvh"))
    assert missing.returncode == 2 and missing.stderr.count("\n") == 1 and "nothing.bvh" in missing.stderr
    both = _view(str(BVH), "--compare", "x.lanim", "--error", "1cm")
    assert both.returncode == 2 and "not both" in both.stderr and "Traceback" not in both.stderr
    (tmp_path / "empty").mkdir()
    empty = _view(str(tmp_path / "empty"))
    assert empty.returncode == 2 and "no clip files" in empty.stderr and "Traceback" not in empty.stderr
    bare = _view(str(BVH), "--error", "1")
    assert bare.returncode == 2 and "needs a unit" in bare.stderr and "Traceback" not in bare.stderr
    wrong = _view(str(BVH), "--compare", str(BVH))
    assert wrong.returncode == 2 and ".lanim" in wrong.stderr and "Traceback" not in wrong.stderr


def test_the_command_prints_its_url_serves_the_clip_and_stops_on_ctrl_c() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "loligo", "view", str(BVH), "--no-browser"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        found = re.fullmatch(r"clip viewer on http://127\.0\.0\.1:(\d+)/ \(Ctrl-C to stop\)\n", line)
        assert found, line
        port = int(found.group(1))
        meta = json.loads(_request(port, "/api/meta?clip=0", f"127.0.0.1:{port}")[1])
        assert meta["file"] == BVH.name and meta["candidate"] is None
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 0 and "Traceback" not in err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
