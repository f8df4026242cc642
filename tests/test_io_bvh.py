"""BVH reader and writer on the shared files, hand-worked fixtures, every failure mode, and random edits."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import BVH_UNITS as UNITS
from conftest import DATA, REFERENCE
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from loligo.anim import Clip, Skeleton
from loligo.errors import FormatError, LoligoError
from loligo.io import load_clip, save_clip
from loligo.io.bvh import read_bvh, write_bvh
from loligo.math.quat import quat_normalize

BVH = DATA / "bvh"
# Metres per file unit, as measured in ../shared/data/README.md.
FILES = sorted(BVH.glob("*.bvh"))
ROUND_TRIP_TOL = 1e-6  # metres: the 1e-4 cm
SHELL = 0.03


def test_every_shared_file_is_covered():
    assert {p.stem for p in FILES} == set(UNITS)


# --- an independent reference: a separate minimal parse and scipy's Euler rotations ----------------------------


def reference_positions(path: Path, unit: float) -> tuple[list[str], np.ndarray]:
    """Names (end sites as ``<parent>_end``) and object-space positions ``(S, J, 3)`` in metres."""
    head, tail = re.split(r"^\s*MOTION\s*$", path.read_text(), maxsplit=1, flags=re.MULTILINE)
    toks = head.split()
    joints: list[dict] = []
    stack: list[int] = []
    i = 0
    while i < len(toks):
        t = toks[i]
        if t in ("ROOT", "JOINT"):
            joints.append({"name": toks[i + 1], "parent": stack[-1] if stack else -1, "channels": []})
            i += 2
        elif t == "End":
            joints.append({"name": joints[stack[-1]]["name"] + "_end", "parent": stack[-1], "channels": []})
            i += 2
        elif t == "{":
            stack.append(len(joints) - 1)
            i += 1
        elif t == "}":
            stack.pop()
            i += 1
        elif t == "OFFSET":
            joints[-1]["offset"] = np.array([float(v) for v in toks[i + 1 : i + 4]])
            i += 4
        elif t == "CHANNELS":
            n = int(toks[i + 1])
            joints[-1]["channels"] = toks[i + 2 : i + 2 + n]
            i += 2 + n
        else:
            i += 1
    frame_lines = [line for line in tail.splitlines() if line.strip()][2:]
    values = np.array([line.split() for line in frame_lines], dtype=float)
    samples = values.shape[0]
    world_rot: list[Rotation] = []
    world_pos = np.zeros((samples, len(joints), 3))
    col = 0
    for j, joint in enumerate(joints):
        local_t = np.tile(joint["offset"], (samples, 1))
        order, angles = "", []
        for c in joint["channels"]:
            if c.endswith("position"):
                local_t[:, "XYZ".index(c[0])] = values[:, col]
            else:
                order += c[0]
                angles.append(values[:, col])
            col += 1
        local_r = (
            Rotation.from_euler(order, np.stack(angles, -1), degrees=True) if order else Rotation.identity(samples)
        )
        p = joint["parent"]
        if p < 0:
            world_rot.append(local_r)
            world_pos[:, j] = local_t
        else:
            world_rot.append(world_rot[p] * local_r)
            world_pos[:, j] = world_pos[:, p] + world_rot[p].apply(local_t)
    return [jt["name"] for jt in joints], world_pos * unit


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_forward_kinematics_matches_an_independent_parse(path):
    unit = UNITS[path.stem]
    names, expected = reference_positions(path, unit)
    clip = read_bvh(path, unit=unit, end_sites=True)
    assert clip.skeleton.names == names
    np.testing.assert_allclose(clip.positions(), expected, rtol=0, atol=1e-9)
    # Without end sites the joints are the same bones, in the same order.
    plain = read_bvh(path, unit=unit)
    keep = [i for i, n in enumerate(names) if n in plain.skeleton.names]
    assert [names[i] for i in keep] == plain.skeleton.names
    np.testing.assert_allclose(plain.positions(), expected[:, keep], rtol=0, atol=1e-9)


def _acl_bone_counts() -> dict[str, int]:
    with open(REFERENCE / "acl-2.1.0-shared-bvh.csv") as f:
        return {row["clip"]: int(row["bones"]) for row in csv.DictReader(f) if row["bones"]}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_shape_rate_and_bone_count_match_the_file_and_acl(path):
    text = path.read_text()
    clip = read_bvh(path, unit=UNITS[path.stem])
    joints = len(re.findall(r"^\s*(?:ROOT|JOINT)\s", text, flags=re.MULTILINE))
    end_sites = len(re.findall(r"^\s*End\s+Site", text, flags=re.MULTILINE))
    assert clip.num_bones == joints == _acl_bone_counts()[path.stem]
    assert read_bvh(path, unit=1.0, end_sites=True).num_bones == joints + end_sites
    assert clip.num_samples == int(re.search(r"Frames:\s*(\d+)", text).group(1))
    frame_time = float(re.search(r"Frame Time:\s*(\S+)", text).group(1))
    assert clip.sample_rate == round(1.0 / frame_time)
    assert clip.name == path.stem
    # Bind pose: the OFFSETs in metres, no rotation.
    first_offset = np.array(re.search(r"OFFSET\s+(\S+)\s+(\S+)\s+(\S+)", text).groups(), dtype=float)
    np.testing.assert_allclose(clip.skeleton.bind_translations[0], first_offset * UNITS[path.stem])
    np.testing.assert_array_equal(clip.skeleton.bind_rotations[:, 3], 1.0)


def test_position_channels_on_every_joint_keep_bone_lengths():
    # Vicon writes position channels on every joint: they replace the OFFSET, so the skeleton must stay rigid
    # (every bone as long as its offset) except Hips, whose position channels carry the body's motion.
    clip = read_bvh(BVH / "ofxbvh_vicon_daito.bvh", unit=0.01)
    parents = clip.skeleton.parents
    pos = clip.positions()
    child = np.arange(1, clip.num_bones)
    lengths = np.linalg.norm(pos[:, child] - pos[:, parents[child]], axis=-1)
    offsets = np.linalg.norm(clip.skeleton.bind_translations[child], axis=-1)
    hips = clip.skeleton.index("Hips") - 1
    rigid = np.delete(np.abs(lengths - offsets).max(axis=0), hips)
    assert rigid.max() < 1e-9
    assert np.ptp(lengths[:, hips]) > 0.1  # the hips really move against their offset


# --- hand-worked fixtures -------------------------------------------------------------------------------------

HAND_WORKED = (
    "HIERARCHY\r\n"
    "ROOT  root\r\n"
    "{\r\n"
    "\tOFFSET 5 5 5\r\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n"
    "   JOINT arm\r\n"
    "\t{\r\n"
    "\t\tOFFSET 1 0 0  \r\n"
    "\t\tCHANNELS 1 Xrotation\r\n"
    "\r\n"
    "\t\tEnd Site\r\n"
    "\t\t{\r\n"
    "\t\t\tOFFSET 0 1 0\r\n"
    "\t\t}\r\n"
    "\t}\r\n"
    "\tJOINT slider\r\n"
    "\t{\r\n"
    "\t\tOFFSET 0 0 2\r\n"
    "\t\tCHANNELS 2 Yposition yrotation\r\n"
    "\t}\r\n"
    "}\r\n"
    "MOTION\r\n"
    "Frames:\t2\r\n"
    "Frame Time:   .0083333\r\n"
    "1 2 3 90 0 0 90 7 0\r\n"
    "\t0  0 0   0 90 0   0 0 90\r\n"
    "\r\n"
)
# Worked by hand. Frame 0: root at (1,2,3) turned 90 deg about z; arm offset (1,0,0) -> (0,1,0), so arm at
# (1,3,3); arm turns 90 deg about x, its end site (0,1,0) -> x: (0,0,1) -> root z: (0,0,1), so (1,3,4). Slider:
# y replaced by 7, offset (0,7,2) turned about z -> (-7,0,2), so (-6,2,5).
# Frame 1: root at origin turned 90 deg about x; arm offset (1,0,0) stays; arm at (1,0,0); no arm rotation, end
# site (0,1,0) -> (0,0,1), so (1,0,1). Slider offset (0,0,2) -> (0,-2,0); its y rotation moves nothing further.
HAND_WORKED_POSITIONS = np.array(
    [
        [[1, 2, 3], [1, 3, 3], [1, 3, 4], [-6, 2, 5]],
        [[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, -2, 0]],
    ],
    dtype=float,
)


def _write(tmp_path: Path, text: str, name: str = "fixture.bvh") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode())
    return path


def test_hand_worked_fixture(tmp_path):
    path = _write(tmp_path, HAND_WORKED)
    clip = read_bvh(path, unit=0.01, end_sites=True)
    assert clip.skeleton.names == ["root", "arm", "arm_end", "slider"]
    assert list(clip.skeleton.parents) == [-1, 0, 1, 0]
    assert clip.sample_rate == 120.0
    np.testing.assert_allclose(clip.positions(), HAND_WORKED_POSITIONS * 0.01, atol=1e-12)
    # The slider's y rotation is its own: at frame 1 it turns it 90 deg about y.
    np.testing.assert_allclose(clip.rotations[1, 3], [0, np.sin(np.pi / 4), 0, np.cos(np.pi / 4)], atol=1e-12)
    plain = read_bvh(path, unit=0.01)
    assert plain.skeleton.names == ["root", "arm", "slider"]
    np.testing.assert_allclose(plain.positions(), HAND_WORKED_POSITIONS[:, [0, 1, 3]] * 0.01, atol=1e-12)


def test_dispatcher_reads_and_writes_bvh(tmp_path):
    clip = load_clip(BVH / "pybvh_bvh_test2.bvh", unit="cm")
    save_clip(clip, tmp_path / "out.bvh", unit="cm")
    back = load_clip(tmp_path / "out.bvh", unit="cm")
    assert np.abs(back.positions() - clip.positions()).max() < ROUND_TRIP_TOL


def test_rate_that_is_not_a_whole_number_is_kept(tmp_path):
    path = _write(tmp_path, HAND_WORKED.replace(".0083333", "0.0417083"))  # 23.976 Hz film rate
    assert read_bvh(path, unit=1.0).sample_rate == pytest.approx(1 / 0.0417083, rel=1e-12)


# --- export -> import ---------------------------------------------------------------------------------------


def _shell_points(clip: Clip) -> np.ndarray:
    """Object-space bone origins and the three points at the shell distance on each bone's axes."""
    world = clip.to_object_space()
    origin = world[..., :3, 3]
    axes = world[..., :3, :3] * SHELL
    return np.concatenate((origin[..., None, :], origin[..., None, :] + np.swapaxes(axes, -1, -2)), axis=-2)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_export_then_import_reproduces_object_space(tmp_path, path):
    unit = UNITS[path.stem]
    clip = read_bvh(path, unit=unit)
    out = tmp_path / "out.bvh"
    write_bvh(clip, out, unit=unit)
    back = read_bvh(out, unit=unit)
    assert back.skeleton.names == clip.skeleton.names
    assert np.array_equal(back.skeleton.parents, clip.skeleton.parents)
    assert back.sample_rate == clip.sample_rate
    assert np.abs(_shell_points(back) - _shell_points(clip)).max() < ROUND_TRIP_TOL
    header = out.read_text().split("MOTION")[0]
    # ZYX rotation channels on every joint; positions on the roots and where the translation is animated.
    assert header.count("Zrotation Yrotation Xrotation") == clip.num_bones
    moving = np.ptp(clip.translations, axis=0).max(axis=-1) > 1e-9
    moving[clip.skeleton.parents < 0] = True
    assert header.count("Xposition Yposition Zposition") == int(moving.sum())
    assert not list(tmp_path.glob(".*.tmp"))


def test_export_keeps_animated_translations_of_inner_joints(tmp_path):
    clip = read_bvh(BVH / "ofxbvh_vicon_daito.bvh", unit=0.01)
    write_bvh(clip, tmp_path / "out.bvh", unit=0.01)
    header = (tmp_path / "out.bvh").read_text().split("MOTION")[0]
    hips = header[header.index("JOINT Hips") :]
    assert hips.split("CHANNELS", 1)[1].split("\n")[0].startswith(" 6 Xposition")


def test_export_writes_bones_depth_first(tmp_path):
    # Breadth-first order (parents first, but not depth first): the file comes back depth first, same poses.
    rng = np.random.default_rng(3)
    skeleton = Skeleton(["r", "a", "b", "a1", "b1"], [-1, 0, 0, 1, 2], bind_translations=rng.normal(size=(5, 3)))
    rot = quat_normalize(rng.normal(size=(4, 5, 4)))
    tr = np.broadcast_to(skeleton.bind_translations, (4, 5, 3)).copy()
    tr[:, 0] = rng.normal(size=(4, 3))
    clip = Clip(skeleton, 30.0, rot, tr)
    write_bvh(clip, tmp_path / "out.bvh", unit=0.01)
    back = read_bvh(tmp_path / "out.bvh", unit=0.01)
    assert back.skeleton.names == ["r", "a", "a1", "b", "b1"]
    order = [clip.skeleton.index(n) for n in back.skeleton.names]
    assert np.abs(back.positions() - clip.positions()[:, order]).max() < 1e-12


def _small_clip(**changes) -> Clip:
    skeleton = Skeleton(changes.pop("names", ["root", "child"]), [-1, 0], bind_translations=[[0, 0, 0], [0, 1, 0]])
    rot = np.tile([0.0, 0.0, 0.0, 1.0], (3, 2, 1))
    tr = np.tile([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]], (3, 1, 1))
    return Clip(skeleton, 30.0, rot, tr, **changes)


@pytest.mark.parametrize(
    ("clip", "message"),
    [
        (_small_clip(scales=np.full((3, 2, 3), 2.0)), "no scale channels: bone 'root' has scale"),
        (_small_clip(names=["root", "left arm"]), "bone name 'left arm' cannot be written"),
    ],
    ids=["scale", "name with a space"],
)
def test_export_refuses_what_bvh_cannot_hold_and_writes_nothing(tmp_path, clip, message):
    out = tmp_path / "out.bvh"
    with pytest.raises(FormatError, match=re.escape(message)) as err:
        write_bvh(clip, out, unit=0.01)
    assert str(out) in str(err.value)
    assert list(tmp_path.iterdir()) == []


# --- malformed input ----------------------------------------------------------------------------------------

GOOD = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT leg
  {
    OFFSET 0 -1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
0 1 0 0 0 0 10 20 30
0 1 0 0 0 0 10 20 30
"""


def test_good_fixture_is_valid(tmp_path):
    clip = read_bvh(_write(tmp_path, GOOD), unit=1.0)
    assert clip.num_samples == 2 and clip.skeleton.names == ["hips", "leg"]


def test_end_site_names_never_clash_with_joints(tmp_path):
    text = (
        GOOD.replace("JOINT leg", "JOINT hips_end")
        .replace("    End Site\n    {\n      OFFSET 0 -1 0\n    }\n", "")
        .replace(
            "  }\n}\nMOTION",
            "  }\n  End Site\n  {\n    OFFSET 1 0 0\n  }\n  End Site\n  {\n    OFFSET 2 0 0\n  }\n}\nMOTION",
        )
    )
    clip = read_bvh(_write(tmp_path, text), unit=1.0, end_sites=True)
    assert clip.skeleton.names == ["hips", "hips_end", "hips_end2", "hips_end3"]
    np.testing.assert_allclose(clip.translations[0, 2:], [[1, 0, 0], [2, 0, 0]])


BAD = {
    "truncated hierarchy": (GOOD[: GOOD.index("JOINT leg") + 14], "file ends early: expected 'OFFSET'", "line 7, column 4"),
    "missing closing brace": (GOOD.replace("    }\n  }\n}", "    }\n  }"), "expected '}' to close 1 open", "line 15"),
    "missing opening brace": (GOOD.replace("JOINT leg\n  {", "JOINT leg"), "expected '{', found 'OFFSET'", "line 7"),
    "extra closing brace": (GOOD.replace("}\nMOTION", "}\n}\nMOTION"), "'}' without a matching '{'", "line 16"),
    "unknown channel": (GOOD.replace("Zrotation Xrotation Yrotation\n    End", "Zrotation Xrot Yrotation\n    End"),
                        "unknown channel 'Xrot'", "line 9, column 26"),
    "fewer channel names than the count": (GOOD.replace("CHANNELS 3", "CHANNELS 4"), "unknown channel 'End'", "line 10"),
    "channel count over 6": (GOOD.replace("CHANNELS 3", "CHANNELS 7"), "at most 6 channels", "line 9, column 14"),
    "channel count not a number": (GOOD.replace("CHANNELS 3", "CHANNELS three"), "number of channels", "line 9"),
    "repeated channel": (GOOD.replace("Zrotation Xrotation Yrotation\n    End", "Zrotation Xrotation Xrotation\n    End"),
                         "channel Xrotation appears twice", "line 9, column 36"),
    "offset not a number": (GOOD.replace("OFFSET 0 -1 0\n    CHANNELS", "OFFSET 0 x 0\n    CHANNELS"),
                            "expected the y offset", "line 8, column 14"),
    "offset is nan": (GOOD.replace("OFFSET 0 -1 0\n    CHANNELS", "OFFSET 0 nan 0\n    CHANNELS"),
                      "not a finite number", "line 8"),
    "joint outside a root": (GOOD.replace("ROOT hips", "JOINT hips"), "JOINT must be inside", "line 2, column 1"),
    "root inside a joint": (GOOD.replace("JOINT leg", "ROOT leg"), "ROOT must be at the top level", "line 6"),
    "child of an end site": (GOOD.replace("      OFFSET 0 -1 0\n    }", "      OFFSET 0 -1 0\n      JOINT x\n    }"),
                             "End Site cannot have children", "line 13"),
    "duplicate joint name": (GOOD.replace("JOINT leg", "JOINT hips"), "joint name 'hips' appears twice", "line 6, column 9"),
    "no hierarchy keyword": (GOOD.replace("HIERARCHY", "HIERARCHIE"), "expected 'HIERARCHY'", "line 1, column 1"),
    "no joints": ("HIERARCHY\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n", "the hierarchy has no joints", "line 2"),
    "no motion": (GOOD[: GOOD.index("MOTION")], "expected MOTION", "line 15, column 2"),
    "missing frame count": (GOOD.replace("Frames: 2\n", ""), "expected 'Frames: <the number of frames>'", "line 17"),
    "frame count not a number": (GOOD.replace("Frames: 2", "Frames: two"), "number of frames of 1 or more", "line 17"),
    "zero frames": (GOOD.replace("Frames: 2", "Frames: 0"), "number of frames of 1 or more", "line 17"),
    "missing frame time": (GOOD.replace("Frame Time: 0.033333\n", ""), "expected 'Frame Time: <the frame time", "line 18"),
    "zero frame time": (GOOD.replace("0.033333", "0"), "positive frame time in seconds, found '0'", "line 18"),
    "negative frame time": (GOOD.replace("0.033333", "-0.03"), "positive frame time", "line 18"),
    "frame time not a number": (GOOD.replace("0.033333", "fast"), "positive frame time", "line 18"),
    "fewer frames than stated": (GOOD.replace("Frames: 2", "Frames: 3"), "Frames says 3 but only 2 frame lines", "line 20"),
    "more frames than stated": (GOOD.replace("Frames: 2", "Frames: 1"), "more frame lines than Frames says (1)", "line 20"),
    "missing value on a frame": (GOOD.replace("10 20 30\n0", "10 20\n0"), "frame 0 has 8 values, expected 9", "line 19"),
    "extra value on a frame": (GOOD[:-1] + " 40\n", "frame 1 has 10 values, expected 9", "line 20"),
    "nan value": (GOOD.replace("10 20 30\n0", "10 nan 30\n0"), "frame 0, channel 7: expected a finite number, found 'nan'",
                  "line 19, column 16"),
    "inf value": (GOOD[:-3] + "inf\n", "frame 1, channel 8", "line 20, column 19"),
    "word as a value": (GOOD.replace("0 1 0 0 0 0 10 20 30\n0", "0 1 0 0 zero 0 10 20 30\n0"),
                        "frame 0, channel 4: expected a finite number, found 'zero'", "line 19, column 9"),
    "motion header on the motion line": (GOOD.replace("}\nMOTION", "} MOTION"), "expected the frames after MOTION", "line 15"),
}  # fmt: skip


@pytest.mark.parametrize(("text", "message", "where"), BAD.values(), ids=BAD.keys())
def test_malformed_file_gives_one_line_error_with_place(tmp_path, text, message, where):
    path = _write(tmp_path, text, "bad.bvh")
    with pytest.raises(FormatError) as err:
        read_bvh(path, unit=1.0)
    line = str(err.value)
    assert "\n" not in line
    assert line.startswith(f"{path}: {where}")
    assert message in line


def test_missing_file_is_a_format_error(tmp_path):
    with pytest.raises(FormatError, match="cannot read the file"):
        read_bvh(tmp_path / "absent.bvh", unit=1.0)


# --- property tests -----------------------------------------------------------------------------------------

SAMPLE = BVH / "pybvh_bvh_test2.bvh"


def _small_real_file() -> str:
    """The hierarchy of a real file and its first 3 frames."""
    lines = SAMPLE.read_bytes().decode().splitlines()
    m = lines.index("MOTION")
    return "\n".join(lines[:m] + ["MOTION", "Frames: 3", "Frame Time: 0.008333"] + lines[m + 3 : m + 6]) + "\n"


REAL = _small_real_file()
TOKENS = re.findall(r"\S+|\s+", REAL)


def _read_or_library_error(path: Path) -> None:
    try:
        read_bvh(path, unit=0.01)
    except LoligoError as exc:
        assert "\n" not in str(exc)
        assert str(exc).startswith(str(path))


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("bvh") / "edit.bvh"


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_character_edits_give_only_library_errors(scratch, data):
    text = REAL
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        op = data.draw(st.sampled_from(["delete", "insert", "replace"]))
        ch = data.draw(st.sampled_from(list("{} \t\r\n0.-eE+xnaif") + ["JOINT", "End Site", "MOTION"]))
        text = text[:i] + ("" if op == "delete" else ch) + text[i + (op != "insert") :]
    scratch.write_bytes(text.encode())
    _read_or_library_error(scratch)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_token_edits_give_only_library_errors(scratch, data):
    toks = list(TOKENS)
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(toks) - 1))
        op = data.draw(st.sampled_from(["delete", "duplicate", "swap", "replace"]))
        j = data.draw(st.integers(0, len(toks) - 1))
        if op == "delete":
            del toks[i]
        elif op == "duplicate":
            toks.insert(i, toks[j])
        elif op == "swap":
            toks[i], toks[j] = toks[j], toks[i]
        else:
            toks[i] = data.draw(
                st.sampled_from(["ROOT", "JOINT", "End", "Site", "{", "}", "CHANNELS", "7", "-1", "nan"])
            )
    scratch.write_bytes("".join(toks).encode())
    _read_or_library_error(scratch)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, len(REAL.encode()) - 1), noise=st.binary(max_size=40))
def test_truncated_or_noisy_bytes_give_only_library_errors(scratch, cut, noise):
    scratch.write_bytes(REAL.encode()[:cut] + noise)
    _read_or_library_error(scratch)


@st.composite
def clips(draw) -> Clip:
    bones = draw(st.integers(1, 6))
    parents = [-1] + [draw(st.integers(-1, b - 1)) for b in range(1, bones)]
    samples = draw(st.integers(1, 5))
    floats = st.floats(-1e3, 1e3, allow_nan=False, width=64)
    shape = (samples, bones)
    rot = np.array(draw(st.lists(floats, min_size=samples * bones * 4, max_size=samples * bones * 4))).reshape(
        *shape, 4
    )
    rot[np.linalg.norm(rot, axis=-1) < 1e-3] = [0.0, 0.0, 0.0, 1.0]
    tr = np.array(draw(st.lists(floats, min_size=samples * bones * 3, max_size=samples * bones * 3))).reshape(*shape, 3)
    animated = draw(st.lists(st.booleans(), min_size=bones, max_size=bones))
    tr[:, ~np.array(animated)] = tr[:1, ~np.array(animated)]
    rate = draw(st.sampled_from([24.0, 30.0, 60.0, 120.0, 29.97]))
    skeleton = Skeleton([f"bone{b}" for b in range(bones)], parents)
    return Clip(skeleton, rate, quat_normalize(rot), tr * 0.01)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(clip=clips())
def test_round_trip_of_random_clips(scratch, clip):
    write_bvh(clip, scratch, unit=0.01)
    back = read_bvh(scratch, unit=0.01)
    order = [clip.skeleton.index(n) for n in back.skeleton.names]
    assert sorted(order) == list(range(clip.num_bones))
    assert back.sample_rate == pytest.approx(clip.sample_rate, rel=1e-12)
    # Lengths up to 10 m and up to 6 bones deep: rounding stays far below a micrometre.
    assert np.abs(_shell_points(back) - _shell_points(clip)[:, order]).max() < 1e-9
