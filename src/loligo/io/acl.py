"""ACL's ``.acl.sjson`` files: skeletal clips (format versions 1 to 5) and track lists.

A clip file holds ``version``, ``clip`` (``num_samples``, ``sample_rate``, optional ``name``,
``is_binary_exact`` ...), optional ``settings``, ``bones`` (``name``, ``parent``, ``vertex_distance``,
optional ``bind_rotation`` / ``bind_translation`` / ``bind_scale``) and ``tracks`` (per bone ``name`` and
optional ``rotations``, ``translations``, ``scales``, one row per sample). As in ACL, a missing sub-track
is the identity (rotation ``0 0 0 1``, translation ``0``, scale ``1``), not the bind pose, and rotations
are normalised when read. A track-list file holds ``track_list`` instead of ``clip`` and typed ``tracks``
with a ``data`` array (``float1f`` .. ``float4f``, ``vector4f``, ``qvvf``).

Numbers are decimal, or, when ``is_binary_exact`` is true, strings of hexadecimal IEEE bits (64-bit for
clip data, 32-bit for track lists, as ACL writes them); a decimal number is accepted in a binary-exact
file too, as ACL's own format reference mixes them.

Writing: version 5 (what ACL 2.x reads). Floats are written as Python's shortest round-trip decimal
(``repr``), which reads back to the same float64 here and in any correctly rounding parser, so files stay
readable; ``binary_exact=True`` writes 64-bit hex bits instead. Clip translations are divided by ``unit``
on the way out and multiplied on the way in, so a round trip through centimetres is exact to an ulp.

Every malformed file raises :class:`loligo.errors.FormatError` naming the file and a JSON pointer
(``/tracks/3/rotations/17``) or, for SJSON syntax, the line and column.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

import numpy as np

from loligo.anim.clip import Clip
from loligo.anim.limits import check_clip_size
from loligo.anim.scalar_tracks import TRACK_WIDTHS, ScalarTrack, ScalarTrackSet
from loligo.anim.skeleton import Skeleton
from loligo.errors import FormatError, LoligoError
from loligo.io.atomic import atomic_write
from loligo.io.json_limits import check_json_value
from loligo.sjson import load

SUPPORTED_VERSIONS = range(1, 6)
WRITTEN_VERSION = 5

_ROOT_KEYS = {"version", "settings", "bones", "tracks", "base_tracks", "clip", "track_list"}
_CLIP_KEYS = {
    "name", "num_samples", "sample_rate", "error_threshold", "is_binary_exact", "additive_format",
    "additive_base_name", "additive_base_num_samples", "additive_base_sample_rate",
}  # fmt: skip
_TRACK_LIST_KEYS = {"name", "num_samples", "sample_rate", "is_binary_exact"}
_BONE_KEYS = {"name", "parent", "vertex_distance", "bind_rotation", "bind_translation", "bind_scale"}
_CLIP_TRACK_KEYS = {"name", "rotations", "translations", "scales"}
_LIST_TRACK_FLOATS = {
    "precision", "constant_threshold", "shell_distance", "constant_rotation_threshold_angle",
    "constant_translation_threshold", "constant_scale_threshold",
}  # fmt: skip
_LIST_TRACK_INTS = {"output_index", "parent_index"}
_BIND_FIELDS = {"bind_rotation": 4, "bind_translation": 3, "bind_scale": 3}
_LIST_TRACK_KEYS = {"name", "type", "data"} | _LIST_TRACK_FLOATS | _LIST_TRACK_INTS | set(_BIND_FIELDS)
_NUMBER_TYPES = (int, float)  # bool is a subclass of int: compared by exact type
_HEX_RE = re.compile(r"[0-9A-Fa-f]{1,16}")
# What each kind of ACL file is called, and what can be done with it when a command wanted the other kind.
_KINDS = {
    "clip": ("clip", "loligo compress, convert and diff take it"),
    "track_list": ("track list", "loligo inspect shows its tracks; compress, convert and diff need a clip"),
}


class _Document:
    """Typed access to a parsed ACL document; every failure names the file and the JSON pointer."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.source = str(path)
        try:
            with open(path, "rb") as fp:
                self.root = load(fp)
        except OSError as exc:
            raise FormatError(f"cannot read the file: {exc.strerror}", source=self.source) from None
        check_json_value(self.root, self.source)
        self.hex_bits = 0  # 64 or 32 once the header says is_binary_exact

    def fail(self, pointer: str, msg: str) -> NoReturn:
        raise FormatError(msg, source=self.source, where=pointer or "/")

    def object(self, value: object, pointer: str, known: set[str]) -> dict:
        if not isinstance(value, dict):
            self.fail(pointer, f"expected an object, found {_kind(value)}")
        for key in value:
            if key not in known:
                self.fail(f"{pointer}/{key}", f"unknown field {key!r}: expected one of {', '.join(sorted(known))}")
        return value

    def require(self, obj: dict, key: str, pointer: str) -> object:
        if key not in obj:
            self.fail(pointer, f"missing field {key!r}")
        return obj[key]

    def array(self, value: object, pointer: str) -> list:
        if not isinstance(value, list):
            self.fail(pointer, f"expected an array, found {_kind(value)}")
        return value

    def string(self, value: object, pointer: str) -> str:
        if not isinstance(value, str):
            self.fail(pointer, f"expected a string, found {_kind(value)}")
        return value

    def boolean(self, value: object, pointer: str) -> bool:
        if not isinstance(value, bool):
            self.fail(pointer, f"expected true or false, found {_kind(value)}")
        return value

    def number(self, value: object, pointer: str) -> float:
        """A finite float: a JSON number, or hex bits when the file is binary exact."""
        if type(value) in _NUMBER_TYPES:
            try:
                x = float(value)
            except OverflowError:
                x = float("inf")
        elif isinstance(value, str) and self.hex_bits:
            if not self.is_hex(value):
                self.fail(pointer, f"expected {self.hex_bits}-bit hexadecimal float bits, found {value!r}")
            x = float(_hex_to_floats([value], self.hex_bits)[0])
        else:
            expected = "a number or hexadecimal float bits" if self.hex_bits else "a number"
            self.fail(pointer, f"expected {expected}, found {_kind(value)}")
        if not np.isfinite(x):
            self.fail(pointer, "expected a finite number (NaN and infinity are not allowed)")
        return x

    def is_hex(self, value: object) -> bool:
        return type(value) is str and len(value) <= self.hex_bits // 4 and _HEX_RE.fullmatch(value) is not None

    def plain_number(self, value: object, pointer: str) -> float:
        """A finite JSON number (header fields are never hex)."""
        if type(value) not in _NUMBER_TYPES:
            self.fail(pointer, f"expected a number, found {_kind(value)}")
        return self.number(value, pointer)

    def count(self, value: object, pointer: str) -> int:
        x = self.plain_number(value, pointer)
        if x < 0 or x != int(x):
            self.fail(pointer, f"expected a whole number >= 0, found {value!r}")
        return int(x)

    def positive(self, value: object, pointer: str) -> float:
        x = self.number(value, pointer)
        if x <= 0:
            self.fail(pointer, f"expected a positive number, found {value!r}")
        return x

    def vector(self, value: object, pointer: str, width: int) -> np.ndarray:
        row = self.array(value, pointer)
        if len(row) != width:
            self.fail(pointer, f"expected {width} numbers, found {len(row)}")
        return np.array([self.number(x, f"{pointer}/{i}") for i, x in enumerate(row)])

    def rows(self, value: object, pointer: str, width: int, count: int) -> np.ndarray:
        """``(count, width)`` floats from an array of ``count`` rows of ``width`` numbers."""
        rows = self.array(value, pointer)
        if len(rows) != count:
            self.fail(pointer, f"expected {count} samples (num_samples), found {len(rows)}")
        # Fast paths for whole arrays of decimal numbers or of hex bits; anything unusual falls through to the
        # value-by-value reading that names the place.
        if all(type(row) is list and len(row) == width for row in rows):
            flat = [x for row in rows for x in row]
            arr = None
            if all(type(x) in _NUMBER_TYPES for x in flat):
                with contextlib.suppress(OverflowError):  # an integer beyond float range: reported below
                    arr = np.array(flat, dtype=np.float64)
            elif self.hex_bits and all(self.is_hex(x) for x in flat):
                arr = _hex_to_floats(flat, self.hex_bits)
            if arr is not None and np.all(np.isfinite(arr)):
                return arr.reshape(count, width)
        out = np.empty((count, width))
        for i, row in enumerate(rows):
            out[i] = self.vector(row, f"{pointer}/{i}", width)
        return out

    def version(self) -> int:
        version = self.require(self.root, "version", "")
        if type(version) is not int or version not in SUPPORTED_VERSIONS:
            self.fail("/version", f"unsupported ACL format version {version!r}: expected 1 to 5")
        return version

    def header(self, key: str, known: set[str]) -> tuple[dict, int, float]:
        """The ``clip`` or ``track_list`` object, its sample count and rate; sets the hex mode."""
        head = self.object(self.root[key], f"/{key}", known)
        num_samples = self.count(self.require(head, "num_samples", f"/{key}"), f"/{key}/num_samples")
        rate = self.positive(self.require(head, "sample_rate", f"/{key}"), f"/{key}/sample_rate")
        if "name" in head:
            self.string(head["name"], f"/{key}/name")
        if "is_binary_exact" in head and self.boolean(head["is_binary_exact"], f"/{key}/is_binary_exact"):
            self.hex_bits = 64 if key == "clip" else 32
        if "settings" in self.root and not isinstance(self.root["settings"], dict):
            self.fail("/settings", f"expected an object, found {_kind(self.root['settings'])}")
        return head, num_samples, rate

    def kind(self, wanted: str) -> dict:
        """The root object after checking the version and that the file is a ``clip`` or a ``track_list``."""
        root = self.root
        if not isinstance(root, dict):
            self.fail("", f"expected an object, found {_kind(root)}")
        self.version()
        other = "track_list" if wanted == "clip" else "clip"
        if wanted not in root:
            if other in root:
                what, use = _KINDS[other]
                self.fail(f"/{other}", f"this is an ACL {what}, not a {_KINDS[wanted][0]}: {use}")
            self.fail("", f"missing field {wanted!r}: expected an ACL {_KINDS[wanted][0]} file")
        if other in root:
            self.fail(f"/{other}", "a file holds a clip or a track list, not both")
        known = _ROOT_KEYS - {"track_list"} if wanted == "clip" else {"version", "settings", "track_list", "tracks"}
        return self.object(root, "", known)


def read_acl(path: str | os.PathLike[str], unit: float = 0.01) -> Clip | ScalarTrackSet:
    """What an ACL ``.acl.sjson`` file holds: a skeletal clip (``unit``: metres per file unit) or a track list."""
    doc = _Document(path)
    if isinstance(doc.root, dict) and "track_list" in doc.root and "clip" not in doc.root:
        return _track_set(doc)
    return _clip(doc, unit)


def read_acl_clip(path: str | os.PathLike[str], unit: float = 0.01) -> Clip:
    """The skeletal clip of an ACL ``.acl.sjson`` file; ``unit`` is metres per file unit (ACL uses cm)."""
    return _clip(_Document(path), unit)


def read_acl_tracks(path: str | os.PathLike[str]) -> ScalarTrackSet:
    """The tracks of an ACL track-list ``.acl.sjson`` file, values as written (no unit conversion)."""
    return _track_set(_Document(path))


def _clip(doc: _Document, unit: float) -> Clip:
    root = doc.kind("clip")
    head, num_samples, rate = doc.header("clip", _CLIP_KEYS)
    if num_samples < 1:
        doc.fail("/clip/num_samples", "a clip needs at least one sample")
    additive = head.get("additive_format", "none")
    if doc.string(additive, "/clip/additive_format").lower() != "none" or "base_tracks" in root:
        doc.fail("/clip/additive_format", f"additive clips ({additive!r}) are not supported: expected 'none'")

    names, parents, bind = _read_bones(doc, unit)
    index = {n: i for i, n in enumerate(names)}
    sub_tracks: dict[tuple[str, int], np.ndarray] = {}
    seen: dict[str, int] = {}
    for t, track in enumerate(doc.array(doc.require(root, "tracks", ""), "/tracks")):
        ptr = f"/tracks/{t}"
        track = doc.object(track, ptr, _CLIP_TRACK_KEYS)
        name = doc.string(doc.require(track, "name", ptr), f"{ptr}/name")
        if name not in index:
            doc.fail(f"{ptr}/name", f"no bone called {name!r}")
        if name in seen:
            doc.fail(f"{ptr}/name", f"bone {name!r} already has a track (/tracks/{seen[name]})")
        seen[name] = t
        i = index[name]
        if "rotations" in track:
            q = doc.rows(track["rotations"], f"{ptr}/rotations", 4, num_samples)
            sub_tracks["rotations", i] = _unit(doc, q, lambda s, ptr=ptr: f"{ptr}/rotations/{s}")
        if "translations" in track:
            sub_tracks["translations", i] = (
                doc.rows(track["translations"], f"{ptr}/translations", 3, num_samples) * unit
            )
        if "scales" in track:
            sub_tracks["scales", i] = doc.rows(track["scales"], f"{ptr}/scales", 3, num_samples)
    # Tracks hold rows for some bones at most; the others are filled in from the bind pose.
    check_clip_size(num_samples, len(names), doc.source, "/clip/num_samples")
    b = len(names)
    rotations = np.zeros((num_samples, b, 4))
    rotations[..., 3] = 1.0
    translations = np.zeros((num_samples, b, 3))
    scales = np.ones((num_samples, b, 3))
    arrays = {"rotations": rotations, "translations": translations, "scales": scales}
    for (key, i), samples in sub_tracks.items():
        arrays[key][:, i] = samples

    skeleton = _checked(doc, "/bones", lambda: Skeleton(names, parents, *bind))
    name = head.get("name") or Path(doc.source).name.removesuffix(".acl.sjson")
    return _checked(doc, "/tracks", lambda: Clip(skeleton, rate, rotations, translations, scales, name=name))


def _read_bones(doc: _Document, unit: float) -> tuple[list[str], list[int], tuple[np.ndarray, ...]]:
    bones = doc.array(doc.require(doc.root, "bones", ""), "/bones")
    if not bones:
        doc.fail("/bones", "expected at least one bone")
    names: list[str] = []
    index: dict[str, int] = {}
    parents: list[int] = []
    bind = (np.tile([0.0, 0.0, 0.0, 1.0], (len(bones), 1)), np.zeros((len(bones), 3)), np.ones((len(bones), 3)))
    all_names = [bone.get("name") if isinstance(bone, dict) else None for bone in bones]
    for i, bone in enumerate(bones):
        ptr = f"/bones/{i}"
        bone = doc.object(bone, ptr, _BONE_KEYS)
        name = doc.string(doc.require(bone, "name", ptr), f"{ptr}/name")
        if name in index:
            doc.fail(f"{ptr}/name", f"bone name {name!r} appears more than once")
        parent = doc.string(doc.require(bone, "parent", ptr), f"{ptr}/parent")
        if parent == "":
            parents.append(-1)
        elif parent in index:
            parents.append(index[parent])
        elif parent in all_names:
            doc.fail(f"{ptr}/parent", f"parent {parent!r} comes after its child {name!r}: parents must be listed first")
        else:
            doc.fail(f"{ptr}/parent", f"no bone called {parent!r}")
        index[name] = len(names)
        names.append(name)
        doc.positive(doc.require(bone, "vertex_distance", ptr), f"{ptr}/vertex_distance")
        for field_index, (key, width) in enumerate(_BIND_FIELDS.items()):
            if key in bone:
                bind[field_index][i] = doc.vector(bone[key], f"{ptr}/{key}", width)
    bind_rotations = _unit(doc, bind[0], lambda i: f"/bones/{i}/bind_rotation")
    return names, parents, (bind_rotations, bind[1] * unit, bind[2])


def _unit(doc: _Document, q: np.ndarray, pointer_of: Callable[[int], str]) -> np.ndarray:
    """Quaternions ``(N, 4)`` normalised as ACL does; those already unit to rounding keep their exact bits."""
    norm = np.linalg.norm(q, axis=-1)
    if np.any(norm < 1e-6):
        doc.fail(pointer_of(int(np.argmax(norm < 1e-6))), "expected a non-zero quaternion")
    norm = np.where(np.abs(norm - 1.0) <= 4 * np.finfo(np.float64).eps, 1.0, norm)
    return q / norm[:, None]


def _track_set(doc: _Document) -> ScalarTrackSet:
    root = doc.kind("track_list")
    head, num_samples, rate = doc.header("track_list", _TRACK_LIST_KEYS)
    tracks: list[ScalarTrack] = []
    for t, track in enumerate(doc.array(doc.require(root, "tracks", ""), "/tracks")):
        ptr = f"/tracks/{t}"
        track = doc.object(track, ptr, _LIST_TRACK_KEYS)
        name = doc.string(track.get("name", ""), f"{ptr}/name")
        kind = doc.string(doc.require(track, "type", ptr), f"{ptr}/type")
        if kind not in TRACK_WIDTHS:
            doc.fail(f"{ptr}/type", f"unknown track type {kind!r}: expected one of {', '.join(TRACK_WIDTHS)}")
        if tracks and kind != tracks[0].type:
            doc.fail(f"{ptr}/type", f"all tracks of a list have one type: expected {tracks[0].type!r}, found {kind!r}")
        settings: dict = {}
        for key in sorted(set(track) & (_LIST_TRACK_FLOATS - {"precision"})):
            settings[key] = doc.number(track[key], f"{ptr}/{key}")
        for key in sorted(set(track) & _LIST_TRACK_INTS):
            settings[key] = doc.count(track[key], f"{ptr}/{key}")
        for key, width in _BIND_FIELDS.items():
            if key in track:
                settings[key] = doc.vector(track[key], f"{ptr}/{key}", width).tolist()
        precision = doc.number(track["precision"], f"{ptr}/precision") if "precision" in track else None
        data = doc.require(track, "data", ptr)
        if kind == "qvvf":
            samples = _qvv_rows(doc, data, f"{ptr}/data", num_samples)
        else:
            samples = doc.rows(data, f"{ptr}/data", TRACK_WIDTHS[kind], num_samples)
        tracks.append(ScalarTrack(name, kind, samples, precision, settings))
    name = head.get("name") or Path(doc.source).name.removesuffix(".acl.sjson")
    return _checked(doc, "/tracks", lambda: ScalarTrackSet(tracks, rate, name=name))


def _qvv_rows(doc: _Document, data: object, pointer: str, count: int) -> np.ndarray:
    rows = doc.array(data, pointer)
    if len(rows) != count:
        doc.fail(pointer, f"expected {count} samples (num_samples), found {len(rows)}")
    out = np.empty((count, 10))
    for i, row in enumerate(rows):
        parts = doc.array(row, f"{pointer}/{i}")
        if len(parts) != 3:
            doc.fail(f"{pointer}/{i}", f"expected [rotation, translation, scale], found {len(parts)} entries")
        out[i] = np.concatenate(
            [doc.vector(p, f"{pointer}/{i}/{k}", w) for k, (p, w) in enumerate(zip(parts, (4, 3, 3), strict=True))]
        )
    return out


def write_acl_clip(
    clip: Clip,
    path: str | os.PathLike[str],
    unit: float = 0.01,
    vertex_distance: float = 0.03,
    binary_exact: bool = False,
) -> None:
    """Write ``clip`` as an ACL clip file (version 5), atomically.

    ``unit`` is metres per file unit (0.01: centimetres, ACL's convention); ``vertex_distance`` is the
    shell distance in metres ACL's compressor will use for every bone. Sub-tracks that are exactly the
    identity are left out (ACL reads them back as the identity).
    """
    for what, x in (("vertex distance", vertex_distance), ("unit", unit)):
        if not (np.isfinite(x) and x > 0):
            raise LoligoError(f"{what} must be a positive number of metres, not {x!r}")
    sk = clip.skeleton
    out = [f"version = {WRITTEN_VERSION}", "", "clip =", "{"]
    out += [
        f"\tname = {_string(clip.name or Path(path).name.removesuffix('.acl.sjson'))}",
        f"\tnum_samples = {clip.num_samples}",
        f"\tsample_rate = {_decimal(clip.sample_rate)}",
        f"\tis_binary_exact = {'true' if binary_exact else 'false'}",
        "}",
        "",
        "bones =",
        "[",
    ]
    value = _hex64 if binary_exact else _decimal
    for i, name in enumerate(sk.names):
        parent = sk.names[sk.parents[i]] if sk.parents[i] >= 0 else ""
        out += ["\t{", f"\t\tname = {_string(name)}", f"\t\tparent = {_string(parent)}"]
        out.append(f"\t\tvertex_distance = {_decimal(vertex_distance / unit)}")
        out.append(f"\t\tbind_rotation = {_row(sk.bind_rotations[i], value)}")
        out.append(f"\t\tbind_translation = {_row(sk.bind_translations[i] / unit, value)}")
        out.append(f"\t\tbind_scale = {_row(sk.bind_scales[i], value)}")
        out.append("\t}")
    out += ["]", "", "tracks =", "["]
    identity = {"rotations": np.array([0.0, 0.0, 0.0, 1.0]), "translations": np.zeros(3), "scales": np.ones(3)}
    for i, name in enumerate(sk.names):
        out += ["\t{", f"\t\tname = {_string(name)}"]
        for key, samples in (
            ("rotations", clip.rotations[:, i]),
            ("translations", clip.translations[:, i] / unit),
            ("scales", clip.scales[:, i]),
        ):
            if np.array_equal(samples, np.broadcast_to(identity[key], samples.shape)):
                continue
            out += [f"\t\t{key} =", "\t\t["]
            out += [f"\t\t\t{_row(row, value)}" for row in samples]
            out.append("\t\t]")
        out.append("\t}")
    out += ["]", ""]
    text = "\n".join(out)
    with atomic_write(path) as f:
        f.write(text)


def write_acl_tracks(tracks: ScalarTrackSet, path: str | os.PathLike[str]) -> None:
    """Write ``tracks`` as an ACL track-list file (version 5, decimal floats that read back exactly), atomically."""
    out = [f"version = {WRITTEN_VERSION}", "", "track_list =", "{"]
    out += [
        f"\tname = {_string(tracks.name or Path(path).name.removesuffix('.acl.sjson'))}",
        f"\tnum_samples = {tracks.num_samples}",
        f"\tsample_rate = {_decimal(tracks.sample_rate)}",
        "}",
        "",
        "tracks =",
        "[",
    ]
    for track in tracks.tracks:
        out += ["\t{", f"\t\tname = {_string(track.name)}", f"\t\ttype = {_string(track.type)}"]
        if track.precision is not None:
            out.append(f"\t\tprecision = {_decimal(track.precision)}")
        for key, setting in track.settings.items():
            text = _row(setting, _decimal) if isinstance(setting, list) else _decimal(setting)
            out.append(f"\t\t{key} = {text}")
        out += ["\t\tdata =", "\t\t["]
        for row in track.samples:
            if track.type == "qvvf":
                out.append(
                    f"\t\t\t[ {_row(row[:4], _decimal)}, {_row(row[4:7], _decimal)}, {_row(row[7:], _decimal)} ]"
                )
            else:
                out.append(f"\t\t\t{_row(row, _decimal)}")
        out += ["\t\t]", "\t}"]
    out += ["]", ""]
    text = "\n".join(out)
    with atomic_write(path) as f:
        f.write(text)


def _checked(doc: _Document, pointer: str, build):
    """Build a model object; its own validation errors get the file and the pointer."""
    try:
        return build()
    except FormatError as exc:
        if exc.source is not None:
            raise
        raise FormatError(exc.msg, source=doc.source, where=pointer) from None


def _hex_to_floats(texts: list[str], bits: int) -> np.ndarray:
    """float64 values of IEEE bit patterns written in hex: 64-bit doubles or 32-bit floats."""
    ints = [int(t, 16) for t in texts]
    if bits == 64:
        return np.array(ints, dtype=np.uint64).view(np.float64)
    return np.array(ints, dtype=np.uint32).view(np.float32).astype(np.float64)


def _kind(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    names = {dict: "an object", list: "an array", str: "a string", int: "a number", float: "a number"}
    return names.get(type(value), "null" if value is None else type(value).__name__)


def _string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)


def _decimal(x: float | int) -> str:
    """Shortest decimal that reads back to the same float64; whole numbers without a fraction."""
    if isinstance(x, int) and not isinstance(x, bool):
        return str(x)
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 2**53 and not (x == 0 and np.signbit(x)) else repr(x)


def _hex64(x: float) -> str:
    return f'"{int(np.float64(x).view(np.uint64)):016X}"'


def _row(values, fmt) -> str:
    return "[ " + ", ".join(fmt(float(v)) for v in values) + " ]"
