"""The .npz exchange format: exact round trips, the documented layout as ML code sees it, and malformed archives."""

from __future__ import annotations

import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.anim import Clip, Skeleton
from loligo.errors import FormatError, LoligoError
from loligo.io import load_clip, save_clip
from loligo.io.gltf import read_gltf
from loligo.io.npz import LAYOUT, read_npz, write_npz

FOX = read_gltf(DATA / "gltf" / "Fox.glb")
CESIUM = read_gltf(DATA / "gltf" / "cesium_man.gltf")[0]


def assert_identical(a: Clip, b: Clip) -> None:
    """Bit-for-bit equality of everything a clip holds."""
    assert a.name == b.name and a.sample_rate == b.sample_rate
    assert a.skeleton.names == b.skeleton.names
    np.testing.assert_array_equal(a.skeleton.parents, b.skeleton.parents)
    for x, y in (
        (a.skeleton.bind_rotations, b.skeleton.bind_rotations),
        (a.skeleton.bind_translations, b.skeleton.bind_translations),
        (a.skeleton.bind_scales, b.skeleton.bind_scales),
        (a.rotations, b.rotations),
        (a.translations, b.translations),
        (a.scales, b.scales),
    ):
        assert x.shape == y.shape and x.tobytes() == y.tobytes()


@pytest.mark.parametrize("clip", [*FOX, CESIUM], ids=lambda c: c.name)
def test_real_clips_round_trip_exactly(tmp_path: Path, clip: Clip) -> None:
    path = tmp_path / "clip.npz"
    write_npz(clip, path)
    assert_identical(read_npz(path), clip)
    assert [p.name for p in tmp_path.iterdir()] == ["clip.npz"]  # no temporary file left behind


def test_layout_as_numpy_sees_it(tmp_path: Path) -> None:
    clip = FOX[1]
    save_clip(clip, tmp_path / "walk.npz")
    with np.load(tmp_path / "walk.npz", allow_pickle=False) as z:
        assert set(z.files) == set(LAYOUT)
        assert int(z["loligo_npz_version"]) == 1
        assert str(z["name"]) == "Walk" and float(z["sample_rate"]) == clip.sample_rate
        assert z["names"].tolist() == clip.skeleton.names
        assert z["parents"].dtype == np.int32 and z["parents"].tolist() == clip.skeleton.parents.tolist()
        s, b = clip.num_samples, clip.num_bones
        assert z["rotations"].shape == (s, b, 4) and z["translations"].shape == (s, b, 3)
        assert z["scales"].shape == (s, b, 3) and z["bind_rotations"].shape == (b, 4)
        np.testing.assert_array_equal(z["translations"], clip.translations)
    assert_identical(load_clip(tmp_path / "walk.npz"), clip)


def write_arrays(path: Path, **changes) -> Path:
    """An archive with the arrays of Fox 'Walk', some replaced (or removed with None)."""
    clip = FOX[1]
    arrays = {
        "loligo_npz_version": np.array(1),
        "name": np.array(clip.name),
        "sample_rate": np.array(clip.sample_rate),
        "names": np.array(clip.skeleton.names),
        "parents": clip.skeleton.parents,
        "bind_rotations": clip.skeleton.bind_rotations,
        "bind_translations": clip.skeleton.bind_translations,
        "bind_scales": clip.skeleton.bind_scales,
        "rotations": clip.rotations,
        "translations": clip.translations,
        "scales": clip.scales,
    }
    arrays.update(changes)
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})
    return path


def test_float32_and_other_integer_dtypes_from_ml_code(tmp_path: Path) -> None:
    clip = FOX[1]
    path = write_arrays(
        tmp_path / "f32.npz",
        parents=clip.skeleton.parents.astype(np.int64),
        rotations=clip.rotations.astype(np.float32),
        translations=clip.translations.astype(np.float32),
        sample_rate=np.float32(30.0),
        extra_features=np.zeros(3),  # arrays outside the layout are ignored
    )
    read = read_npz(path)
    np.testing.assert_array_equal(read.rotations, clip.rotations.astype(np.float32))
    assert read.sample_rate == 30.0


def expect_error(path: Path, *fragments: str) -> None:
    with pytest.raises(FormatError) as info:
        read_npz(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    for fragment in fragments:
        assert fragment in message, message


@pytest.mark.parametrize("name", sorted(LAYOUT))
def test_each_missing_array_is_named(tmp_path: Path, name: str) -> None:
    expect_error(write_arrays(tmp_path / "x.npz", **{name: None}), f"array {name!r}", "missing")


def test_wrong_shapes_dtypes_and_values_are_named(tmp_path: Path) -> None:
    clip = FOX[1]
    s, b = clip.num_samples, clip.num_bones
    p = tmp_path / "x.npz"
    expect_error(write_arrays(p, rotations=clip.rotations[..., :3]), "'rotations'", f"expected ({s}, {b}, 4)")
    expect_error(write_arrays(p, parents=clip.skeleton.parents[:-1]), "'parents'", f"expected ({b},)")
    expect_error(write_arrays(p, scales=clip.scales[:-1]), "'scales'", f"expected ({s}, {b}, 3)")
    expect_error(write_arrays(p, rotations=clip.rotations.astype(np.int16)), "'rotations'", "floating-point")
    expect_error(write_arrays(p, names=np.array(clip.skeleton.names, dtype="S")), "'names'", "unicode")
    expect_error(write_arrays(p, sample_rate=np.array([30.0])), "'sample_rate'", "expected ()")
    expect_error(write_arrays(p, loligo_npz_version=np.array(2)), "layout version 2 is not supported")
    objects = np.array([{"evil": 1}] * b, dtype=object)
    expect_error(write_arrays(p, names=objects), "'names'", "dtype object")
    bad_parents = clip.skeleton.parents.copy()
    bad_parents[1] = 5
    expect_error(write_arrays(p, parents=bad_parents), "parent 5")
    nan = clip.translations.copy()
    nan[3, 2, 1] = np.nan
    expect_error(write_arrays(p, translations=nan), "sample 3", "not a finite number")


def test_not_an_archive(tmp_path: Path) -> None:
    text = tmp_path / "text.npz"
    text.write_text("hello")
    expect_error(text, "not a readable .npz")
    npy = tmp_path / "plain.npz"
    with open(npy, "wb") as f:
        np.save(f, np.zeros(3))
    expect_error(npy, "not a readable .npz")


def test_truncations_are_format_errors(tmp_path: Path) -> None:
    write_npz(FOX[1], tmp_path / "walk.npz")
    data = (tmp_path / "walk.npz").read_bytes()
    path = tmp_path / "cut.npz"
    for n in [0, 1, 4, 30, 100, 1000, len(data) // 2, len(data) - 22, len(data) - 1]:
        path.write_bytes(data[:n])
        expect_error(path)


def test_corrupt_member_data_fails_its_checksum(tmp_path: Path) -> None:
    path = tmp_path / "walk.npz"
    write_npz(FOX[1], path)
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("translations.npy")
    data = bytearray(path.read_bytes())
    at = info.header_offset + 30 + len(info.filename) + 200  # inside the member's data
    data[at] ^= 0xFF
    path.write_bytes(bytes(data))
    expect_error(path, "'translations'")


def test_names_numpy_cannot_store_are_refused_and_nothing_is_written(tmp_path: Path) -> None:
    path = tmp_path / "old.npz"
    write_npz(FOX[0], path)
    before = path.read_bytes()
    sk = Skeleton(["root", "tip\0"], [-1, 0])
    clip = Clip(sk, 30.0, np.tile([0.0, 0, 0, 1], (2, 2, 1)), np.zeros((2, 2, 3)))
    with pytest.raises(FormatError, match="NUL"):
        write_npz(clip, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["old.npz"]


FINITE = st.floats(allow_nan=False, allow_infinity=False, width=64)
NAME = st.text(max_size=8).filter(lambda s: not s.endswith("\0"))


@st.composite
def clips(draw) -> Clip:
    bones = draw(st.integers(1, 5))
    samples = draw(st.integers(1, 6))
    names = draw(st.lists(NAME, min_size=bones, max_size=bones, unique=True))
    parents = [draw(st.integers(-1, i - 1)) for i in range(bones)]

    def arr(*shape):
        n = int(np.prod(shape))
        return np.array(draw(st.lists(FINITE, min_size=n, max_size=n)), dtype=np.float64).reshape(shape)

    skeleton = Skeleton(names, parents, arr(bones, 4), arr(bones, 3), arr(bones, 3))
    rate = draw(st.floats(1e-3, 1e4))
    return Clip(skeleton, rate, arr(samples, bones, 4), arr(samples, bones, 3), arr(samples, bones, 3), draw(NAME))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(clip=clips())
def test_random_clips_round_trip_exactly(clip: Clip) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "c.npz"
        write_npz(clip, path)
        assert_identical(read_npz(path), clip)


def small_archive() -> bytes:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.npz"
        write_npz(FOX[1], path)
        return path.read_bytes()


SMALL_BYTES = small_archive()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    # Positions anywhere, in the first member's header, or in the central directory at the end.
    edits=st.lists(
        st.tuples(
            st.one_of(
                st.integers(0, len(SMALL_BYTES) - 1),
                st.integers(0, 200),
                st.integers(len(SMALL_BYTES) - 1200, len(SMALL_BYTES) - 1),
            ),
            st.integers(0, 255),
        ),
        min_size=1,
        max_size=4,
    ),
    cut=st.one_of(st.none(), st.integers(0, len(SMALL_BYTES))),
)
def test_random_byte_edits_give_only_format_errors(edits: list[tuple[int, int]], cut: int | None) -> None:
    data = bytearray(SMALL_BYTES)
    for at, byte in edits:
        data[at] = byte
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "e.npz"
        path.write_bytes(bytes(data[:cut]))
        try:
            read_npz(path)
        except LoligoError as exc:
            assert isinstance(exc, FormatError) and "\n" not in str(exc)
