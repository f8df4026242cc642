"""The two-way archive: round trips, the exact byte layout, and hostile input that must give ArchiveError."""

from __future__ import annotations

import gc
import math
import struct
import tracemalloc
import weakref
import zlib
from dataclasses import dataclass

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
import sjson
from conftest import DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.errors import FormatError
from loligo.serialize import MAX_DEPTH, Archive, ArchiveError, dumps, load, loads, save

MAGIC = b"LTEST"
VERSION = 2  # version 2 added Everything.extra

# -- test types -----------------------------------------------------------------------------------------------


@dataclass(eq=False)
class Leaf:
    label: str
    weight: float

    def serialize(self, ar: Archive) -> None:
        self.label = ar.str(self.label)
        self.weight = ar.f32(self.weight)


@dataclass(eq=False)
class Everything:
    """Every primitive, arrays, a nested object, lists, and a field that only version 2 has."""

    u8: int
    u16: int
    u32: int
    u64: int
    i8: int
    i16: int
    i32: int
    i64: int
    f32: float
    f64: float
    flag: bool
    text: str
    blob: bytes
    arrays: list[np.ndarray]
    leaf: Leaf
    leaves: list[Leaf]
    names: list[str]
    extra: int

    def serialize(self, ar: Archive) -> None:
        self.u8 = ar.u8(self.u8)
        self.u16 = ar.u16(self.u16)
        self.u32 = ar.u32(self.u32)
        self.u64 = ar.u64(self.u64)
        self.i8 = ar.i8(self.i8)
        self.i16 = ar.i16(self.i16)
        self.i32 = ar.i32(self.i32)
        self.i64 = ar.i64(self.i64)
        self.f32 = ar.f32(self.f32)
        self.f64 = ar.f64(self.f64)
        self.flag = ar.bool(self.flag)
        self.text = ar.str(self.text)
        self.blob = ar.bytes(self.blob)
        self.arrays = ar.list(self.arrays, Archive.array)
        self.leaf = ar.obj(self.leaf, Leaf)
        self.leaves = ar.list(self.leaves, Leaf)
        self.names = ar.list(self.names, Archive.str)
        if ar.version >= 2:
            self.extra = ar.u16(self.extra)
        else:
            self.extra = 0


@dataclass(eq=False)
class Node:
    """A recursive type: corrupted input could nest it without end."""

    value: int
    children: list[Node]

    def serialize(self, ar: Archive) -> None:
        self.value = ar.u8(self.value)
        self.children = ar.list(self.children, Node)


@dataclass(eq=False)
class Golden:
    bone: int
    name: str
    times: np.ndarray
    looping: bool

    def serialize(self, ar: Archive) -> None:
        self.bone = ar.u16(self.bone)
        self.name = ar.str(self.name)
        self.times = ar.array(self.times, dtype=np.float32, ndim=1)
        self.looping = ar.bool(self.looping)


@dataclass(eq=False)
class ClipRecord:
    """A realistic resource: a skeleton and its sampled tracks."""

    names: list[str]
    parents: np.ndarray
    sample_rate: float
    rotations: np.ndarray
    translations: np.ndarray
    scales: np.ndarray

    def serialize(self, ar: Archive) -> None:
        self.names = ar.list(self.names, Archive.str)
        self.parents = ar.array(self.parents, dtype=np.int16, ndim=1)
        self.sample_rate = ar.f64(self.sample_rate)
        self.rotations = ar.array(self.rotations, dtype=np.float32, ndim=3)
        self.translations = ar.array(self.translations, dtype=np.float64, ndim=3)
        self.scales = ar.array(self.scales, dtype=np.float64, ndim=3)
        if ar.reading and len(self.parents) != len(self.names):
            raise ar.error(f"{len(self.parents)} parents for {len(self.names)} bones")


# -- helpers ----------------------------------------------------------------------------------------------------


def reseal(file: bytes, payload: bytes | None = None) -> bytes:
    """``file`` with its payload replaced by ``payload`` (default: its own) under a header that fits it
    (length and checksum recomputed), so that the reader's structural checks are what gets tested."""
    payload = file[24:] if payload is None else payload
    checked = file[12:16] + struct.pack("<Q", len(payload)) + payload
    return file[:8] + struct.pack("<I", zlib.crc32(checked)) + checked


def f64_from_bits(bits: int) -> float:
    return struct.unpack("<d", struct.pack("<Q", bits))[0]


def sample_everything() -> Everything:
    """A fixed example with edge values."""
    return Everything(
        u8=255,
        u16=65535,
        u32=2**32 - 1,
        u64=2**64 - 1,
        i8=-128,
        i16=-(2**15),
        i32=-(2**31),
        i64=-(2**63),
        f32=0.1,
        f64=f64_from_bits(0x7FF8_0000_DEAD_BEEF),  # a NaN with a payload
        flag=True,
        text="squid \u00e9\u6f22\U0001f991",
        blob=bytes(range(7)),
        arrays=[
            np.arange(12, dtype=np.float32).reshape(3, 4),
            np.array(3.5),
            np.zeros((0, 3), dtype=np.int16),
            np.array([True, False, True]),
            np.arange(5, dtype=">u4"),
            np.arange(6, dtype=np.float16)[::2],
            np.arange(24, dtype=np.int64).reshape(2, 3, 4).transpose(2, 0, 1),
        ],
        leaf=Leaf("root", 1.5),
        leaves=[Leaf("", -0.0), Leaf("b", float("inf"))],
        names=["hip", "", "\u00e9"],
        extra=7,
    )


def assert_same_array(got: np.ndarray, want: np.ndarray) -> None:
    assert got.dtype == want.dtype.newbyteorder("<")
    assert got.shape == want.shape
    assert got.tobytes() == want.astype(got.dtype).tobytes()  # bit for bit, NaN payloads included


def assert_same(got: Everything, want: Everything, version: int = VERSION) -> None:
    for name in ("u8", "u16", "u32", "u64", "i8", "i16", "i32", "i64", "flag", "text", "blob", "names"):
        assert getattr(got, name) == getattr(want, name), name
    assert type(got.flag) is bool
    assert struct.pack("<f", got.f32) == struct.pack("<f", want.f32)
    assert struct.pack("<d", got.f64) == struct.pack("<d", want.f64)
    assert len(got.arrays) == len(want.arrays)
    for g, w in zip(got.arrays, want.arrays, strict=True):
        assert_same_array(g, w)
    for g, w in zip([got.leaf, *got.leaves], [want.leaf, *want.leaves], strict=True):
        assert isinstance(g, Leaf)
        assert g.label == w.label
        assert struct.pack("<f", g.weight) == struct.pack("<f", w.weight)
    assert got.extra == (want.extra if version >= 2 else 0)


def load_everything(data: bytes) -> Everything:
    return loads(data, Everything, MAGIC, VERSION)


def load_or_reject(data: bytes) -> Everything | None:
    """The object, or None when the archive rejects the bytes; any other exception fails the test."""
    try:
        return load_everything(data)
    except ArchiveError as exc:
        assert "\n" not in str(exc) and "offset " in str(exc)
        return None


# -- strategies -------------------------------------------------------------------------------------------------

ARRAY_DTYPES = [
    np.dtype(c) for c in ("?", "u1", "<u2", ">u2", "<u4", "<u8", "i1", "<i2", "<i4", ">i8", "<f2", "<f4", ">f4", "<f8")
]

arrays = st.sampled_from(ARRAY_DTYPES).flatmap(
    lambda dt: hnp.arrays(dt, hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=4))
)


def f32s() -> st.SearchStrategy[float]:
    return st.floats(width=32, allow_nan=True)


leaves = st.builds(Leaf, label=st.text(max_size=8), weight=f32s())
everything = st.builds(
    Everything,
    u8=st.integers(0, 2**8 - 1),
    u16=st.integers(0, 2**16 - 1),
    u32=st.integers(0, 2**32 - 1),
    u64=st.integers(0, 2**64 - 1),
    i8=st.integers(-(2**7), 2**7 - 1),
    i16=st.integers(-(2**15), 2**15 - 1),
    i32=st.integers(-(2**31), 2**31 - 1),
    i64=st.integers(-(2**63), 2**63 - 1),
    f32=f32s(),
    f64=st.integers(0, 2**64 - 1).map(f64_from_bits),  # every bit pattern, NaNs with payloads included
    flag=st.booleans(),
    text=st.text(),
    blob=st.binary(max_size=40),
    arrays=st.lists(arrays, max_size=4),
    leaf=leaves,
    leaves=st.lists(leaves, max_size=3),
    names=st.lists(st.text(max_size=6), max_size=4),
    extra=st.integers(0, 2**16 - 1),
)

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# -- round trips ------------------------------------------------------------------------------------------------


@FUZZ
@given(everything, st.sampled_from([1, 2]))
def test_round_trip_keeps_every_value_bit_for_bit(obj: Everything, version: int) -> None:
    data = dumps(obj, MAGIC, version)
    got = loads(data, Everything, MAGIC, VERSION)
    assert_same(got, obj, version)
    assert dumps(got, MAGIC, version) == data  # one canonical encoding


def test_fixed_example_round_trips_with_edge_values() -> None:
    obj = sample_everything()
    got = load_everything(dumps(obj, MAGIC, VERSION))
    assert_same(got, obj)
    assert got.u64 == 2**64 - 1 and got.i64 == -(2**63)
    assert got.f32 == float(np.float32(0.1))  # rounded to float32 once, then exact


def test_old_version_is_read_with_its_own_fields() -> None:
    data = dumps(sample_everything(), MAGIC, 1)
    assert load_everything(data).extra == 0
    assert len(dumps(sample_everything(), MAGIC, 2)) == len(data) + 2  # the u16 version 2 added


def test_newer_version_names_both_versions() -> None:
    data = dumps(sample_everything(), MAGIC, 3)
    with pytest.raises(ArchiveError, match=r"offset 12: format version 3 is newer .*up to 2"):
        load_everything(data)


def test_golden_bytes_pin_the_format() -> None:
    obj = Golden(bone=3, name="hip", times=np.array([0.0, 0.5], dtype=np.float32), looping=True)
    golden = bytes.fromhex(
        "4c414e494d000000"  # magic "LANIM", zero-padded to 8 bytes
        "9962a07c"  # crc32 of bytes 12..end
        "01000000"  # format version 1
        "2100000000000000"  # payload length 33
        "0300"  # u16 bone
        "0300000000000000686970"  # str: u64 length 3, "hip"
        "0b01" "0200000000000000"  # array: dtype code 11 (f32), ndim 1, shape (2,)
        "00"  # zero padding to a 4-byte boundary (file offset 48)
        "000000000000003f"  # data 0.0, 0.5
        "01"  # bool
    )  # fmt: skip
    assert dumps(obj, b"LANIM", 1) == golden
    got = loads(golden, Golden, b"LANIM", 1)
    assert (got.bone, got.name, got.times.tolist(), got.looping) == (3, "hip", [0.0, 0.5], True)


def test_nested_objects_and_lists_of_any_depth_below_the_limit() -> None:
    tree = Node(1, [])
    tip = tree
    for i in range(MAX_DEPTH // 2 - 1):  # each level is one list and one object
        tip.children = [Node(i, []), Node(200, [])]
        tip = tip.children[0]
    got = loads(dumps(tree, MAGIC, 1), Node, MAGIC, 1)
    depth = 0
    while got.children:
        assert got.children[1].value == 200
        got, depth = got.children[0], depth + 1
    assert depth == MAX_DEPTH // 2 - 1
    tip.children = [Node(0, [])]  # one level more is over the limit
    with pytest.raises(ArchiveError, match="nested deeper"):
        dumps(tree, MAGIC, 1)


@dataclass(eq=False)
class MaybeLeaf:
    leaf: Leaf | None

    def serialize(self, ar: Archive) -> None:
        if ar.bool(self.leaf is not None):
            self.leaf = ar.obj(self.leaf, Leaf)
        else:
            self.leaf = None


def test_optional_field_pattern_round_trips_both_cases() -> None:
    assert loads(dumps(MaybeLeaf(None), MAGIC, 1), MaybeLeaf, MAGIC, 1).leaf is None
    got = loads(dumps(MaybeLeaf(Leaf("x", 2.0)), MAGIC, 1), MaybeLeaf, MAGIC, 1).leaf
    assert isinstance(got, Leaf) and (got.label, got.weight) == ("x", 2.0)


# -- zero-copy reads --------------------------------------------------------------------------------------------


def test_arrays_are_read_only_views_of_the_input() -> None:
    obj = sample_everything()
    data = dumps(obj, MAGIC, VERSION)
    got = load_everything(data)
    whole = np.frombuffer(data, dtype=np.uint8)
    for arr in got.arrays:
        if arr.size:
            assert np.shares_memory(arr, whole)
            assert arr.flags.aligned and not arr.flags.writeable
    with pytest.raises(ValueError):
        got.arrays[0][0, 0] = 1.0
    # from a writable buffer too: the view must not let the caller's bytes be changed through it
    assert not load_everything(bytearray(data)).arrays[0].flags.writeable


def test_copy_arrays_gives_writable_arrays_of_their_own() -> None:
    data = dumps(sample_everything(), MAGIC, VERSION)
    got = loads(data, Everything, MAGIC, VERSION, copy_arrays=True)
    for arr in got.arrays:
        assert arr.flags.writeable and arr.flags.owndata
    assert_same(got, sample_everything())


def test_copied_arrays_let_the_input_be_freed_at_once() -> None:
    class Buffer(bytearray):  # a bytearray that can be weakly referenced
        pass

    data = Buffer(dumps(sample_everything(), MAGIC, VERSION))
    alive = weakref.ref(data)
    gc.disable()  # freed by reference counting alone: the archive holds no cycle that keeps the input
    try:
        got = loads(data, Everything, MAGIC, VERSION, copy_arrays=True)
        del data
        assert alive() is None
    finally:
        gc.enable()
    assert_same(got, sample_everything())


def test_misaligned_input_is_copied_to_aligned_arrays() -> None:
    data = dumps(sample_everything(), MAGIC, VERSION)
    shifted = memoryview(b"\0" + data)[1:]
    got = load_everything(shifted)
    assert all(arr.flags.aligned for arr in got.arrays)
    assert_same(got, sample_everything())


def acl_record(name: str) -> ClipRecord:
    """The sampled tracks of an ACL clip file (centimetres to metres), as a ClipRecord."""
    doc = sjson.loads((DATA / "acl" / name).read_text())
    bones = doc["bones"]
    names = [b["name"] for b in bones]
    parents = np.array([names.index(b["parent"]) if b["parent"] else -1 for b in bones], dtype=np.int16)
    samples = doc["clip"]["num_samples"]
    rot = np.tile([0.0, 0.0, 0.0, 1.0], (samples, len(bones), 1))
    tr = np.zeros((samples, len(bones), 3))
    sc = np.ones((samples, len(bones), 3))
    for track in doc["tracks"]:
        i = names.index(track["name"])
        for key, out, scale in (("rotations", rot, 1.0), ("translations", tr, 0.01), ("scales", sc, 1.0)):
            if key in track:
                out[:, i] = np.array(track[key]) * scale
    return ClipRecord(names, parents, float(doc["clip"]["sample_rate"]), rot.astype(np.float32), tr, sc)


@pytest.mark.parametrize("name", ["81_16.acl.sjson", "09_02_with_scale.acl.sjson"])
def test_real_clip_round_trips_through_a_file(name: str, tmp_path) -> None:
    rec = acl_record(name)
    path = tmp_path / "clip.lanim"
    save(rec, path, b"LANIM", 1)
    got = load(path, ClipRecord, b"LANIM", 1)
    assert got.names == rec.names and got.sample_rate == rec.sample_rate
    for field in ("parents", "rotations", "translations", "scales"):
        assert_same_array(getattr(got, field), getattr(rec, field))
    array_bytes = sum(getattr(rec, f).nbytes for f in ("parents", "rotations", "translations", "scales"))
    names_bytes = sum(8 + len(n.encode()) for n in rec.names) + 8
    # a header, the names, four array heads (at most 2 + 3 * 8 + 7 padding bytes each), the rate, the data
    assert path.stat().st_size <= 24 + names_bytes + 4 * 33 + 8 + array_bytes
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind


# -- hostile input: every truncation, bit flips, random bytes ---------------------------------------------------


def test_every_truncation_fails_cleanly() -> None:
    data = dumps(sample_everything(), MAGIC, VERSION)
    for cut in range(len(data)):
        with pytest.raises(ArchiveError):
            load_everything(data[:cut])
        if cut >= 24:
            # the same truncation with a header that fits it: the structure itself must be found short
            with pytest.raises(ArchiveError):
                load_everything(reseal(data, data[24:cut]))


def test_every_bit_flip_is_caught() -> None:
    data = dumps(sample_everything(), MAGIC, VERSION)
    structural = 0
    for bit in range(8 * len(data)):
        flipped = bytearray(data)
        flipped[bit // 8] ^= 1 << (bit % 8)
        assert load_or_reject(bytes(flipped)) is None, f"bit {bit} not caught"  # the checksum (or header) sees it
        if bit >= 8 * 24:
            # with the checksum recomputed, the flip either breaks the structure or is a valid other value
            structural += load_or_reject(reseal(bytes(flipped))) is None
    assert structural > 0


@FUZZ
@given(everything, st.data())
def test_random_edits_of_valid_files_fail_cleanly(obj: Everything, data: st.DataObject) -> None:
    file = dumps(obj, MAGIC, VERSION)
    payload = bytearray(file[24:])
    for _ in range(data.draw(st.integers(1, 4))):
        op = data.draw(st.sampled_from(["set", "insert", "delete"]))
        at = data.draw(st.integers(0, len(payload)))
        if op == "set" and at < len(payload):
            payload[at] = data.draw(st.integers(0, 255))
        elif op == "insert":
            payload[at:at] = data.draw(st.binary(min_size=1, max_size=9))
        else:
            del payload[at : at + data.draw(st.integers(1, 9))]
    assert load_or_reject(bytes(file[:24]) + bytes(payload)) is None or bytes(payload) == file[24:]
    load_or_reject(reseal(file, bytes(payload)))


@FUZZ
@given(st.binary(max_size=300))
def test_random_bytes_fail_cleanly(junk: bytes) -> None:
    assert load_or_reject(junk) is None
    assert load_or_reject(MAGIC.ljust(8, b"\0") + junk) is None
    header = dumps(sample_everything(), MAGIC, VERSION)[:24]
    load_or_reject(reseal(header, junk))


def payload_of(*parts: bytes) -> bytes:
    """A sealed Node file whose payload is ``parts``."""
    return reseal(dumps(Node(0, []), MAGIC, 1), b"".join(parts))


def load_node(data: bytes) -> Node:
    return loads(data, Node, MAGIC, 1)


def test_huge_counts_are_rejected_before_allocating() -> None:
    tracemalloc.start()
    try:
        with pytest.raises(ArchiveError, match=r"offset 25: reading list of Node count: 9223372036854775807 exceeds"):
            load_node(payload_of(b"\x01", struct.pack("<Q", 2**63 - 1)))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20


@pytest.mark.parametrize(
    ("shape", "message"),
    [
        ((2**40, 2**40), r"offset 26: reading f64 array: shape \(1099511627776, 1099511627776\) is too big"),
        ((0, 2**62), r"too big"),
        ((1000, 1000), r"offset 48: reading f64 array data \(need 8000000 bytes, 8 left\)"),
    ],
)
def test_huge_array_shapes_are_rejected_before_allocating(shape: tuple[int, ...], message: str) -> None:
    file = reseal(
        dumps(Golden(0, "", np.zeros(1, np.float32), False), MAGIC, 1),
        struct.pack("<BB", 12, len(shape)) + struct.pack(f"<{len(shape)}Q", *shape) + bytes(6 + 8),
    )

    class Holder:
        a = None

        def serialize(self, ar: Archive) -> None:
            self.a = ar.array(self.a)

    with pytest.raises(ArchiveError, match=message):
        loads(file, Holder, MAGIC, 1)


def test_deep_nesting_is_bounded() -> None:
    deep = payload_of(*[b"\x00" + struct.pack("<Q", 1)] * 1000)
    with pytest.raises(ArchiveError, match=f"nested deeper than {MAX_DEPTH} levels"):
        load_node(deep)
    chain = Node(0, [])
    for _ in range(MAX_DEPTH):
        chain = Node(0, [chain])
    with pytest.raises(ArchiveError, match="writing Node: nested deeper"):
        dumps(chain, MAGIC, 1)
    loop = Node(0, [])
    loop.children.append(loop)
    with pytest.raises(ArchiveError, match="nested deeper"):
        dumps(loop, MAGIC, 1)


STR_FILE = dumps(Leaf("ab", 0.0), MAGIC, 1)


@pytest.mark.parametrize(
    ("payload", "message"),
    [
        (struct.pack("<Q", 2) + b"\xff\xfe" + bytes(4), r"offset 32: reading str: not valid UTF-8"),
        (struct.pack("<Q", 3) + b"a\xed\xa0\x80" + bytes(3), r"offset 33: reading str: not valid UTF-8"),  # surrogate
        (struct.pack("<Q", 99) + b"ab" + bytes(4), r"offset 24: reading str length: 99 exceeds the 6 bytes left"),
        (struct.pack("<Q", 2) + b"ab" + bytes(5), r"offset 38: 1 bytes of payload left unread"),
    ],
)
def test_bad_strings_and_leftovers(payload: bytes, message: str) -> None:
    with pytest.raises(ArchiveError, match=message):
        loads(reseal(STR_FILE, payload), Leaf, MAGIC, 1)


def test_bool_must_be_zero_or_one() -> None:
    file = dumps(Golden(1, "", np.zeros(0, np.float32), True), MAGIC, 1)
    assert file[-1] == 1
    with pytest.raises(ArchiveError, match=r"offset \d+: reading bool: byte 2 is neither 0 nor 1"):
        loads(reseal(file, file[24:-1] + b"\x02"), Golden, MAGIC, 1)


def array_file(code: int, shape: tuple[int, ...], pad: bytes, data: bytes) -> bytes:
    return reseal(STR_FILE, struct.pack("<BB", code, len(shape)) + struct.pack(f"<{len(shape)}Q", *shape) + pad + data)


class AnyArray:
    a = None

    def serialize(self, ar: Archive) -> None:
        self.a = ar.array(self.a)


@pytest.mark.parametrize(
    ("file", "message"),
    [
        (array_file(0, (1,), b"", b"\x00"), r"offset 24: reading array: unknown dtype code 0"),
        (array_file(13, (1,), b"", b"\x00"), r"unknown dtype code 13"),
        (reseal(STR_FILE, b"\x02\x21" + bytes(33 * 8)), r"offset 25: reading u8 array: 33 dimensions \(at most 32\)"),
        (array_file(1, (2,), b"", b"\x01\x02"), r"offset 34: reading bool array data: bytes other than 0 and 1"),
        (array_file(11, (1,), b"\x00\x01", bytes(4)), r"offset 34: reading f32 array padding: expected zero bytes"),
        (array_file(11, (1,), b"\x00", b""), r"reading f32 array padding \(need 2 bytes, 1 left\)"),
        (array_file(3, (1,), b"", b"\x00"), r"offset 34: reading u16 array data \(need 2 bytes, 1 left\)"),
        (reseal(STR_FILE, b"\x03\x02" + bytes(8)), r"offset 26: reading u16 array shape \(need 16 bytes, 8 left\)"),
    ],
)
def test_bad_arrays_are_rejected(file: bytes, message: str) -> None:
    with pytest.raises(ArchiveError, match=message):
        loads(file, AnyArray, MAGIC, 1)


def test_expected_dtype_and_ndim_are_enforced_both_ways() -> None:
    good = Golden(0, "", np.zeros(3, np.float32), False)
    file = dumps(good, MAGIC, 1)
    as_f64 = file.replace(bytes([11, 1]) + struct.pack("<Q", 3), bytes([12, 1]) + struct.pack("<Q", 3))
    with pytest.raises(ArchiveError, match="reading array: expected f32 array, found f64"):
        loads(reseal(as_f64), Golden, MAGIC, 1)
    with pytest.raises(ArchiveError, match="writing array: expected f32 array, got f64"):
        dumps(Golden(0, "", np.zeros(3), False), MAGIC, 1)
    with pytest.raises(ArchiveError, match="writing array: expected 1 dimensions, got 2"):
        dumps(Golden(0, "", np.zeros((3, 1), np.float32), False), MAGIC, 1)


def test_header_defects_name_the_place() -> None:
    data = dumps(sample_everything(), MAGIC, VERSION)
    with pytest.raises(ArchiveError, match=r"^<bytes>: offset 0: reading header \(need 24 bytes, 5 left\)$"):
        load_everything(data[:5])
    with pytest.raises(ArchiveError, match=r"offset 0: not a .lanim file: it starts with bytes 4c 54 45 53"):
        loads(data, Everything, b"LANIM", VERSION)
    with pytest.raises(
        ArchiveError, match=r"offset 16: file truncated: the header says \d+ payload bytes, \d+ present"
    ):
        load_everything(data[:-1])
    with pytest.raises(ArchiveError, match=rf"offset {len(data)}: 3 bytes of trailing data after the"):
        load_everything(data + b"xyz")
    with pytest.raises(ArchiveError, match=r"offset 8: checksum mismatch"):
        load_everything(data[:-1] + bytes([data[-1] ^ 0x10]))


def test_archive_error_is_a_one_line_format_error_naming_the_file(tmp_path) -> None:
    path = tmp_path / "bad.lanim"
    path.write_bytes(dumps(sample_everything(), MAGIC, VERSION)[:-4])
    with pytest.raises(FormatError) as info:
        load(path, Everything, MAGIC, VERSION)
    assert isinstance(info.value, ArchiveError) and info.value.offset == 16
    assert str(info.value).startswith(f"{path}: offset 16: ") and "\n" not in str(info.value)
    with pytest.raises(ArchiveError, match="missing.lanim: offset 0: cannot read the file"):
        load(tmp_path / "missing.lanim", Everything, MAGIC, VERSION)


# -- writing: values that do not fit, and no half-written files ---------------------------------------------


@pytest.mark.parametrize(
    ("method", "value"),
    [
        ("u8", 256),
        ("u16", -1),
        ("u32", 2**32),
        ("u64", -1),
        ("i8", 128),
        ("i64", 2**63),
        ("u32", 1.5),
        ("u32", None),
        ("f32", 1e300),
        ("f64", "1"),
        ("bool", 2),
        ("bool", None),
        ("str", "\udc80"),
        ("str", b"x"),
        ("bytes", "x"),
        ("array", [1, 2]),
        ("array", np.array(["a"])),
        ("array", np.array([1j])),
        ("array", np.array([None], dtype=object)),
        ("array", np.zeros((1,) * 33)),
    ],
)
def test_values_that_do_not_fit_are_write_errors(method: str, value: object) -> None:
    ar = Archive.writer(MAGIC, 1)
    ar.u8(1)
    with pytest.raises(ArchiveError, match=rf"^offset 25: writing {method}"):
        getattr(ar, method)(value)


def test_f32_rounds_once_and_float16_arrays_keep_their_bits() -> None:
    ar = Archive.writer(MAGIC, 1)
    assert ar.f32(0.1) == 0.1  # write returns the value given
    ar.array(np.array([65504.0, -0.0, np.inf], dtype=np.float16))
    back = Archive.reader(ar.getvalue(), MAGIC, 1)
    assert back.f32() == float(np.float32(0.1))
    assert back.array(dtype=np.float16).tolist() == [65504.0, -0.0, np.inf]
    back.finish()


def test_failed_save_leaves_the_old_file_untouched(tmp_path) -> None:
    path = tmp_path / "clip.lanim"
    save(Leaf("old", 1.0), path, MAGIC, 1)
    before = path.read_bytes()
    with pytest.raises(ArchiveError, match=rf"^{path}: offset \d+: writing f32"):
        save(Leaf("new", 1e300), path, MAGIC, 1)
    assert path.read_bytes() == before
    assert list(tmp_path.iterdir()) == [path]


def test_list_elements_must_take_bytes() -> None:
    class Empty:
        def serialize(self, ar: Archive) -> None:
            pass

    class Holder:
        def __init__(self) -> None:
            self.items = [Empty()]

        def serialize(self, ar: Archive) -> None:
            self.items = ar.list(self.items, Empty)

    with pytest.raises(ArchiveError, match="list of Empty: element 0 takes no bytes"):
        dumps(Holder(), MAGIC, 1)


def test_bad_magic_or_version_is_a_programming_error() -> None:
    for magic in (b"abc", b"123456789", "LANM"):
        with pytest.raises(ValueError):
            Archive.writer(magic, 1)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        Archive.writer(MAGIC, 2**32)


def test_big_arrays_are_written_by_reference_and_read_as_views(tmp_path) -> None:
    big = np.arange(1 << 20, dtype=np.float64).reshape(1024, 1024)
    ar = Archive.writer(MAGIC, 1)
    ar.array(big)
    pieces = ar.chunks()
    # the array is referenced, not copied into the small-value buffer
    assert any(isinstance(p, np.ndarray) and np.shares_memory(p, big) for p in pieces)
    data = b"".join(pieces)
    got = Archive.reader(data, MAGIC, 1).array(dtype=np.float64, ndim=2)
    assert np.shares_memory(got, np.frombuffer(data, np.uint8)) and math.prod(got.shape) == big.size
    # and through a file, written chunk by chunk
    rec = ClipRecord(
        ["a"], np.array([-1], np.int16), 30.0, np.ones((9000, 1, 4), np.float32), big[:, None, :3], big[:, None, 3:6]
    )
    save(rec, tmp_path / "big.lanim", b"LANIM", 1)
    assert (tmp_path / "big.lanim").read_bytes() == dumps(rec, b"LANIM", 1)
    got_rec = load(tmp_path / "big.lanim", ClipRecord, b"LANIM", 1)
    assert_same_array(got_rec.translations, rec.translations)


def test_a_type_can_reject_inconsistent_fields_with_the_offset() -> None:
    rec = acl_record("81_16.acl.sjson")
    rec.parents = rec.parents[:-1]
    data = dumps(rec, b"LANIM", 1)
    with pytest.raises(
        ArchiveError, match=rf"^clip.lanim: offset {len(data)}: {len(rec.parents)} parents for 44 bones$"
    ):
        loads(data, ClipRecord, b"LANIM", 1, source="clip.lanim")
