"""glTF 2.0 reader: every shared file, interpolation against values computed here from the raw accessor data,
forward kinematics against node matrices composed here, and malformed input."""

from __future__ import annotations

import base64
import copy
import json
import math
import shutil
import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from loligo.errors import FormatError, LoligoError
from loligo.io import load_clips
from loligo.io.gltf import read_gltf

GLTF = DATA / "gltf"
FILES = sorted(p for p in GLTF.iterdir() if p.suffix in (".gltf", ".glb"))


class Raw:
    """The file's JSON and float accessors, read here independently of the library."""

    def __init__(self, path: Path) -> None:
        data = path.read_bytes()
        if data[:4] == b"glTF":
            (json_len,) = struct.unpack_from("<I", data, 12)
            self.doc = json.loads(data[20 : 20 + json_len])
            bin_at = 20 + json_len
            (bin_len,) = struct.unpack_from("<I", data, bin_at)
            self.buffers = [data[bin_at + 8 : bin_at + 8 + bin_len]]
        else:
            self.doc = json.loads(data)
            self.buffers = [
                base64.b64decode(b["uri"].split(",", 1)[1])
                if b["uri"].startswith("data:")
                else (path.parent / b["uri"]).read_bytes()
                for b in self.doc["buffers"]
            ]
        self.names = [n.get("name", f"node_{i}") for i, n in enumerate(self.doc["nodes"])]
        self.parent = {c: i for i, n in enumerate(self.doc["nodes"]) for c in n.get("children", [])}

    def accessor(self, index: int) -> np.ndarray:
        acc = self.doc["accessors"][index]
        view = self.doc["bufferViews"][acc["bufferView"]]
        assert acc["componentType"] == 5126 and "sparse" not in acc
        width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc["type"]]
        stride = view.get("byteStride", 4 * width)
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        buf = self.buffers[view["buffer"]]
        rows = [np.frombuffer(buf, "<f4", width, start + k * stride) for k in range(acc["count"])]
        return np.array(rows, dtype=np.float64)

    def channels(self, anim: int) -> list[tuple[int, str, str, np.ndarray, np.ndarray]]:
        """(node, path, interpolation, times, outputs) of every TRS channel."""
        a = self.doc["animations"][anim]
        out = []
        for c in a["channels"]:
            if c["target"]["path"] == "weights":
                continue
            s = a["samplers"][c["sampler"]]
            times = self.accessor(s["input"])[:, 0]
            out.append((c["target"]["node"], c["target"]["path"], s.get("interpolation", "LINEAR"), times,
                        self.accessor(s["output"])))  # fmt: skip
        return out

    def world_matrices(self, overrides: dict[tuple[int, str], np.ndarray]) -> dict[int, np.ndarray]:
        """Every node's world matrix with ``(node, path) -> value`` replacing the rest TRS."""
        local = {}
        for i, n in enumerate(self.doc["nodes"]):
            if "matrix" in n:
                local[i] = np.array(n["matrix"], dtype=float).reshape(4, 4).T
                assert not any(k[0] == i for k in overrides)
                continue
            t = overrides.get((i, "translation"), n.get("translation", [0, 0, 0]))
            r = overrides.get((i, "rotation"), n.get("rotation", [0, 0, 0, 1]))
            s = overrides.get((i, "scale"), n.get("scale", [1, 1, 1]))
            m = np.eye(4)
            m[:3, :3] = Rotation.from_quat(r).as_matrix() @ np.diag(s)
            m[:3, 3] = t
            local[i] = m
        world = {}

        def resolve(i: int) -> np.ndarray:
            if i not in world:
                world[i] = resolve(self.parent[i]) @ local[i] if i in self.parent else local[i]
            return world[i]

        for i in local:
            resolve(i)
        return world


def key_value(interpolation: str, outputs: np.ndarray, k: int) -> np.ndarray:
    return outputs[3 * k + 1] if interpolation == "CUBICSPLINE" else outputs[k]


def assert_same_rotation(q: np.ndarray, expected: np.ndarray, atol: float = 1e-6) -> None:
    expected = np.asarray(expected, dtype=float)
    expected = expected / np.linalg.norm(expected, axis=-1, keepdims=True)
    dots = np.abs(np.sum(q * expected, axis=-1))
    assert np.all(dots > 1.0 - atol), (q, expected)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_every_animation_loads_with_its_time_span(path: Path) -> None:
    raw = Raw(path)
    clips = read_gltf(path)
    assert len(clips) == len(raw.doc["animations"])
    for i, (clip, anim) in enumerate(zip(clips, raw.doc["animations"], strict=True)):
        assert clip.name == anim.get("name", f"animation_{i}")
        channels = raw.channels(i)
        start = min(c[3][0] for c in channels)
        end = max(c[3][-1] for c in channels)
        assert clip.num_samples == math.floor((end - start) * 30 + 0.5) + 1
        # Within float32 precision of the key times (a whole number of periods keeps the asked rate).
        assert clip.duration == pytest.approx(end - start, abs=1e-6)
        # Whole periods span the animation: the rate moves by at most half a period over the duration.
        assert abs(clip.sample_rate - 30) <= 0.5 / (end - start) + 1e-9
        animated = {raw.names[node] for node, *_ in channels}
        assert animated <= set(clip.skeleton.names)
        # Every bone's parent is its node's parent in the file.
        for b, name in enumerate(clip.skeleton.names):
            node = raw.names.index(name)
            p = clip.skeleton.parents[b]
            assert (raw.names[raw.parent[node]] if node in raw.parent else None) == (
                clip.skeleton.names[p] if p >= 0 else None
            )


def test_fox_has_three_animations_on_its_skin() -> None:
    raw = Raw(GLTF / "Fox.glb")
    clips = read_gltf(GLTF / "Fox.glb")
    assert [c.name for c in clips] == ["Survey", "Walk", "Run"]
    joints = [raw.names[j] for j in raw.doc["skins"][0]["joints"]]
    for clip in clips:
        # The 24 joints in skin order, after their one ancestor outside the skin.
        assert clip.skeleton.names == ["root", *joints]


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_first_and_last_samples_hold_the_end_keys_through_forward_kinematics(path: Path) -> None:
    raw = Raw(path)
    for i, clip in enumerate(read_gltf(path)):
        world_clip = clip.to_object_space()
        for sample, k in ((0, 0), (-1, -1)):
            overrides = {}
            for node, tpath, interp, times, outputs in raw.channels(i):
                overrides[(node, tpath)] = key_value(interp, outputs, 0 if k == 0 else len(times) - 1)
            world = raw.world_matrices(overrides)
            for b, name in enumerate(clip.skeleton.names):
                np.testing.assert_allclose(world_clip[sample, b], world[raw.names.index(name)], atol=1e-5)


@pytest.mark.parametrize(("name", "anim"), [("Fox.glb", 0), ("Fox.glb", 1), ("cesium_man.gltf", 0)])
def test_forward_kinematics_of_every_frame_at_the_key_rate(name: str, anim: int) -> None:
    # These animations key every channel at 24 Hz, so at 24 Hz every sample is a key: compare whole poses.
    raw = Raw(GLTF / name)
    clip = read_gltf(GLTF / name, rate=24.0)[anim]
    channels = raw.channels(anim)
    assert clip.sample_rate == 24.0
    world_clip = clip.to_object_space()
    for sample in range(0, clip.num_samples, 3):
        overrides = {}
        for node, tpath, _, times, outputs in channels:
            np.testing.assert_allclose(times[sample], sample / 24.0, atol=1e-5)
            overrides[(node, tpath)] = outputs[sample]
        world = raw.world_matrices(overrides)
        for b, bone in enumerate(clip.skeleton.names):
            np.testing.assert_allclose(world_clip[sample, b], world[raw.names.index(bone)], atol=2e-4)


def test_bind_pose_is_the_rest_transform_and_matrices_decompose() -> None:
    raw = Raw(GLTF / "rigged_simple.gltf")
    clip = read_gltf(GLTF / "rigged_simple.gltf")[0]
    sk = clip.skeleton
    bone = sk.index("Bone")
    matrix = np.array(raw.doc["nodes"][raw.names.index("Bone")]["matrix"]).reshape(4, 4).T
    np.testing.assert_allclose(sk.bind_translations[bone], matrix[:3, 3])
    rest = raw.doc["nodes"][raw.names.index("Bone.001")]
    assert_same_rotation(sk.bind_rotations[sk.index("Bone.001")], rest["rotation"])
    np.testing.assert_allclose(sk.bind_translations[sk.index("Bone.001")], rest["translation"], atol=1e-7)
    # Z_UP has no channel: it keeps its rest rotation (-90 degrees about x) at every sample.
    assert_same_rotation(clip.rotations[:, sk.index("Z_UP")], [np.sin(-np.pi / 4), 0, 0, np.cos(np.pi / 4)])


def test_unit_scales_translations_and_positions() -> None:
    metres = read_gltf(GLTF / "Fox.glb")[1]
    centimetres = read_gltf(GLTF / "Fox.glb", unit=0.01)[1]
    np.testing.assert_allclose(centimetres.translations, metres.translations * 0.01)
    np.testing.assert_allclose(centimetres.skeleton.bind_translations, metres.skeleton.bind_translations * 0.01)
    np.testing.assert_allclose(centimetres.positions(), metres.positions() * 0.01, atol=1e-12)
    np.testing.assert_array_equal(centimetres.rotations, metres.rotations)


def test_rate_option_and_dispatcher() -> None:
    clip = load_clips(GLTF / "cesium_man.gltf", rate=60)[0]
    assert clip.sample_rate == 60.0 and clip.num_samples == 121
    walk = load_clips(GLTF / "Fox.glb", unit="cm")[1]
    # 0.7083 s is 21.25 periods of 30 Hz: 21 whole periods span it exactly.
    assert walk.num_samples == 22
    assert walk.sample_rate == pytest.approx(21 / 0.7083333134651184)


INTERP = GLTF / "interpolation_test.gltf"


def interpolation_channel(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sample times, key times, outputs) of one animation of interpolation_test.gltf read at 48 Hz."""
    raw = Raw(INTERP)
    index = [a["name"] for a in raw.doc["animations"]].index(name)
    ((_, _, _, times, outputs),) = raw.channels(index)
    return times, outputs, index


def read_interp(name: str, rate: float) -> tuple[np.ndarray, object]:
    times, _, index = interpolation_channel(name)
    clip = read_gltf(INTERP, rate=rate)[index]
    assert clip.name == name
    return times[0] + clip.times(), clip


def z_angle_quat(angle: np.ndarray) -> np.ndarray:
    angle = np.asarray(angle)
    return np.stack([0 * angle, 0 * angle, np.sin(angle / 2), np.cos(angle / 2)], axis=-1)


def test_step_translation_holds_each_key() -> None:
    keys, outputs, _ = interpolation_channel("Step Translation")
    t, clip = read_interp("Step Translation", rate=48.0)
    checked = 0
    for s, time in enumerate(t):
        if np.min(np.abs(keys - time)) < 1e-6:
            continue  # exactly on a key: which side is a float comparison, not behaviour
        held = outputs[np.searchsorted(keys, time, side="right") - 1]
        np.testing.assert_allclose(clip.translations[s, 0], held, atol=1e-6)
        checked += 1
    assert checked > 60


def test_linear_translation_is_the_lerp_between_keys() -> None:
    keys, outputs, _ = interpolation_channel("Linear Translation")
    # Keys every 10/24 s: at 4.8 Hz the samples alternate between keys and midpoints.
    np.testing.assert_allclose(np.diff(keys), 10 / 24, atol=1e-6)
    _, clip = read_interp("Linear Translation", rate=4.8)
    assert clip.num_samples == 2 * len(keys) - 1
    np.testing.assert_allclose(clip.translations[0::2, 0], outputs, atol=1e-6)
    np.testing.assert_allclose(clip.translations[1::2, 0], (outputs[:-1] + outputs[1:]) / 2, atol=1e-6)


@pytest.mark.parametrize(("name", "step"), [("Linear Rotation", False), ("Step Rotation", True)])
def test_rotations_about_one_axis_interpolate_the_angle(name: str, step: bool) -> None:
    keys, outputs, _ = interpolation_channel(name)
    # The keys are rotations about z by 0, -45, -90, -135, -180 degrees.
    angles = -np.radians([0.0, 45.0, 90.0, 135.0, 180.0])
    assert_same_rotation(outputs, z_angle_quat(angles))
    t, clip = read_interp(name, rate=48.0)
    off_key = np.min(np.abs(t[:, None] - keys[None, :]), axis=1) > 1e-6
    # Slerp about a fixed axis moves the angle linearly; STEP holds the last key.
    expected = angles[np.searchsorted(keys, t, side="right") - 1] if step else np.interp(t, keys, angles)
    assert_same_rotation(clip.rotations[off_key, 0], z_angle_quat(expected[off_key]), atol=1e-9)


def hermite(p0, m0, p1, m1, u, dt):
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    h11 = u**3 - u**2
    return h00 * p0 + dt * h10 * m0 + h01 * p1 + dt * h11 * m1


def test_cubic_spline_rotation_uses_tangents_scaled_by_the_interval() -> None:
    keys, outputs, _ = interpolation_channel("CubicSpline Rotation")
    in_tangents, values, out_tangents = outputs[0::3], outputs[1::3], outputs[2::3]
    t, clip = read_interp("CubicSpline Rotation", rate=48.0)
    # Sample 10 (t = 10/48 s) is the midpoint of the first interval [0, 10/24].
    assert keys[1] == pytest.approx(2 * t[10], abs=1e-7)
    dt = keys[1] - keys[0]
    expected = hermite(values[0], out_tangents[0], values[1], in_tangents[1], 0.5, dt)
    assert_same_rotation(clip.rotations[10, 0], expected, atol=1e-9)
    # The tangents matter: without the interval scale the result is measurably different.
    unscaled = hermite(values[0], out_tangents[0] / dt, values[1], in_tangents[1] / dt, 0.5, dt)
    assert abs(np.dot(clip.rotations[10, 0], unscaled / np.linalg.norm(unscaled))) < 1 - 1e-6
    assert_same_rotation(clip.rotations[20, 0], values[1], atol=1e-9)


def test_cubic_spline_translation_off_the_midpoint() -> None:
    keys, outputs, _ = interpolation_channel("CubicSpline Translation")
    in_tangents, values, out_tangents = outputs[0::3], outputs[1::3], outputs[2::3]
    # Keys every 10/24 s: at 9.6 Hz the samples fall at quarters of each interval.
    _, clip = read_interp("CubicSpline Translation", rate=9.6)
    for k in range(len(keys) - 1):
        dt = keys[k + 1] - keys[k]
        for q in range(4):
            expected = hermite(values[k], out_tangents[k], values[k + 1], in_tangents[k + 1], q / 4, dt)
            np.testing.assert_allclose(clip.translations[4 * k + q, 0], expected, atol=1e-5)


# --- synthetic files: normalized integers, sparse accessors, strides, GLB written here -------------------------


def synthetic() -> tuple[dict, bytes]:
    """Two nodes; rotation keys as normalized int16 with stride 12 and a sparse substitution that needs the
    -1 clamp; translation keys from a sparse accessor without bufferView; a morph-weights channel."""
    parts = [
        struct.pack("<2f", 0.0, 1.0),  # 0: times
        struct.pack("<4h4x", 0, 0, 0, 32767) + struct.pack("<4h4x", 0, 0, 23170, 23170),  # 8: stride 12
        bytes([1, 0, 0, 0]),  # 32: sparse index 1 (uint8)
        struct.pack("<4h", 0, -32768, 0, 32767),  # 36: sparse rotation
        struct.pack("<H2x", 1),  # 44: sparse index 1 (uint16)
        struct.pack("<3f", 1.0, 2.0, 3.0),  # 48: sparse translation
    ]
    data = b"".join(parts)
    doc = {
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": len(data)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 8},
            {"buffer": 0, "byteOffset": 8, "byteLength": 24, "byteStride": 12},
            {"buffer": 0, "byteOffset": 32, "byteLength": 1},
            {"buffer": 0, "byteOffset": 36, "byteLength": 8},
            {"buffer": 0, "byteOffset": 44, "byteLength": 2},
            {"buffer": 0, "byteOffset": 48, "byteLength": 12},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
            {
                "bufferView": 1,
                "componentType": 5122,
                "normalized": True,
                "count": 2,
                "type": "VEC4",
                "sparse": {
                    "count": 1,
                    "indices": {"bufferView": 2, "componentType": 5121},
                    "values": {"bufferView": 3},
                },
            },
            {
                "componentType": 5126,
                "count": 2,
                "type": "VEC3",
                "sparse": {
                    "count": 1,
                    "indices": {"bufferView": 4, "componentType": 5123},
                    "values": {"bufferView": 5},
                },
            },
        ],
        "nodes": [{"name": "bone", "children": [1]}, {"name": "bone", "translation": [0, 1, 0]}],
        "animations": [
            {
                "name": "spin",
                "samplers": [{"input": 0, "output": 1}, {"input": 0, "output": 2}, {"input": 0, "output": 0}],
                "channels": [
                    {"sampler": 0, "target": {"node": 1, "path": "rotation"}},
                    {"sampler": 1, "target": {"node": 1, "path": "translation"}},
                    {"sampler": 2, "target": {"node": 1, "path": "weights"}},
                ],
            }
        ],
    }
    return doc, data


def glb_bytes(doc: dict, data: bytes) -> bytes:
    """A GLB container; no BIN chunk when ``data`` is empty."""
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    data += b"\0" * (-len(data) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    if data:
        body += struct.pack("<II", len(data), 0x004E4942) + data
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def write_variants(tmp_path: Path) -> list[Path]:
    doc, data = synthetic()
    glb = tmp_path / "synthetic.glb"
    glb.write_bytes(glb_bytes(doc, data))
    embedded = copy.deepcopy(doc)
    embedded["buffers"][0]["uri"] = "data:application/gltf-buffer;base64," + base64.b64encode(data).decode()
    (tmp_path / "embedded.gltf").write_text(json.dumps(embedded))
    external = copy.deepcopy(doc)
    external["buffers"][0]["uri"] = "my%20data.bin"
    (tmp_path / "my data.bin").write_bytes(data)
    (tmp_path / "external.gltf").write_text(json.dumps(external))
    return [glb, tmp_path / "embedded.gltf", tmp_path / "external.gltf"]


def test_normalized_sparse_strided_data_in_every_container(tmp_path: Path) -> None:
    for path in write_variants(tmp_path):
        (clip,) = read_gltf(path, rate=2.0)
        assert clip.name == "spin" and clip.skeleton.names == ["bone", "bone_1"]
        assert clip.num_samples == 3
        # Key 1 is the sparse substitute (0, -32768, 0, 32767): -32768 / 32767 clamps to -1.
        assert_same_rotation(clip.rotations[-1, 1], [0.0, -1.0, 0.0, 1.0], atol=1e-12)
        assert_same_rotation(clip.rotations[0, 1], [0, 0, 0, 1], atol=1e-12)
        np.testing.assert_allclose(clip.translations[:, 1], [[0, 0, 0], [0.5, 1, 1.5], [1, 2, 3]], atol=1e-7)
        np.testing.assert_allclose(clip.translations[:, 0], 0.0)
        np.testing.assert_allclose(clip.skeleton.bind_translations[1], [0, 1, 0])


# --- malformed input ---------------------------------------------------------------------------------------------


def expect_error(path: Path, *fragments: str) -> FormatError:
    with pytest.raises(FormatError) as info:
        read_gltf(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    for fragment in fragments:
        assert fragment in message, message
    return info.value


def test_truncated_glb(tmp_path: Path) -> None:
    data = (GLTF / "Fox.glb").read_bytes()
    path = tmp_path / "fox.glb"
    for n in (0, 3, 11, 12, 19, 20, 500, 16170, len(data) - 1):
        path.write_bytes(data[:n])
        expect_error(path, "offset")


def test_glb_wrong_magic_version_and_chunk_beyond_file(tmp_path: Path) -> None:
    data = bytearray((GLTF / "Fox.glb").read_bytes())
    path = tmp_path / "fox.glb"
    path.write_bytes(b"glTX" + data[4:])
    expect_error(path, "offset 0", "magic")
    path.write_bytes(data[:4] + struct.pack("<I", 1) + data[8:])
    expect_error(path, "offset 4", "version 1")
    path.write_bytes(data[:12] + struct.pack("<I", len(data)) + data[16:])
    expect_error(path, "offset 12", "beyond the end of the file")


def edited(tmp_path: Path, source: str, edit) -> Path:
    doc = json.loads((GLTF / source).read_text())
    edit(doc)
    path = tmp_path / source
    path.write_text(json.dumps(doc))
    return path


def test_accessor_and_buffer_view_out_of_range(tmp_path: Path) -> None:
    def longer_accessor(doc):
        doc["accessors"][doc["animations"][0]["samplers"][0]["output"]]["count"] += 1

    out = json.loads((GLTF / "SimpleSkin.gltf").read_text())["animations"][0]["samplers"][0]["output"]
    expect_error(edited(tmp_path, "SimpleSkin.gltf", longer_accessor), f"/accessors/{out}:", "beyond bufferView")

    box = json.loads((GLTF / "box_animated.gltf").read_text())
    view = box["accessors"][box["animations"][0]["samplers"][0]["input"]]["bufferView"]

    def longer_view(doc):
        doc["bufferViews"][view]["byteLength"] += 10**6

    expect_error(edited(tmp_path, "box_animated.gltf", longer_view), f"/bufferViews/{view}:", "beyond the buffer")

    def missing_accessor(doc):
        doc["animations"][0]["samplers"][0]["input"] = 99

    expect_error(edited(tmp_path, "SimpleSkin.gltf", missing_accessor), "/animations/0/samplers/0/input")


def test_bad_json_and_wrong_structure(tmp_path: Path) -> None:
    path = tmp_path / "bad.gltf"
    path.write_text((GLTF / "SimpleSkin.gltf").read_text()[:500])
    expect_error(path, "line", "column", "invalid JSON")
    path.write_text('{"asset": {"version": "1.0"}}')
    expect_error(path, "/asset/version")
    path.write_text('{"asset": {"version": "2.0"}, "nodes": [{"translation": [0, NaN, 0]}]}')
    expect_error(path, "NaN")
    expect_error(edited(tmp_path, "SimpleSkin.gltf", lambda d: d["nodes"][1].update(children=[0])), "cycle")
    expect_error(
        edited(tmp_path, "rigged_simple.gltf", lambda d: d["nodes"][3]["matrix"].__setitem__(4, 0.5)),
        "/nodes/3/matrix",
        "shear",
    )

    def vec3_times(doc):
        doc["animations"][0]["samplers"][0]["input"] = doc["animations"][0]["samplers"][1]["output"]

    expect_error(edited(tmp_path, "box_animated.gltf", vec3_times), "/accessors/", "expected type SCALAR")


def test_missing_buffer_file_and_nan_data(tmp_path: Path) -> None:
    shutil.copy(INTERP, tmp_path / INTERP.name)
    expect_error(tmp_path / INTERP.name, "/buffers/0/uri", "interpolation_test.bin")
    raw = Raw(INTERP)
    sampler = raw.doc["animations"][[a["name"] for a in raw.doc["animations"]].index("Linear Translation")]
    output = sampler["samplers"][0]["output"]
    acc = raw.doc["accessors"][output]
    at = raw.doc["bufferViews"][acc["bufferView"]].get("byteOffset", 0) + acc.get("byteOffset", 0) + 2 * 12 + 4
    data = bytearray(raw.buffers[0])
    data[at : at + 4] = struct.pack("<f", float("nan"))
    (tmp_path / "interpolation_test.bin").write_bytes(bytes(data))
    expect_error(tmp_path / INTERP.name, f"/accessors/{output}:", "element 2 is not a finite number")


def all_pointers(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from all_pointers(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from all_pointers(v, (*prefix, i))


SMALL = {name: json.loads((GLTF / name).read_text()) for name in ("SimpleSkin.gltf", "box_animated.gltf")}
POINTERS = {name: [p for p in all_pointers(doc) if p] for name, doc in SMALL.items()}
JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-2, 40),
    st.integers(2**31, 2**64),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from(["", "LINEAR", "STEP", "CUBICSPLINE", "rotation", "scale", "VEC4", "2.0", "data:,x"]),
    st.lists(st.integers(-1, 30), max_size=5),
    st.lists(st.floats(-1e30, 1e30), min_size=3, max_size=4),
    st.dictionaries(st.sampled_from(["node", "path", "count", "bufferView"]), st.integers(-1, 5), max_size=2),
)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(SMALL)), data=st.data())
def test_random_json_edits_give_only_format_errors(name: str, data) -> None:
    doc = copy.deepcopy(SMALL[name])
    for _ in range(data.draw(st.integers(1, 3))):
        pointer = data.draw(st.sampled_from(POINTERS[name]))
        parent = doc
        try:
            for key in pointer[:-1]:
                parent = parent[key]
            if data.draw(st.booleans()) and isinstance(parent, dict):
                del parent[pointer[-1]]
            else:
                parent[pointer[-1]] = data.draw(JUNK)
        except (KeyError, IndexError, TypeError):
            pass  # an earlier edit removed or replaced this place
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_text(json.dumps(doc))
        try:
            read_gltf(path)
        except LoligoError as exc:
            assert isinstance(exc, FormatError) and "\n" not in str(exc)


FOX = (GLTF / "Fox.glb").read_bytes()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    edits=st.lists(st.tuples(st.integers(0, 20000), st.integers(0, 255)), min_size=1, max_size=6),
    cut=st.one_of(st.none(), st.integers(0, len(FOX))),
)
def test_random_glb_byte_edits_give_only_format_errors(edits: list[tuple[int, int]], cut: int | None) -> None:
    data = bytearray(FOX)
    for at, byte in edits:
        data[at] = byte
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fox.glb"
        path.write_bytes(bytes(data[:cut]))
        try:
            read_gltf(path)
        except LoligoError as exc:
            assert isinstance(exc, FormatError) and "\n" not in str(exc)


def times_decreasing(doc: dict, data: bytearray) -> None:
    data[0:8] = struct.pack("<2f", 1.0, 0.0)


def zero_rotation_key(doc: dict, data: bytearray) -> None:
    data[36:44] = bytes(8)


SYNTHETIC_FAULTS = {
    "decreasing key times": (times_decreasing, "/animations/0/samplers/0/input: key times must increase"),
    "zero quaternion": (zero_rotation_key, "/animations/0/samplers/0/output: a rotation key is a zero quaternion"),
    "interpolation": (
        lambda d, b: d["animations"][0]["samplers"][0].update(interpolation="CUBIC"),
        "/animations/0/samplers/0/interpolation",
    ),
    "cubic needs triplets": (
        lambda d, b: d["animations"][0]["samplers"][1].update(interpolation="CUBICSPLINE"),
        "/animations/0/samplers/1/output: 2 values for 2 CUBICSPLINE keys: expected 6",
    ),
    "sparse index beyond count": (lambda d, b: b.__setitem__(32, 7), "/accessors/1/sparse/indices"),
    "sparse count": (lambda d, b: d["accessors"][2]["sparse"].update(count=3), "/accessors/2/sparse/count"),
    "stride too small": (lambda d, b: d["bufferViews"][1].update(byteStride=4), "/bufferViews/1/byteStride"),
    "float normalized": (lambda d, b: d["accessors"][0].update(normalized=True), "/accessors/0/normalized"),
    "unnormalized int rotation": (lambda d, b: d["accessors"][1].pop("normalized"), "/accessors/1/normalized"),
    "translation as int": (lambda d, b: d["accessors"][2].update(componentType=5122), "/accessors/2/componentType"),
    "path": (lambda d, b: d["animations"][0]["channels"][0]["target"].update(path="pos"), "/channels/0/target/path"),
    "node index": (lambda d, b: d["animations"][0]["channels"][0]["target"].update(node=2), "/target/node"),
    "two parents": (lambda d, b: d["nodes"].append({"children": [1]}), "/nodes/2/children/0"),
    "duplicate channel": (
        lambda d, b: d["animations"][0]["channels"].append(d["animations"][0]["channels"][0]),
        "/animations/0/channels/3: a second channel",
    ),
    "buffer length": (lambda d, b: d["buffers"][0].update(byteLength=61), "/buffers/0: byteLength is 61"),
    "no BIN chunk": (lambda d, b: b.clear(), "/buffers/0"),
    "compressed buffers": (
        lambda d, b: d.update(extensionsRequired=["EXT_meshopt_compression"]),
        "/extensionsRequired/0: EXT_meshopt_compression",
    ),
    "cycle": (lambda d, b: d["nodes"][1].update(children=[0]), "cycle"),
}


@pytest.mark.parametrize("fault", sorted(SYNTHETIC_FAULTS))
def test_each_fault_is_named_by_its_json_pointer(tmp_path: Path, fault: str) -> None:
    edit, fragment = SYNTHETIC_FAULTS[fault]
    doc, data = synthetic()
    data = bytearray(data)
    edit(doc, data)
    path = tmp_path / "bad.glb"
    path.write_bytes(glb_bytes(doc, bytes(data)))
    expect_error(path, fragment)


def test_bad_data_uri_and_external_uri(tmp_path: Path) -> None:
    doc, _ = synthetic()
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64,@@@@"
    (tmp_path / "a.gltf").write_text(json.dumps(doc))
    expect_error(tmp_path / "a.gltf", "/buffers/0/uri", "base64")
    doc["buffers"][0]["uri"] = "https://example.com/a.bin"
    (tmp_path / "a.gltf").write_text(json.dumps(doc))
    expect_error(tmp_path / "a.gltf", "/buffers/0/uri", "relative file paths")


def test_morph_only_animations_are_skipped(tmp_path: Path) -> None:
    doc, data = synthetic()
    doc["animations"].insert(0, {"samplers": [{"input": 0, "output": 0}],
                                 "channels": [{"sampler": 0, "target": {"node": 1, "path": "weights"}}]})  # fmt: skip
    path = tmp_path / "morph.glb"
    path.write_bytes(glb_bytes(doc, data))
    assert [c.name for c in read_gltf(path)] == ["spin"]


def test_nodes_listed_children_first_are_reordered_parents_first(tmp_path: Path) -> None:
    doc, data = synthetic()
    n = 50
    # Node i is the child of node i + 1: the file lists the leaf first and the root last.
    doc["nodes"] = [
        {"name": f"n{i}", "translation": [0, 1, 0], **({"children": [i - 1]} if i else {})} for i in range(n)
    ]
    doc["animations"][0]["channels"] = [{"sampler": 0, "target": {"node": 0, "path": "rotation"}}]
    path = tmp_path / "chain.glb"
    path.write_bytes(glb_bytes(doc, data))
    (clip,) = read_gltf(path)
    assert clip.skeleton.names == [f"n{i}" for i in reversed(range(n))]
    np.testing.assert_array_equal(clip.skeleton.parents, np.arange(n) - 1)
    np.testing.assert_allclose(clip.positions()[:, -1], [[0, n, 0]] * clip.num_samples, atol=1e-9)
