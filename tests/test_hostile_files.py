"""Crafted files, as an attacker or a careless user would write them: nothing is read outside a glTF file's
folder, what a reader allocates is bounded, no path is quadratic, and every failure is one FormatError."""

from __future__ import annotations

import base64
import copy
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from test_io_acl import TINY
from test_io_gltf import synthetic

from loligo.anim.clip import Clip
from loligo.anim.limits import DEFAULT_MAX_BONE_SAMPLES, max_bone_samples, set_max_bone_samples
from loligo.anim.offline import compress
from loligo.anim.offline.tracks import levers
from loligo.anim.runtime import CompressedClip
from loligo.errors import FormatError
from loligo.io import load_clip
from loligo.io.acl import read_acl
from loligo.io.bvh import read_bvh
from loligo.io.gltf import _unique_names, read_gltf
from loligo.io.json_limits import check_json_value, parse_json

# --- glTF buffer URIs --------------------------------------------------------------------------------------------


@pytest.fixture
def model(tmp_path: Path) -> tuple[Path, dict, bytes]:
    """A folder ``model/`` for the glTF file and, outside it, ``secret.bin``: valid buffer bytes that would load
    as animation data if the reader ever reached them."""
    doc, data = synthetic()
    folder = tmp_path / "model"
    folder.mkdir()
    (tmp_path / "secret.bin").write_bytes(data)
    return folder, doc, data


def _gltf_with_uri(folder: Path, doc: dict, uri: str) -> Path:
    doc = copy.deepcopy(doc)
    doc["buffers"][0]["uri"] = uri
    path = folder / "a.gltf"
    path.write_text(json.dumps(doc))
    return path


def _refused(path: Path, fragment: str) -> None:
    with pytest.raises(FormatError) as info:
        read_gltf(path)
    message = str(info.value)
    assert "\n" not in message and "/buffers/0/uri" in message and fragment in message, message


def _percent(text: str) -> str:
    return "".join(f"%{b:02X}" for b in text.encode())


@pytest.mark.parametrize(
    ("uri", "fragment"),
    [
        ("../secret.bin", "outside the glTF file's folder"),
        ("%2E%2E/secret.bin", "outside the glTF file's folder"),
        ("..%2Fsecret.bin", "outside the glTF file's folder"),
        ("sub/../../secret.bin", "outside the glTF file's folder"),
        ("{secret}", "only data URIs and relative file paths"),
        ("{secret_percent}", "only data URIs and relative file paths"),
        ("file://{secret}", "only data URIs and relative file paths"),
        ("https://example.com/a.bin", "only data URIs and relative file paths"),
        ("/dev/zero", "only data URIs and relative file paths"),
        ("%2Fdev%2Fzero", "only data URIs and relative file paths"),
        ("C:/secret.bin", "only data URIs and relative file paths"),
        ("%FF.bin", "not percent-encoded UTF-8"),
        ("a%00.bin", "only data URIs and relative file paths"),
    ],
)
def test_a_uri_that_leaves_the_folder_is_refused(model, uri: str, fragment: str) -> None:
    folder, doc, _ = model
    secret = str(folder.parent / "secret.bin")
    _refused(_gltf_with_uri(folder, doc, uri.format(secret=secret, secret_percent=_percent(secret))), fragment)


def test_a_symlink_out_of_the_folder_is_refused_and_one_inside_is_read(model) -> None:
    folder, doc, data = model
    (folder / "link.bin").symlink_to(folder.parent / "secret.bin")
    _refused(_gltf_with_uri(folder, doc, "link.bin"), "outside the glTF file's folder")
    (folder / "sub").mkdir()
    (folder / "sub" / "real.bin").write_bytes(data)
    (folder / "inside.bin").symlink_to(folder / "sub" / "real.bin")
    for uri in ("inside.bin", "sub/real.bin", "sub/../inside.bin", "sub%2Freal.bin"):
        (clip,) = read_gltf(_gltf_with_uri(folder, doc, uri), rate=2.0)
        assert clip.num_samples == 3


def test_devices_fifos_and_folders_in_the_folder_are_refused(model) -> None:
    folder, doc, _ = model
    (folder / "zero.bin").symlink_to("/dev/zero")
    _refused(_gltf_with_uri(folder, doc, "zero.bin"), "outside the glTF file's folder")
    os.mkfifo(folder / "fifo.bin")
    _refused(_gltf_with_uri(folder, doc, "fifo.bin"), "not a regular file")  # and it does not block
    (folder / "dir.bin").mkdir()
    _refused(_gltf_with_uri(folder, doc, "dir.bin"), "not a regular file")


def test_at_most_byte_length_is_read_from_a_buffer_file(model) -> None:
    folder, doc, data = model
    (folder / "big.bin").write_bytes(data + b"\0" * (8 << 20))
    (clip,) = read_gltf(_gltf_with_uri(folder, doc, "big.bin"), rate=2.0)
    assert clip.num_samples == 3


# --- glTF values ------------------------------------------------------------------------------------------------


def test_unique_naming_of_100000_nodes_is_linear() -> None:
    names = ["bone"] * 50_000 + [f"bone_{k}" for k in range(1, 50_001)]
    start = time.perf_counter()
    unique = _unique_names(names)
    assert time.perf_counter() - start < 2.0
    assert len(set(unique)) == len(names) and unique[:3] == ["bone", "bone_1", "bone_2"]
    assert _unique_names(["a", "a", "a_1", "a"]) == ["a", "a_1", "a_1_1", "a_2"]


def _embedded(doc: dict, data: bytes) -> dict:
    doc = copy.deepcopy(doc)
    doc["buffers"][0]["uri"] = "data:application/gltf-buffer;base64," + base64.b64encode(data).decode()
    return doc


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda d: d["nodes"][0].update(rotation=[1e308, 1e308, 0, 0]), "beyond the float range"),
        (lambda d: d["nodes"][0].update(name="\ud800"), "lone surrogate"),
        (lambda d: d["accessors"][0].update(count="HUGE"), "beyond the 64-bit range"),
        (lambda d: d["accessors"][2].update(count=10**15), "over the limit of"),
        (lambda d: d.update(extras=json.loads("[" * 100 + "]" * 100)), "nested deeper than 64 levels"),
    ],
)
def test_hostile_gltf_values_are_one_line_errors(tmp_path: Path, edit, fragment: str) -> None:
    doc = _embedded(*synthetic())
    edit(doc)
    path = tmp_path / "a.gltf"
    path.write_text(json.dumps(doc).replace('"HUGE"', "9" * 5000))
    with pytest.raises(FormatError) as info:
        read_gltf(path)
    assert "\n" not in str(info.value) and fragment in str(info.value), str(info.value)


def test_json_nested_100000_deep_is_a_format_error() -> None:
    with pytest.raises(FormatError, match="nested deeper than"):
        parse_json("[" * 100_000 + "]" * 100_000, "x.gltf")
    with pytest.raises(FormatError, match="nested deeper than 64"):
        check_json_value(json.loads("[" * 65 + "]" * 65), "x.acl.sjson")
    check_json_value(json.loads("[" * 64 + "]" * 64), "x.acl.sjson")


# --- BVH --------------------------------------------------------------------------------------------------------


def _bvh(tmp_path: Path, channels: str = "3 Zrotation Xrotation Yrotation", frames: str = "1",
         frame_time: str = "0.033333", rows: str = "0 0 0") -> Path:  # fmt: skip
    path = tmp_path / "x.bvh"
    path.write_text(
        f"HIERARCHY\nROOT hips\n{{\n OFFSET 0 0 0\n CHANNELS {channels}\n}}\nMOTION\nFrames: {frames}\n"
        f"Frame Time: {frame_time}\n{rows}\n"
    )
    return path


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"channels": "0", "frames": "20000000", "rows": ""}, "over the limit of 4194304"),
        ({"channels": "0", "frames": "1000000000000000", "rows": ""}, "raise it with `loligo --max-bone-samples N`"),
        ({"channels": "0", "frames": "9" * 5000, "rows": ""}, "expected a number of frames"),
        ({"frames": "²"}, "expected a number of frames of 1 or more, found '²'"),
        ({"frames": "١"}, "expected a number of frames"),
        ({"channels": "³"}, "expected the number of channels (0 to 6), found '³'"),
        ({"frame_time": "5e-324"}, "at most 1e+06 Hz"),
        ({"frame_time": "١"}, "expected a positive frame time"),
    ],
)
def test_hostile_bvh_numbers_are_one_line_errors(tmp_path: Path, kwargs: dict, fragment: str) -> None:
    path = _bvh(tmp_path, **kwargs)
    start = time.perf_counter()
    with pytest.raises(FormatError) as info:
        read_bvh(path, unit=0.01)
    assert time.perf_counter() - start < 2.0
    assert "\n" not in str(info.value) and fragment in str(info.value), str(info.value)


def test_the_bone_sample_limit_can_be_raised(tmp_path: Path) -> None:
    path = _bvh(tmp_path, channels="0", frames=str(DEFAULT_MAX_BONE_SAMPLES + 1), rows="")
    with pytest.raises(FormatError, match="over the limit"):
        read_bvh(path, unit=0.01)
    set_max_bone_samples(DEFAULT_MAX_BONE_SAMPLES + 1)
    try:
        assert read_bvh(path, unit=0.01).num_samples == DEFAULT_MAX_BONE_SAMPLES + 1
    finally:
        set_max_bone_samples(DEFAULT_MAX_BONE_SAMPLES)
    assert max_bone_samples() == DEFAULT_MAX_BONE_SAMPLES


def _chain_bvh(path: Path, levels: int, frames: int = 3) -> Path:
    lines = ["HIERARCHY"]
    for i in range(levels):
        lines += [
            f"{'ROOT' if i == 0 else 'JOINT'} j{i}",
            "{",
            "OFFSET 0 1 0",
            "CHANNELS 3 Zrotation Xrotation Yrotation",
        ]
    lines += ["}"] * levels + ["MOTION", f"Frames: {frames}", "Frame Time: 0.0333333"]
    lines += [" ".join(["0"] * (3 * levels))] * frames
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_10000_level_chain_reads_and_its_levers_are_linear(tmp_path: Path) -> None:
    start = time.perf_counter()
    clip = read_bvh(_chain_bvh(tmp_path / "chain.bvh", 10_000), unit=0.01)
    assert clip.num_bones == 10_000 and time.perf_counter() - start < 10.0
    parents = clip.skeleton.parents
    positions = np.cumsum(clip.translations, axis=1)
    shell = np.full(clip.num_bones, 0.03)
    levers(parents[:100], positions[:, :100], shell[:100], np.zeros(100, bool))  # compiled before timing
    start = time.perf_counter()
    rot_lever, scale_lever = levers(parents, positions, shell, np.zeros(clip.num_bones, bool))
    assert time.perf_counter() - start < 2.0
    # The root's lever reaches the far end of the 100 m chain (bounded through the deep levels, never under).
    assert rot_lever[0] >= 99.99 + 0.03 and scale_lever[0] >= rot_lever[0]


# --- ACL --------------------------------------------------------------------------------------------------------


def _acl_many_bones(bones: int, samples: int) -> str:
    rows = " ".join("[ 0, 0, 0, 1 ]" for _ in range(samples))
    names = "\n".join(f'{{ name = "b{i}" parent = "{"" if i == 0 else f"b{i - 1}"}" vertex_distance = 3 }}'
                      for i in range(bones))  # fmt: skip
    return (f"version = 5\nclip = {{ name = \"x\" num_samples = {samples} sample_rate = 30 }}\nbones = [\n{names}\n]\n"
            f'tracks = [ {{ name = "b0" rotations = [ {rows} ] }} ]\n')  # fmt: skip


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (lambda: _acl_many_bones(1500, 5000), "5000 samples x 1500 bones = 7500000 bone samples is over the limit"),
        (lambda: TINY.replace("version = 5", "version = " + "5" * 5000), "/version: an integer of"),
        (lambda: TINY.replace("sample_rate = 30", "sample_rate = 30 extra = " + "[" * 100_000 + "]" * 100_000),
         "nested deeper than 64 levels"),
        (lambda: TINY.replace('name = "tiny"', 'name = "tiny\\ud800"'), "/clip/name: a lone surrogate"),
        (lambda: TINY.replace('name = "head"', 'name = "\\udfff"'), "lone surrogate"),
    ],
)  # fmt: skip
def test_hostile_acl_files_are_one_line_errors(tmp_path: Path, text, fragment: str) -> None:
    path = tmp_path / "x.acl.sjson"
    path.write_text(text())
    start = time.perf_counter()
    with pytest.raises(FormatError) as info:
        read_acl(path)
    assert time.perf_counter() - start < 10.0
    assert "\n" not in str(info.value) and fragment in str(info.value), str(info.value)


# --- .lanim -----------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bitsquid_clip() -> CompressedClip:
    return compress(load_clip(DATA / "bvh" / "pybvh_bvh_test2.bvh"), profile="bitsquid")


def test_a_sample_count_only_the_header_states_is_bounded(bitsquid_clip: CompressedClip) -> None:
    # A pose held still: no track is animated, so no key in the stream vouches for the sample count.
    clip = load_clip(DATA / "bvh" / "pybvh_bvh_test2.bvh")
    still = Clip(clip.skeleton, clip.sample_rate, *(np.repeat(a[:1], 2, axis=0) for a in (clip.rotations,
                 clip.translations, clip.scales)))  # fmt: skip
    claimed = dataclasses.replace(compress(still), num_samples=2**32 - 1)
    loaded = CompressedClip.from_bytes(claimed.to_bytes(), "claimed.lanim")
    start = time.perf_counter()
    with pytest.raises(FormatError, match=r"claimed.lanim: 4294967295 samples x \d+ bones .* over the limit"):
        loaded.decompress()
    assert time.perf_counter() - start < 5.0
    with pytest.raises(FormatError, match="at most 1e\\+06 Hz"):
        bitsquid_clip.decompress(rate=1e9)
    with pytest.raises(FormatError, match="over the limit .*--max-bone-samples"):
        bitsquid_clip.decompress(rate=1e6)


@pytest.mark.parametrize("field", ["bind_rotations", "bind_translations", "bind_scales"])
@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_a_non_finite_bind_pose_is_refused(bitsquid_clip: CompressedClip, field: str, value: float) -> None:
    bad = getattr(bitsquid_clip, field).copy()
    bad[1, 0] = value
    data = dataclasses.replace(bitsquid_clip, **{field: bad}).to_bytes()  # a valid CRC over the bad values
    with pytest.raises(FormatError, match="of bone 1 hold NaN or infinity"):
        CompressedClip.from_bytes(data, "bad.lanim")
