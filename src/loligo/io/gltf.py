"""glTF 2.0 reader: every animation of a ``.gltf`` (embedded or external buffers) or ``.glb`` as a Clip.

Each animation is resampled to a uniform rate over its time span. The skeleton is the joints of the skins the
animation moves plus every animated node, with their ancestors, parents first; the bind pose is the nodes'
rest transforms. Everything read from the file is checked before use: a malformed file raises
:class:`FormatError` naming the file and the JSON pointer (or byte offset) of the problem.
"""

from __future__ import annotations

import base64
import binascii
import math
import os
import re
import stat
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import unquote

import numpy as np

from loligo.anim.clip import Clip
from loligo.anim.limits import check_clip_size
from loligo.anim.skeleton import Skeleton
from loligo.errors import FormatError
from loligo.io.json_limits import parse_json
from loligo.math.quat import IDENTITY, matrix_to_quat, quat_normalize, quat_slerp

GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942

COMPONENT_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
FLOAT = 5126
# Normalized integer rotations map to floats as the spec says (signed ones clamped at -1).
NORMALIZED_DIVISORS = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
TYPE_WIDTHS = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}
INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
# Required extensions that change how buffer data must be decoded.
UNSUPPORTED_EXTENSIONS = ("EXT_meshopt_compression", "KHR_meshopt_compression")
TRS_PATHS = ("translation", "rotation", "scale")
# RFC 3986 scheme (also catches Windows drive letters such as "C:").
_URI_SCHEME = re.compile(r"[A-Za-z][A-Za-z0-9+.-]*:")


def read_gltf(path: str | os.PathLike[str], unit: float = 1.0, rate: float = 30.0) -> list[Clip]:
    """Every animation in a glTF 2.0 file as a Clip, in file order.

    ``unit`` is metres per file unit (glTF is metres: 1.0); it scales translations. ``rate`` in Hz is the
    requested sample rate; it is adjusted so that whole sample periods span the animation exactly (it is unchanged
    when the animation lasts a whole number of periods). Animations that only move morph weights are skipped.
    """
    if not (math.isfinite(rate) and rate > 0.0):
        raise FormatError(f"sample rate must be a positive number of Hz, not {rate}", source=str(path))
    doc = _Document.load(path)
    nodes = _read_nodes(doc)
    clips = []
    for i, _ in enumerate(doc.array(doc.root, "animations", "")):
        clip = _read_animation(doc, nodes, i, unit, rate)
        if clip is not None:
            clips.append(clip)
    return clips


class _Document:
    """The parsed JSON of a glTF file with typed, pointer-reporting access and bounds-checked buffer reads."""

    def __init__(self, source: str, root: dict, base_dir: Path, glb_bin: bytes | None) -> None:
        self.source = source
        self.root = root
        self.base_dir = base_dir
        self.glb_bin = glb_bin
        self._buffers: dict[int, np.ndarray] = {}

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> _Document:
        source = str(path)
        try:
            data = Path(path).read_bytes()
        except OSError as exc:
            raise FormatError(f"cannot read the file: {exc.strerror}", source=source) from None
        glb_bin = None
        if data[:4] == GLB_MAGIC or source.lower().endswith(".glb"):
            json_bytes, glb_bin, json_offset = _split_glb(data, source)
        else:
            json_bytes, json_offset = data, 0
        root = parse_json(json_bytes, source, f"JSON chunk at offset {json_offset}" if json_offset else "")
        if not isinstance(root, dict):
            raise FormatError("expected a JSON object at the top level", source=source, where="/")
        doc = cls(source, root, Path(path).parent, glb_bin)
        asset = doc.obj(root, "asset", "")
        version = doc.string(asset, "version", "/asset")
        if version.split(".")[0] != "2":
            raise doc.error("/asset/version", f"glTF version {version!r} is not supported: expected 2.x")
        for k, name in enumerate(doc.array(root, "extensionsRequired", "")):
            if name in UNSUPPORTED_EXTENSIONS:
                raise doc.error(f"/extensionsRequired/{k}", f"{name} (compressed buffer data) is not supported")
        return doc

    def error(self, where: str, msg: str) -> FormatError:
        return FormatError(msg, source=self.source, where=where or "/")

    # Typed access to JSON values; ``ptr`` is the JSON pointer of ``parent``.

    def obj(self, parent: dict, key: str, ptr: str, required: bool = True) -> dict:
        value = parent.get(key)
        if value is None and not required:
            return {}
        if not isinstance(value, dict):
            raise self.error(f"{ptr}/{key}", "expected an object")
        return value

    def array(self, parent: dict, key: str, ptr: str) -> list:
        value = parent.get(key, [])
        if not isinstance(value, list):
            raise self.error(f"{ptr}/{key}", "expected an array")
        return value

    def string(self, parent: dict, key: str, ptr: str, default: str | None = None) -> str:
        value = parent.get(key, default)
        if not isinstance(value, str):
            raise self.error(f"{ptr}/{key}", "expected a string")
        return value

    def integer(self, parent: dict, key: str, ptr: str, default: int | None = None, minimum: int = 0) -> int:
        value = parent.get(key, default)
        if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
            raise self.error(f"{ptr}/{key}", f"expected an integer >= {minimum}")
        return value

    def numbers(self, parent: dict, key: str, ptr: str, length: int) -> np.ndarray | None:
        """A fixed-length array of finite numbers, or None when absent."""
        value = parent.get(key)
        if value is None:
            return None
        if not (
            isinstance(value, list)
            and len(value) == length
            and all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        ):
            raise self.error(f"{ptr}/{key}", f"expected an array of {length} finite numbers")
        return np.array(value, dtype=np.float64)

    def item(self, top: str, index: Any, ref: str) -> tuple[dict, str]:
        """Element ``index`` of the top-level array ``top`` and its pointer; ``ref`` points at the reference."""
        items = self.array(self.root, top, "")
        if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(items):
            raise self.error(ref, f"expected an index into /{top} (0..{len(items) - 1}), not {index!r}")
        value = items[index]
        if not isinstance(value, dict):
            raise self.error(f"/{top}/{index}", "expected an object")
        return value, f"/{top}/{index}"

    # Binary data.

    def buffer(self, index: Any, ref: str) -> np.ndarray:
        """The bytes of buffer ``index`` (``byteLength`` of them) as uint8."""
        buf, ptr = self.item("buffers", index, ref)
        if index in self._buffers:
            return self._buffers[index]
        length = self.integer(buf, "byteLength", ptr, minimum=1)
        uri = buf.get("uri")
        if uri is None:
            if self.glb_bin is None or index != 0:
                raise self.error(ptr, "a buffer without uri must be buffer 0 of a .glb file with a BIN chunk")
            data = self.glb_bin
        else:
            data = self._read_uri(self.string(buf, "uri", ptr), f"{ptr}/uri", length)
        if len(data) < length:
            raise self.error(ptr, f"byteLength is {length} but the buffer holds only {len(data)} bytes")
        self._buffers[index] = np.frombuffer(data, dtype=np.uint8, count=length)
        return self._buffers[index]

    def _read_uri(self, uri: str, ptr: str, length: int) -> bytes:
        """The bytes a buffer's ``uri`` names: a base64 data URI, or a file in the glTF file's folder (or below
        it) of which at most ``length`` bytes are read. Anything else is refused, judged after percent-decoding
        and after following symbolic links: other schemes, absolute paths, ``..`` out of the folder, devices,
        FIFOs and other files that are not regular."""
        if uri.startswith("data:"):
            header, sep, payload = uri.partition(",")
            if not sep or not header.endswith(";base64"):
                raise self.error(ptr, "expected a base64 data URI (data:...;base64,...)")
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise self.error(ptr, "the data URI is not valid base64") from None
        shown = repr(uri) if len(uri) <= 80 else f"{uri[:77]!r}..."
        try:
            relative = unquote(uri, errors="strict")
        except UnicodeDecodeError:
            raise self.error(ptr, f"the uri {shown} is not percent-encoded UTF-8") from None
        if _URI_SCHEME.match(relative) or relative.startswith(("/", "\\")) or "\0" in relative:
            raise self.error(
                ptr, f"only data URIs and relative file paths (in the glTF file's folder) are supported, not {shown}"
            )
        folder = self.base_dir.resolve()
        try:
            file = (folder / relative).resolve()
        except (OSError, RuntimeError):  # a symbolic link loop
            file = None
        if file is None or not file.is_relative_to(folder):
            raise self.error(ptr, f"the buffer file {shown} is outside the glTF file's folder")
        try:
            fd = os.open(file, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        except OSError as exc:
            raise self.error(ptr, f"cannot read the buffer file {shown}: {exc.strerror}") from None
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise self.error(ptr, f"the buffer file {shown} is not a regular file")
            with os.fdopen(fd, "rb", closefd=False) as f:
                return f.read(length)
        except OSError as exc:
            raise self.error(ptr, f"cannot read the buffer file {shown}: {exc.strerror}") from None
        finally:
            os.close(fd)

    def accessor(self, index: Any, ref: str, types: tuple[str, ...], components: tuple[int, ...]) -> np.ndarray:
        """Accessor ``index`` as float64 ``(count, width)``, checked against the allowed types and components."""
        acc, ptr = self.item("accessors", index, ref)
        kind = self.string(acc, "type", ptr)
        component = self.integer(acc, "componentType", ptr)
        if kind not in types:
            raise self.error(f"{ptr}/type", f"expected type {' or '.join(types)}, not {kind!r}")
        if component not in components:
            raise self.error(f"{ptr}/componentType", f"expected one of {components}, not {component}")
        normalized = acc.get("normalized", False)
        if not isinstance(normalized, bool) or normalized != (component != FLOAT):
            raise self.error(f"{ptr}/normalized", "expected true for integer components and false for floats")
        count = self.integer(acc, "count", ptr, minimum=1)
        width = TYPE_WIDTHS[kind]
        dtype = np.dtype(COMPONENT_DTYPES[component])
        if "bufferView" in acc:
            offset = self.integer(acc, "byteOffset", ptr, default=0)
            raw = self._gather(acc["bufferView"], f"{ptr}/bufferView", ptr, offset, count, dtype, width, strided=True)
        else:
            # Nothing in the file backs these zeros (sparse substitutions at most): bound them like a clip.
            check_clip_size(count, width, self.source, f"{ptr}/count")
            raw = np.zeros((count, width), dtype=dtype)
        if "sparse" in acc:
            self._apply_sparse(raw, acc, ptr, dtype, width)
        with np.errstate(invalid="ignore"):  # signalling NaNs: reported just below
            values = raw.astype(np.float64)
        if normalized:
            values = np.maximum(values / NORMALIZED_DIVISORS[component], -1.0)
        if not np.all(np.isfinite(values)):
            bad = int(np.argwhere(~np.isfinite(values))[0][0])
            raise self.error(ptr, f"element {bad} is not a finite number")
        return values

    def _gather(
        self, view_index: Any, ref: str, ptr: str, offset: int, count: int, dtype: np.dtype, width: int, strided: bool
    ) -> np.ndarray:
        """``count`` elements of ``width`` components from a bufferView, bounds-checked; ``ptr`` names the reader."""
        view, view_ptr = self.item("bufferViews", view_index, ref)
        view_offset = self.integer(view, "byteOffset", view_ptr, default=0)
        view_length = self.integer(view, "byteLength", view_ptr, minimum=1)
        element = dtype.itemsize * width
        stride = element
        if strided and "byteStride" in view:
            stride = self.integer(view, "byteStride", view_ptr, minimum=4)
            if stride > 252 or stride % 4 or stride < element:
                raise self.error(
                    f"{view_ptr}/byteStride",
                    f"expected a multiple of 4 in {max(4, element)}..252 for {element}-byte elements, not {stride}",
                )
        data = self.buffer(self.integer(view, "buffer", view_ptr), f"{view_ptr}/buffer")
        if view_offset + view_length > len(data):
            raise self.error(
                view_ptr,
                f"byteOffset + byteLength = {view_offset + view_length} is beyond the buffer ({len(data)} bytes)",
            )
        end = offset + (count - 1) * stride + element
        if end > view_length:
            raise self.error(
                ptr,
                f"byteOffset + (count - 1) * stride + element size = {end} is beyond bufferView {view_index} "
                f"(byteLength {view_length})",
            )
        first = view_offset + offset
        # Safe: the bounds of every element were checked above.
        rows = np.lib.stride_tricks.as_strided(data[first : first + end - offset], (count, element), (stride, 1))
        return np.ascontiguousarray(rows).view(dtype).reshape(count, width)

    def _apply_sparse(self, raw: np.ndarray, acc: dict, ptr: str, dtype: np.dtype, width: int) -> None:
        sparse = self.obj(acc, "sparse", ptr)
        sptr = f"{ptr}/sparse"
        n = self.integer(sparse, "count", sptr, minimum=1)
        if n > raw.shape[0]:
            raise self.error(f"{sptr}/count", f"{n} substitutions for an accessor of {raw.shape[0]} elements")
        indices = self.obj(sparse, "indices", sptr)
        iptr = f"{sptr}/indices"
        index_type = self.integer(indices, "componentType", iptr)
        if index_type not in (5121, 5123, 5125):
            raise self.error(f"{iptr}/componentType", f"expected 5121, 5123 or 5125, not {index_type}")
        idx = self._gather(
            indices.get("bufferView"),
            f"{iptr}/bufferView",
            iptr,
            self.integer(indices, "byteOffset", iptr, default=0),
            n,
            np.dtype(COMPONENT_DTYPES[index_type]),
            1,
            strided=False,
        ).reshape(n)
        if np.any(idx >= raw.shape[0]) or np.any(np.diff(idx.astype(np.int64)) <= 0):
            raise self.error(iptr, f"indices must be strictly increasing and below count {raw.shape[0]}")
        values = self.obj(sparse, "values", sptr)
        vptr = f"{sptr}/values"
        raw[idx] = self._gather(
            values.get("bufferView"),
            f"{vptr}/bufferView",
            vptr,
            self.integer(values, "byteOffset", vptr, default=0),
            n,
            dtype,
            width,
            strided=False,
        )


def _split_glb(data: bytes, source: str) -> tuple[bytes, bytes | None, int]:
    """The JSON chunk, the BIN chunk (or None) and the JSON chunk's offset of a GLB container."""

    def fail(offset: int, msg: str) -> FormatError:
        return FormatError(msg, source=source, where=f"offset {offset}")

    if len(data) < 12:
        raise fail(0, f"file of {len(data)} bytes is too short for the 12-byte GLB header")
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != GLB_MAGIC:
        raise fail(0, f"expected the GLB magic b'glTF', not {magic!r}")
    if version != 2:
        raise fail(4, f"GLB container version {version} is not supported: expected 2")
    if length != len(data):
        raise fail(8, f"the header says the file has {length} bytes but it has {len(data)}")
    chunks: list[tuple[int, int, int]] = []
    pos = 12
    while pos < length:
        if pos + 8 > length:
            raise fail(pos, "truncated chunk header: expected 8 bytes (length, type)")
        size, kind = struct.unpack_from("<II", data, pos)
        if pos + 8 + size > length:
            raise fail(pos, f"chunk of {size} bytes runs beyond the end of the file ({length} bytes)")
        chunks.append((kind, pos + 8, size))
        pos += 8 + size
    if not chunks or chunks[0][0] != CHUNK_JSON:
        raise fail(12, "expected the JSON chunk first")
    _, json_start, json_size = chunks[0]
    bins = [c for c in chunks[1:] if c[0] == CHUNK_BIN]
    glb_bin = data[bins[0][1] : bins[0][1] + bins[0][2]] if bins else None
    return data[json_start : json_start + json_size], glb_bin, json_start


@dataclass
class _Nodes:
    """The node hierarchy and rest transforms of every node: ``(N,)`` parents (-1 for roots) and names,
    ``(N, 4)`` rotations, ``(N, 3)`` translations (file units) and scales."""

    parents: np.ndarray
    names: list[str]
    rotations: np.ndarray
    translations: np.ndarray
    scales: np.ndarray


def _read_nodes(doc: _Document) -> _Nodes:
    items = doc.array(doc.root, "nodes", "")
    n = len(items)
    parents = np.full(n, -1, dtype=np.int64)
    names = []
    rotations = np.tile(IDENTITY, (n, 1))
    translations = np.zeros((n, 3))
    scales = np.ones((n, 3))
    for i in range(n):
        node, ptr = doc.item("nodes", i, "/nodes")
        names.append(doc.string(node, "name", ptr, default=f"node_{i}"))
        for k, child in enumerate(doc.array(node, "children", ptr)):
            doc.item("nodes", child, f"{ptr}/children/{k}")
            if child == i or parents[child] >= 0:
                raise doc.error(f"{ptr}/children/{k}", f"node {child} already has a parent: nodes must form trees")
            parents[child] = i
        matrix = doc.numbers(node, "matrix", ptr, 16)
        t = doc.numbers(node, "translation", ptr, 3)
        r = doc.numbers(node, "rotation", ptr, 4)
        s = doc.numbers(node, "scale", ptr, 3)
        if matrix is not None:
            if t is not None or r is not None or s is not None:
                raise doc.error(ptr, "a node has either a matrix or translation/rotation/scale, not both")
            r, t, s = _decompose(matrix, doc, f"{ptr}/matrix")
        if r is not None:
            if not _usable_quaternions(r[None]):
                raise doc.error(f"{ptr}/rotation", "expected a unit quaternion, not zero or beyond the float range")
            rotations[i] = quat_normalize(r)
        if t is not None:
            translations[i] = t
        if s is not None:
            scales[i] = s
    _check_acyclic(doc, parents.tolist())
    return _Nodes(parents, names, rotations, translations, scales)


def _check_acyclic(doc: _Document, parents: list[int]) -> None:
    """Raise unless following parents from every node reaches a root (each node is visited once)."""
    state = [0] * len(parents)  # 0 unseen, 1 on the current walk, 2 known to reach a root
    for i in range(len(parents)):
        walk = []
        j = i
        while j >= 0 and state[j] == 0:
            state[j] = 1
            walk.append(j)
            j = parents[j]
        if j >= 0 and state[j] == 1:
            raise doc.error(f"/nodes/{j}", "the children links form a cycle")
        for k in walk:
            state[k] = 2


def _usable_quaternions(q: np.ndarray) -> bool:
    """Whether every row of ``q (N, 4)`` can be normalised: not (nearly) zero, and a norm that does not overflow
    (``[1e308, 1e308, 0, 0]`` would normalise to zeros)."""
    with np.errstate(over="ignore"):
        norms = np.linalg.norm(q, axis=-1)
    return bool(np.all((norms >= 1e-6) & np.isfinite(norms)))


def _decompose(values: np.ndarray, doc: _Document, ptr: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation, translation and scale of a column-major 4x4 node matrix (which the spec says must be TRS)."""
    m = values.reshape(4, 4).T
    scale = np.linalg.norm(m[:3, :3], axis=0)
    if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0], atol=1e-6) or np.any(scale < 1e-12):
        raise doc.error(ptr, "expected an affine matrix with non-zero scale")
    if np.linalg.det(m[:3, :3]) < 0.0:
        scale[0] = -scale[0]
    rot = m[:3, :3] / scale
    if not np.allclose(rot.T @ rot, np.eye(3), atol=1e-4):
        raise doc.error(ptr, "the matrix has shear: expected translation * rotation * scale")
    return matrix_to_quat(rot), m[:3, 3].copy(), scale


@dataclass
class _Channel:
    node: int
    path: str
    interpolation: str
    times: np.ndarray  # (K,) seconds
    values: np.ndarray  # (K, W), or (3K, W) as in-tangent, value, out-tangent triplets for CUBICSPLINE


def _read_animation(doc: _Document, nodes: _Nodes, index: int, unit: float, rate: float) -> Clip | None:
    anim, ptr = doc.item("animations", index, "/animations")
    name = doc.string(anim, "name", ptr, default=f"animation_{index}")
    channels = _read_channels(doc, anim, ptr)
    if not channels:
        return None
    bones = _skeleton_nodes(doc, nodes, [c.node for c in channels])
    bone_of = {node: b for b, node in enumerate(bones)}
    start = min(float(c.times[0]) for c in channels)
    end = max(float(c.times[-1]) for c in channels)
    check_clip_size((end - start) * rate + 1, len(bones), doc.source, ptr)
    times, sample_rate = _sample_times(start, end, rate)
    idx = np.array(bones)
    s = len(times)
    tracks = {
        "rotation": np.repeat(nodes.rotations[idx][None], s, axis=0),
        "translation": np.repeat(nodes.translations[idx][None], s, axis=0),
        "scale": np.repeat(nodes.scales[idx][None], s, axis=0),
    }
    with np.errstate(over="ignore", invalid="ignore"):
        for c in channels:
            tracks[c.path][:, bone_of[c.node]] = _resample(c, times)
    tracks["translation"] *= unit
    try:
        skeleton = Skeleton(
            _unique_names([nodes.names[i] for i in bones]),
            [bone_of.get(int(nodes.parents[i]), -1) for i in bones],
            nodes.rotations[idx],
            nodes.translations[idx] * unit,
            nodes.scales[idx],
        )
        return Clip(skeleton, sample_rate, tracks["rotation"], tracks["translation"], tracks["scale"], name=name)
    except FormatError as exc:
        raise doc.error(ptr, exc.msg) from None


def _read_channels(doc: _Document, anim: dict, ptr: str) -> list[_Channel]:
    """The channels of an animation that move a node's translation, rotation or scale."""
    samplers = doc.array(anim, "samplers", ptr)
    channels: list[_Channel] = []
    seen: set[tuple[int, str]] = set()
    for k, channel in enumerate(doc.array(anim, "channels", ptr)):
        cptr = f"{ptr}/channels/{k}"
        if not isinstance(channel, dict):
            raise doc.error(cptr, "expected an object")
        target = doc.obj(channel, "target", cptr)
        path = doc.string(target, "path", f"{cptr}/target")
        if path == "weights" or "node" not in target:
            continue  # morph weights, or an extension's target (KHR_animation_pointer): not skeletal motion
        if path not in TRS_PATHS:
            raise doc.error(f"{cptr}/target/path", f"expected translation, rotation, scale or weights, not {path!r}")
        node = target["node"]
        doc.item("nodes", node, f"{cptr}/target/node")
        if (node, path) in seen:
            raise doc.error(cptr, f"a second channel for the {path} of node {node}")
        seen.add((node, path))
        sampler_index = channel.get("sampler")
        if not isinstance(sampler_index, int) or isinstance(sampler_index, bool):
            raise doc.error(f"{cptr}/sampler", "expected an index into the animation's samplers")
        if not 0 <= sampler_index < len(samplers) or not isinstance(samplers[sampler_index], dict):
            raise doc.error(f"{cptr}/sampler", f"sampler {sampler_index} does not exist")
        channels.append(_read_sampler(doc, samplers[sampler_index], f"{ptr}/samplers/{sampler_index}", node, path))
    return channels


def _read_sampler(doc: _Document, sampler: dict, ptr: str, node: int, path: str) -> _Channel:
    interpolation = doc.string(sampler, "interpolation", ptr, default="LINEAR")
    if interpolation not in INTERPOLATIONS:
        raise doc.error(f"{ptr}/interpolation", f"expected LINEAR, STEP or CUBICSPLINE, not {interpolation!r}")
    times = doc.accessor(sampler.get("input"), f"{ptr}/input", ("SCALAR",), (FLOAT,))[:, 0]
    if np.any(np.diff(times) < 0.0):
        raise doc.error(f"{ptr}/input", "key times must increase")
    if path == "rotation":
        components = (FLOAT, *NORMALIZED_DIVISORS)
        values = doc.accessor(sampler.get("output"), f"{ptr}/output", ("VEC4",), components)
    else:
        values = doc.accessor(sampler.get("output"), f"{ptr}/output", ("VEC3",), (FLOAT,))
    expected = len(times) * (3 if interpolation == "CUBICSPLINE" else 1)
    if len(values) != expected:
        raise doc.error(
            f"{ptr}/output", f"{len(values)} values for {len(times)} {interpolation} keys: expected {expected}"
        )
    if path == "rotation":
        keys = values[1::3] if interpolation == "CUBICSPLINE" else values
        if not _usable_quaternions(keys):
            raise doc.error(
                f"{ptr}/output",
                "a rotation key is a zero quaternion or beyond the float range: expected unit quaternions",
            )
    return _Channel(node, path, interpolation, times, values)


def _skeleton_nodes(doc: _Document, nodes: _Nodes, targets: list[int]) -> list[int]:
    """Node indices of the bones, parents first: the joints of every skin that holds a target, then the other
    targets, each preceded by its ancestors."""
    wanted: list[int] = []
    target_set = set(targets)
    for s, skin in enumerate(doc.array(doc.root, "skins", "")):
        sptr = f"/skins/{s}"
        if not isinstance(skin, dict):
            raise doc.error(sptr, "expected an object")
        joints = doc.array(skin, "joints", sptr)
        for k, j in enumerate(joints):
            doc.item("nodes", j, f"{sptr}/joints/{k}")
        if target_set.intersection(joints):
            wanted.extend(joints)
    wanted.extend(sorted(target_set))
    order: list[int] = []
    placed: set[int] = set()
    for node in wanted:
        chain = []
        while node >= 0 and node not in placed:
            chain.append(node)
            placed.add(node)
            node = int(nodes.parents[node])
        order.extend(reversed(chain))
    return order


def _unique_names(names: list[str]) -> list[str]:
    """Names made unique by numbering repeats (glTF does not require unique node names): the second ``a``
    becomes ``a_1``, the third ``a_2``, skipping names already taken."""
    seen: set[str] = set()
    next_number: dict[str, int] = {}  # per repeated name, where its numbering goes on (keeps this linear)
    out = []
    for name in names:
        candidate = name
        if candidate in seen:
            k = next_number.get(name, 1)
            candidate = f"{name}_{k}"
            while candidate in seen:
                k += 1
                candidate = f"{name}_{k}"
            next_number[name] = k + 1
        seen.add(candidate)
        out.append(candidate)
    return out


def _sample_times(start: float, end: float, rate: float) -> tuple[np.ndarray, float]:
    """Uniform sample times from ``start`` to exactly ``end`` and their rate, as close to ``rate`` as whole
    periods allow."""
    periods = (end - start) * rate
    n = math.floor(periods + 0.5)
    if n == 0:
        return np.array([start]), rate
    # Key times are float32: a span that is a whole number of periods up to that precision keeps the asked rate.
    actual = rate if abs(periods - n) <= 1e-5 * n else n / (end - start)
    times = start + np.arange(n + 1) / actual
    times[-1] = end
    return times, actual


def _resample(channel: _Channel, t: np.ndarray) -> np.ndarray:
    """Values of a channel at times ``t (S,)``, held constant outside its keys; ``(S, W)``."""
    keys = channel.times
    values = channel.values
    cubic = channel.interpolation == "CUBICSPLINE"
    points = values[1::3] if cubic else values
    if len(keys) == 1:
        out = np.repeat(points[:1], len(t), axis=0)
    else:
        i = np.clip(np.searchsorted(keys, t, side="right") - 1, 0, len(keys) - 2)
        dt = keys[i + 1] - keys[i]
        u = np.clip((t - keys[i]) / np.where(dt > 0.0, dt, 1.0), 0.0, 1.0)
        u = np.where(dt > 0.0, u, 1.0)
        if channel.interpolation == "STEP":
            out = np.where((u >= 1.0)[:, None], points[i + 1], points[i])
        elif not cubic:
            if channel.path == "rotation":
                out = quat_slerp(points[i], points[i + 1], u)
            else:
                out = points[i] + u[:, None] * (points[i + 1] - points[i])
        else:
            out_tangent = values[2::3][i]
            in_tangent = values[0::3][i + 1]
            u2, u3 = u * u, u * u * u
            h00, h10, h01, h11 = 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2
            out = (
                h00[:, None] * points[i]
                + (dt * h10)[:, None] * out_tangent
                + h01[:, None] * points[i + 1]
                + (dt * h11)[:, None] * in_tangent
            )
    if channel.path == "rotation":
        out = quat_normalize(out)
    return out
