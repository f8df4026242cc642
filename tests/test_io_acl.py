"""ACL .acl.sjson clips and track lists: every shared file, a hand-worked clip, round trips, every failure mode,
and random edits."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import sjson as peer_sjson  # the PyPI parser: an independent reading of the same files
from conftest import DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.anim import Clip, Skeleton
from loligo.anim.error import measure_error
from loligo.anim.scalar_tracks import ScalarTrack, ScalarTrackSet
from loligo.errors import FormatError, LoligoError
from loligo.io import load_clip, save_clip
from loligo.io.acl import read_acl_clip, read_acl_tracks, write_acl_clip, write_acl_tracks
from loligo.math.quat import quat_normalize

ACL = DATA / "acl"
CLIPS = sorted(p for p in ACL.glob("*.acl.sjson") if not p.name.startswith(("track_list", "format_reference")))
TRACK_LISTS = sorted(ACL.glob("track_list_*.acl.sjson"))
REFERENCE_FORMAT = ACL / "format_reference.acl.sjson"
CM = 0.01

TINY = """\
version = 5
clip = {
	name = "tiny"
	num_samples = 3
	sample_rate = 30
}
bones = [
	{ name = "root" parent = "" vertex_distance = 3.0 bind_translation = [ 0, 90, 0 ] }
	{ name = "spine" parent = "root" vertex_distance = 3.0 }
	{ name = "head" parent = "spine" vertex_distance = 2.5 bind_rotation = [ 0, 0, 0.7071067811865476, 0.7071067811865476 ] }
]
tracks = [
	{
		name = "root"
		rotations = [ [ 0, 0, 0, 1 ] [ 0, 0.09983341664682815, 0, 0.9950041652780258 ] [ 0, 0.19866933079506122, 0, 0.9800665778412416 ] ]
		translations = [ [ 0, 90, 0 ] [ 1, 90, 0 ] [ 2, 90.5, 0 ] ]
	}
	{
		name = "spine"
		translations = [ [ 0, 20, 0 ] [ 0, 20, 0 ] [ 0, 20, 0 ] ]
		scales = [ [ 1, 1, 1 ] [ 1.1, 1, 1 ] [ 1.2, 1, 1 ] ]
	}
	{
		name = "head"
		rotations = [ [ 0, 0, 0, 1 ] [ 0, 0, 0, 1 ] [ 0.04997916927067833, 0, 0, 0.9987502603949663 ] ]
		translations = [ [ 0, 30, 0 ] [ 0, 30, 0 ] [ 0, 30, 0 ] ]
	}
]
"""


def write(tmp_path: Path, text: str, name: str = "x.acl.sjson") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_shared_file_is_covered() -> None:
    assert len(CLIPS) == 14 and len(TRACK_LISTS) == 3
    assert {p.name for p in ACL.glob("*.acl.sjson")} == {p.name for p in CLIPS + TRACK_LISTS + [REFERENCE_FORMAT]}


# --- every shared clip, against an independent parse ------------------------------------------------------------


def peer_tracks(path: Path) -> tuple[dict, dict[str, dict[str, np.ndarray]]]:
    doc = peer_sjson.loads(path.read_text())
    return doc, {t["name"]: {k: np.array(v) for k, v in t.items() if k != "name"} for t in doc["tracks"]}


@pytest.mark.parametrize("path", CLIPS, ids=lambda p: p.name.removesuffix(".acl.sjson"))
def test_shared_clip_loads_with_the_values_of_the_file(path: Path) -> None:
    clip = read_acl_clip(path, unit=CM)
    doc, tracks = peer_tracks(path)
    assert clip.num_bones == len(doc["bones"]) == 44
    assert clip.num_samples == doc["clip"]["num_samples"] and clip.sample_rate == 24.0
    assert clip.name == doc["clip"]["name"]
    for i, bone in enumerate(doc["bones"]):
        assert clip.skeleton.names[i] == bone["name"]
        parent = clip.skeleton.parents[i]
        assert (clip.skeleton.names[parent] if parent >= 0 else "") == bone["parent"]
        if "bind_translation" in bone:
            assert np.allclose(clip.skeleton.bind_translations[i], np.array(bone["bind_translation"]) * CM, atol=1e-15)
    for name, track in tracks.items():
        i = clip.skeleton.index(name)
        if "rotations" in track:
            assert np.allclose(clip.rotations[:, i], quat_normalize(track["rotations"]), atol=1e-15)
        else:
            assert np.array_equal(clip.rotations[:, i], np.tile([0.0, 0.0, 0.0, 1.0], (clip.num_samples, 1)))
        expect_t = track["translations"] * CM if "translations" in track else np.zeros((clip.num_samples, 3))
        assert np.allclose(clip.translations[:, i], expect_t, atol=1e-15)
        expect_s = track["scales"] if "scales" in track else np.ones((clip.num_samples, 3))
        assert np.array_equal(clip.scales[:, i], expect_s)
    # CMU actors are about 1.56 m tall in these files (../shared/data/README.md): centimetres it is.
    pos = clip.positions()
    height = (pos[..., 1].max(axis=1) - pos[..., 1].min(axis=1)).max()
    assert 1.2 < height < 2.0


def test_multi_root_and_scaled_variants() -> None:
    multi = read_acl_clip(ACL / "09_02_multi_root.acl.sjson")
    assert int(np.count_nonzero(multi.skeleton.parents < 0)) == 3
    zero = read_acl_clip(ACL / "09_02_with_zero_scale.acl.sjson")
    head = zero.skeleton.index("head")
    assert np.any(zero.scales[:, head, 0] == 0.0) and np.any(zero.scales[:, head, 0] < 0.0)


def test_hand_worked_clip(tmp_path: Path) -> None:
    clip = read_acl_clip(write(tmp_path, TINY), unit=CM)
    assert clip.skeleton.names == ["root", "spine", "head"]
    assert list(clip.skeleton.parents) == [-1, 0, 1]
    assert clip.skeleton.bind_translations[0] == pytest.approx([0.0, 0.9, 0.0])
    assert clip.rotations[:, 1] == pytest.approx(np.tile([0.0, 0.0, 0.0, 1.0], (3, 1)))  # missing: identity
    assert clip.scales[:, 0] == pytest.approx(np.ones((3, 3)))
    # Sample 2: the root turns 0.4 rad about y, which leaves the spine's (0, 20, 0) alone; the spine's x scale
    # leaves the head's (0, 30, 0) alone: head at (2, 90.5 + 20 + 30, 0) cm.
    assert clip.positions()[2, 2] == pytest.approx([0.02, 1.405, 0.0], abs=1e-12)
    # Sample 1: the spine's x scale 1.1 stretches the head's x axis in object space: a point 1 m along the
    # head's x sits 1.1 m * cos(0.2) along x (root turn) and -1.1 * sin(0.2) along z.
    world = clip.to_object_space()[1, 2]
    assert world[:3, 0] == pytest.approx([1.1 * np.cos(0.2), 0.0, -1.1 * np.sin(0.2)], abs=1e-9)


# --- track lists ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", TRACK_LISTS, ids=lambda p: p.name.removesuffix(".acl.sjson"))
def test_shared_track_list_loads(path: Path) -> None:
    tracks = read_acl_tracks(path)
    doc = peer_sjson.loads(path.read_text())
    kind = path.name.removeprefix("track_list_").removesuffix(".acl.sjson")
    assert tracks.types == [kind] * len(doc["tracks"]) and tracks.num_samples == doc["track_list"]["num_samples"]
    assert tracks.sample_rate == 24.0 and tracks.name == "test_list"
    for track, raw in zip(tracks.tracks, doc["tracks"], strict=True):
        assert track.name == raw["name"]
        assert track.precision == raw["precision"]
        assert np.array_equal(track.samples, np.array(raw["data"], dtype=np.float64))
    assert tracks.count_constant() >= 1  # each shared list starts with a constant track
    with pytest.raises(FormatError, match="track list.*loligo inspect"):
        read_acl_clip(path)


def test_clip_is_refused_by_the_track_list_reader() -> None:
    with pytest.raises(FormatError, match="ACL clip.*loligo compress"):
        read_acl_tracks(CLIPS[0])


def test_qvvf_track_list_and_hex_floats(tmp_path: Path) -> None:
    text = """version = 5
track_list = { name = "ik" num_samples = 2 sample_rate = 30 is_binary_exact = true }
tracks = [
	{
		name = "hand" type = "qvvf" precision = "3A83126F" output_index = 0 parent_index = 1 shell_distance = "40400000"
		data = [
			[ [ "0", "0", "0", "3F800000" ] [ "3F800000", "40000000", "0" ] [ "3F800000", "3F800000", "3F800000" ] ]
			[ [ "3F000000", "3F000000", "3F000000", "3F000000" ] [ "BF800000", "0", "0" ] [ "40000000", "3F800000", "3F800000" ] ]
		]
	}
]
"""
    tracks = read_acl_tracks(write(tmp_path, text))
    track = tracks.tracks[0]
    assert track.type == "qvvf" and track.samples.shape == (2, 10)
    assert track.samples[0].tolist() == [0, 0, 0, 1, 1, 2, 0, 1, 1, 1]
    assert track.samples[1].tolist() == [0.5, 0.5, 0.5, 0.5, -1, 0, 0, 2, 1, 1]
    assert track.precision == pytest.approx(0.001, rel=1e-6)  # float32 bits of 0.001
    assert track.settings == {"output_index": 0, "parent_index": 1, "shell_distance": 3.0}


@pytest.mark.parametrize("path", TRACK_LISTS, ids=lambda p: p.name.removesuffix(".acl.sjson"))
def test_track_list_round_trip_is_exact(path: Path, tmp_path: Path) -> None:
    tracks = read_acl_tracks(path)
    write_acl_tracks(tracks, tmp_path / "out.acl.sjson")
    assert read_acl_tracks(tmp_path / "out.acl.sjson") == tracks


# --- the format reference --------------------------------------------------------------------------------------


def test_format_reference_is_documentation_not_a_loadable_file() -> None:
    # It writes `type = float4f` without quotes (not SJSON, and not read by ACL's own parser either), holds a
    # clip and a track list in one document, and shows 2 samples where num_samples says 73.
    for reader in (read_acl_clip, read_acl_tracks):
        with pytest.raises(FormatError) as err:
            reader(REFERENCE_FORMAT)
        assert "format_reference.acl.sjson: line 212, column 10:" in str(err.value)
        assert "\n" not in str(err.value)


def _reference_halves() -> tuple[str, str]:
    """The clip and track-list halves of the format reference, with the sample counts its examples show."""
    text = REFERENCE_FORMAT.read_text().replace("type = float4f", 'type = "float4f"')
    text = text.replace("num_samples = 73", "num_samples = 2")
    clip_half, list_half = text.split("// BEGIN TRACK LIST RELATED DATA")
    return clip_half, "version = 5\n" + list_half


def test_every_field_of_the_format_reference_is_read(tmp_path: Path) -> None:
    clip_half, list_half = _reference_halves()
    clip = read_acl_clip(write(tmp_path, clip_half, "clip.acl.sjson"), unit=CM)
    assert clip.name == "A clip" and clip.sample_rate == 30.0 and clip.num_samples == 2
    assert clip.skeleton.names == ["root", "bone1"] and list(clip.skeleton.parents) == [-1, 0]
    assert clip.rotations[1, 0].tolist() == [1.0, 0.0, 0.0, 0.0]
    assert clip.translations[1, 0] == pytest.approx([0.01, 0.0, 0.0])
    tracks = read_acl_tracks(write(tmp_path, list_half, "list.acl.sjson"))
    track = tracks.tracks[0]
    assert (track.name, track.type, track.precision) == ("Right Hand IK", "float4f", 0.0001)
    assert track.settings["output_index"] == 12 and track.settings["parent_index"] == 2
    assert track.settings["shell_distance"] == 3.0 and track.settings["bind_rotation"] == [0.0, 0.0, 0.0, 1.0]
    assert track.samples.tolist() == [[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0]]


# --- writing ---------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", CLIPS, ids=lambda p: p.name.removesuffix(".acl.sjson"))
def test_round_trip_of_every_shared_clip(path: Path, tmp_path: Path) -> None:
    clip = read_acl_clip(path, unit=CM)
    out = tmp_path / path.name
    save_clip(clip, out)  # the dispatcher: .acl.sjson in centimetres by default
    back = load_clip(out)
    assert back.skeleton == clip.skeleton and back.name == clip.name
    # Dividing and multiplying by the unit could move a value by an ulp; on these files it does not.
    assert back == clip
    assert np.array_equal(back.skeleton.bind_translations, clip.skeleton.bind_translations)
    assert measure_error(clip, back).max == 0.0


def test_binary_exact_round_trip_is_bit_exact(tmp_path: Path) -> None:
    clip = read_acl_clip(ACL / "09_02_with_scale.acl.sjson", unit=1.0)
    out = tmp_path / "hex.acl.sjson"
    write_acl_clip(clip, out, unit=1.0, binary_exact=True)
    text = out.read_text()
    assert "is_binary_exact = true" in text and re.search(r'"[0-9A-F]{16}"', text)
    assert read_acl_clip(out, unit=1.0) == clip


def test_written_file_is_what_acl_reads(tmp_path: Path) -> None:
    clip = read_acl_clip(write(tmp_path, TINY), unit=CM)
    out = tmp_path / "out.acl.sjson"
    write_acl_clip(clip, out, unit=CM, vertex_distance=0.03)
    doc = peer_sjson.loads(out.read_text())
    assert doc["version"] == 5 and doc["clip"]["num_samples"] == 3 and doc["clip"]["sample_rate"] == 30
    assert [b["vertex_distance"] for b in doc["bones"]] == [3, 3, 3]
    assert doc["bones"][0]["bind_translation"] == pytest.approx([0, 90, 0])
    assert [sorted(t) for t in doc["tracks"]] == [
        ["name", "rotations", "translations"],
        ["name", "scales", "translations"],
        ["name", "rotations", "translations"],
    ]


def test_a_failed_write_leaves_the_old_file(tmp_path: Path) -> None:
    out = tmp_path / "keep.acl.sjson"
    out.write_text("old")
    with pytest.raises(LoligoError, match="vertex distance"):
        write_acl_clip(read_acl_clip(write(tmp_path, TINY)), out, vertex_distance=-1.0)
    assert out.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["keep.acl.sjson", "x.acl.sjson"]


def clips() -> st.SearchStrategy[Clip]:
    @st.composite
    def build(draw) -> Clip:
        b = draw(st.integers(1, 5))
        s = draw(st.integers(1, 6))
        parents = [-1] + [draw(st.integers(-1, i - 1)) for i in range(1, b)]
        seed = draw(st.integers(0, 2**32 - 1))
        rng = np.random.default_rng(seed)
        names = [draw(st.text(min_size=1, max_size=6)) + f"#{i}" for i in range(b)]
        rot = quat_normalize(rng.normal(size=(s, b, 4)))
        tr = rng.normal(scale=draw(st.sampled_from([1e-3, 1.0, 1e3])), size=(s, b, 3))
        sc = rng.normal(size=(s, b, 3)) if draw(st.booleans()) else None
        rate = draw(st.sampled_from([24.0, 30.0, 29.97, 120.0]))
        return Clip(Skeleton(names, parents), rate, rot, tr, sc, name=draw(st.text(max_size=8)))

    return build()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clip=clips(), binary_exact=st.booleans())
def test_round_trip_of_random_clips(clip: Clip, binary_exact: bool, tmp_path: Path) -> None:
    out = tmp_path / "r.acl.sjson"
    write_acl_clip(clip, out, unit=1.0, binary_exact=binary_exact)
    back = read_acl_clip(out, unit=1.0)
    assert back.skeleton.names == clip.skeleton.names and back.sample_rate == clip.sample_rate
    assert np.array_equal(back.translations, clip.translations) and np.array_equal(back.scales, clip.scales)
    assert np.max(np.abs(back.rotations - clip.rotations)) <= 2e-16


# --- bad input -------------------------------------------------------------------------------------------------

BAD = [
    (lambda t: t.replace("version = 5", "version = 6"), "/version", "unsupported ACL format version 6"),
    (lambda t: t.replace("version = 5", "version = 0"), "/version", "expected 1 to 5"),
    (lambda t: t.replace("version = 5", 'version = "5"'), "/version", "unsupported"),
    (lambda t: t.replace("version = 5\n", ""), "/", "missing field 'version'"),
    (lambda t: t.replace("\tnum_samples = 3\n", ""), "/clip", "missing field 'num_samples'"),
    (lambda t: t.replace("num_samples = 3", "num_samples = 2.5"), "/clip/num_samples", "whole number"),
    (lambda t: t.replace("sample_rate = 30", "sample_rate = 0"), "/clip/sample_rate", "positive"),
    (lambda t: t.replace("sample_rate = 30", 'sample_rate = "fast"'), "/clip/sample_rate", "expected a number"),
    (lambda t: t.replace('parent = "spine"', 'parent = "neck"'), "/bones/2/parent", "no bone called 'neck'"),
    (lambda t: t.replace('parent = "root"', 'parent = "head"'), "/bones/1/parent", "comes after its child"),
    (lambda t: t.replace('name = "spine" parent', 'name = "root" parent'), "/bones/1/name", "more than once"),
    (
        lambda t: t.replace(
            '{ name = "spine" parent = "root" vertex_distance = 3.0 }', '{ name = "spine" parent = "root" }'
        ),
        "/bones/1",
        "missing field 'vertex_distance'",
    ),  # fmt: skip
    (
        lambda t: t.replace("[ 0, 0, 0.7071067811865476, 0.7071067811865476 ]", "[ 0, 0, 1 ]"),
        "/bones/2/bind_rotation",
        "expected 4 numbers, found 3",
    ),  # fmt: skip
    (
        lambda t: t.replace("[ 0, 0.09983341664682815, 0, 0.9950041652780258 ]", "[ 0, 0.1, 0 ]"),
        "/tracks/0/rotations/1",
        "expected 4 numbers, found 3",
    ),  # fmt: skip
    (
        lambda t: t.replace("[ 1, 90, 0 ] [ 2, 90.5, 0 ]", "[ 1, 90, 0 ]"),
        "/tracks/0/translations",
        "expected 3 samples",
    ),
    (lambda t: t.replace("[ 1.1, 1, 1 ]", "[ 1.1, true, 1 ]"), "/tracks/1/scales/1/1", "expected a number, found true"),
    (lambda t: t.replace("[ 1.1, 1, 1 ]", '[ 1.1, "1", 1 ]'), "/tracks/1/scales/1/1", "found a string"),
    (lambda t: t.replace("[ 1, 90, 0 ]", "[ 1e999, 90, 0 ]"), "/tracks/0/translations/1/0", "finite"),
    (
        lambda t: t.replace("[ 0, 0, 0, 1 ] [ 0, 0.0998", "[ 0, 0, 0, 0 ] [ 0, 0.0998"),
        "/tracks/0/rotations/0",
        "non-zero quaternion",
    ),  # fmt: skip
    (lambda t: t.replace('name = "head"\n', 'name = "tail"\n'), "/tracks/2/name", "no bone called 'tail'"),
    (lambda t: t.replace('name = "head"\n', 'name = "root"\n'), "/tracks/2/name", "already has a track"),
    (
        lambda t: t.replace(
            "rotations = [ [ 0, 0, 0, 1 ] [ 0, 0, 0, 1 ]", "rotation = [ [ 0, 0, 0, 1 ] [ 0, 0, 0, 1 ]"
        ),
        "/tracks/2/rotation",
        "unknown field 'rotation'",
    ),  # fmt: skip
    (
        lambda t: t.replace('name = "tiny"', 'name = "tiny" additive_format = "additive1"'),
        "/clip/additive_format",
        "additive clips",
    ),  # fmt: skip
    (lambda t: t.replace("clip = {", "track_list = {"), "/track_list", "loligo inspect shows its tracks"),
    (lambda t: t.replace("tracks = [", "bones2 = ["), "/bones2", "unknown field"),
    (lambda t: t.split("tracks = [")[0], "/", "missing field 'tracks'"),
    (
        lambda t: t.replace("num_samples = 3", "num_samples = 1000000000").split("tracks = [")[0] + "tracks = [ ]",
        "/clip/num_samples",
        "bone samples is over the limit of",
    ),  # fmt: skip
]


@pytest.mark.parametrize(("edit", "where", "what"), BAD, ids=[b[2] for b in BAD])
def test_bad_clip_names_file_place_and_expectation(edit, where: str, what: str, tmp_path: Path) -> None:
    text = edit(TINY)
    assert text != TINY
    path = write(tmp_path, text)
    with pytest.raises(FormatError) as err:
        read_acl_clip(path)
    message = str(err.value)
    assert message.startswith(f"{path}: {where}: ") and what in message and "\n" not in message


def test_sjson_syntax_errors_give_line_and_column(tmp_path: Path) -> None:
    path = write(tmp_path, TINY.replace("[ 1, 90, 0 ]", "[ 1, nan, 0 ]"))
    with pytest.raises(FormatError, match=r"x\.acl\.sjson: line 16, column \d+: "):
        read_acl_clip(path)
    with pytest.raises(FormatError, match="line 1, column"):
        read_acl_clip(write(tmp_path, "\xff\xfe", "bin.acl.sjson"))


def test_hex_values_are_checked(tmp_path: Path) -> None:
    text = TINY.replace('name = "tiny"', 'name = "tiny" is_binary_exact = true')
    ok = read_acl_clip(write(tmp_path, text.replace("[ 1, 90, 0 ]", '[ "3FF0000000000000", "0", 0 ]')), unit=1.0)
    assert ok.translations[1, 0].tolist() == [1.0, 0.0, 0.0]  # ACL writes hex without padding; decimals still read
    for bad, what in (('"7FF8000000000000"', "finite"), ('"xyz"', "hexadecimal"), ('"10000000000000000"', "64-bit")):
        with pytest.raises(FormatError, match=f"/tracks/0/translations/1/0: .*{what}"):
            read_acl_clip(write(tmp_path, text.replace("[ 1, 90, 0 ]", f"[ {bad}, 90, 0 ]")))
    with pytest.raises(FormatError, match="/tracks/0/translations/1/0: expected a number, found a string"):
        read_acl_clip(write(tmp_path, TINY.replace("[ 1, 90, 0 ]", '[ "3FF0000000000000", 90, 0 ]')))


def test_bad_track_lists(tmp_path: Path) -> None:
    base = (TRACK_LISTS[0]).read_text()
    cases = [
        (base.replace('type = "float3f"', 'type = "float5f"', 1), "/tracks/0/type", "unknown track type"),
        (base.replace('type = "float3f"', 'type = "float4f"', 1), "/tracks/0/data/0", "expected 4 numbers"),
        (base.replace("num_samples = 26", "num_samples = 27"), "/tracks/0/data", "expected 27 samples"),
        (
            base.replace('"1-float3f_animated"\n\t\ttype = "float3f"', '"1-float3f_animated"\n\t\ttype = "float1f"'),
            "/tracks/1/type",
            "one type",
        ),  # fmt: skip
        (base.replace("precision = 0.0001", "precision = null", 1), "/tracks/0/precision", "found null"),
    ]
    for text, where, what in cases:
        assert text != base
        with pytest.raises(FormatError) as err:
            read_acl_tracks(write(tmp_path, text))
        assert f": {where}: " in str(err.value) and what in str(err.value)


def test_model_rejects_malformed_tracks() -> None:
    with pytest.raises(FormatError, match="unknown type"):
        ScalarTrack("a", "float9f", np.zeros((2, 9)))
    with pytest.raises(FormatError, match="different sample counts"):
        ScalarTrackSet(
            [ScalarTrack("a", "float1f", np.zeros((2, 1))), ScalarTrack("b", "float1f", np.zeros((3, 1)))], 30
        )


# --- random edits: only the library's own errors -----------------------------------------------------------------


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_edits_give_only_library_errors(data, tmp_path: Path) -> None:
    text = TINY
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 8)))
        text = (
            text[:i]
            + data.draw(st.sampled_from(["", "0", "-", "[", "]", "{", '"', "e9", "x", "1.5", "=", "\n"]))
            + text[j:]
        )
    path = write(tmp_path, text)
    try:
        clip = read_acl_clip(path)
    except LoligoError as exc:
        assert "\n" not in str(exc)
    else:
        assert isinstance(clip, Clip)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, len(TINY.encode())), noise=st.binary(max_size=30))
def test_truncated_or_noisy_files_give_only_library_errors(cut: int, noise: bytes, tmp_path: Path) -> None:
    path = tmp_path / "t.acl.sjson"
    path.write_bytes(TINY.encode()[:cut] + noise)
    for reader in (read_acl_clip, read_acl_tracks):
        try:
            reader(path)
        except LoligoError as exc:
            assert "\n" not in str(exc)


def test_json_documents_are_read_too(tmp_path: Path) -> None:
    doc = peer_sjson.loads(TINY)
    clip = read_acl_clip(write(tmp_path, json.dumps(doc)), unit=CM)
    assert clip == read_acl_clip(write(tmp_path, TINY, "y.acl.sjson"), unit=CM)


@st.composite
def track_sets(draw) -> ScalarTrackSet:
    kind = draw(st.sampled_from(["float1f", "float2f", "float3f", "float4f", "vector4f", "qvvf"]))
    samples = draw(st.integers(0, 5))
    width = 10 if kind == "qvvf" else int(kind[5]) if kind.startswith("float") else 4
    values = st.floats(allow_nan=False, allow_infinity=False, width=draw(st.sampled_from([32, 64])))
    tracks = [
        ScalarTrack(
            draw(st.text(max_size=6)),
            kind,
            np.array(
                draw(st.lists(st.lists(values, min_size=width, max_size=width), min_size=samples, max_size=samples))
            ).reshape(samples, width),
            draw(st.none() | st.floats(1e-6, 1.0)),
            draw(
                st.fixed_dictionaries(
                    {}, optional={"output_index": st.integers(0, 99), "shell_distance": st.floats(0.1, 9)}
                )
            ),
        )
        for _ in range(draw(st.integers(1, 3)))
    ]
    return ScalarTrackSet(tracks, draw(st.sampled_from([24.0, 30.0, 59.94])), name=draw(st.text(max_size=5)))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tracks=track_sets())
def test_round_trip_of_random_track_lists(tracks: ScalarTrackSet, tmp_path: Path) -> None:
    out = tmp_path / "t.acl.sjson"
    write_acl_tracks(tracks, out)
    back = read_acl_tracks(out)
    assert back == tracks and [t.settings for t in back.tracks] == [t.settings for t in tracks.tracks]


TINY_LIST = """\
version = 5
track_list = { name = "list" num_samples = 3 sample_rate = 30 }
tracks = [
	{ name = "a" type = "float2f" precision = 0.001 data = [ [ 0, 1 ] [ 0.5, 1 ] [ 1, 1.5 ] ] }
	{ name = "b" type = "float2f" output_index = 3 data = [ [ 2, 2 ] [ 2, 2 ] [ 2, 2 ] ] }
]
"""


def test_tiny_track_list(tmp_path: Path) -> None:
    tracks = read_acl_tracks(write(tmp_path, TINY_LIST))
    assert tracks.names == ["a", "b"] and tracks.count_constant() == 1 and tracks.duration == pytest.approx(2 / 30)
    assert tracks.tracks[0].samples[2].tolist() == [1.0, 1.5] and tracks.tracks[1].settings == {"output_index": 3}


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_edits_of_a_track_list_give_only_library_errors(data, tmp_path: Path) -> None:
    text = TINY_LIST
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 8)))
        text = text[:i] + data.draw(st.sampled_from(["", "0", "[", "]", "}", '"', "x", "-1", "qvvf", "\n"])) + text[j:]
    try:
        read_acl_tracks(write(tmp_path, text))
    except LoligoError as exc:
        assert "\n" not in str(exc)
