"""glTF 2.0 skinned meshes: the triangles of the first node that has both a mesh and a skin, with the skin's
joints and inverse bind matrices, for drawing a glTF character with its animation (``loligo.io.gltf`` reads
the animation).

Every triangle primitive of the mesh is read (indexed or not); normals are computed, smooth, where the file
has none. Positions and the inverse bind translations are scaled by ``unit`` (metres per file unit), the same
as the animation's translations. Malformed data raises :class:`FormatError` with the JSON pointer of the problem.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from loligo.io.gltf import COMPONENT_DTYPES, FLOAT, NORMALIZED_DIVISORS, _Document, _read_nodes, _unique_names

TRIANGLES = 4
WIDTHS = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}


@dataclass
class SkinnedMesh:
    """Triangles ``positions``/``normals (V, 3)`` float32 in metres, ``joints (V, 4)`` (indices into
    ``joint_names``), ``weights (V, 4)`` summing to 1, ``indices (3T,)``; ``inverse_binds (J, 4, 4)`` per joint;
    ``color`` the material's base colour (linear RGB)."""

    name: str
    positions: np.ndarray
    normals: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    indices: np.ndarray
    joint_names: list[str]
    inverse_binds: np.ndarray
    color: tuple[float, float, float]


def read_skinned_mesh(path: str | os.PathLike[str], unit: float = 1.0) -> SkinnedMesh | None:
    """The skinned mesh of a glTF file, or None when no node has both a mesh and a skin."""
    doc = _Document.load(path)
    nodes = doc.array(doc.root, "nodes", "")
    found = next((i for i, n in enumerate(nodes) if isinstance(n, dict) and "mesh" in n and "skin" in n), None)
    if found is None:
        return None
    node, nptr = doc.item("nodes", found, "/nodes")
    mesh, mptr = doc.item("meshes", node["mesh"], f"{nptr}/mesh")
    skin, sptr = doc.item("skins", node["skin"], f"{nptr}/skin")
    parts = [_primitive(doc, p, f"{mptr}/primitives/{k}") for k, p in enumerate(doc.array(mesh, "primitives", mptr))]
    parts = [p for p in parts if p is not None]
    if not parts:
        raise doc.error(f"{mptr}/primitives", "no triangle primitive with POSITION, JOINTS_0 and WEIGHTS_0")
    base = np.cumsum([0] + [len(p[0]) for p in parts])
    positions, normals, joints, weights = (np.concatenate([p[i] for p in parts]) for i in range(4))
    indices = np.concatenate([p[4] + b for p, b in zip(parts, base, strict=False)])
    joint_nodes = doc.array(skin, "joints", sptr)
    for k, j in enumerate(joint_nodes):
        doc.item("nodes", j, f"{sptr}/joints/{k}")
    if joints.size and joints.max() >= len(joint_nodes):
        raise doc.error(
            f"{mptr}/primitives", f"a JOINTS_0 value {joints.max()} is not below the {len(joint_nodes)} joints"
        )
    if "inverseBindMatrices" in skin:
        ibm = _read(doc, skin["inverseBindMatrices"], f"{sptr}/inverseBindMatrices", "MAT4", (FLOAT,))
        if len(ibm) != len(joint_nodes):
            raise doc.error(f"{sptr}/inverseBindMatrices", f"{len(ibm)} matrices for {len(joint_nodes)} joints")
        inverse_binds = ibm.reshape(-1, 4, 4).transpose(0, 2, 1).copy()  # glTF stores columns
    else:
        inverse_binds = np.tile(np.eye(4), (len(joint_nodes), 1, 1))
    inverse_binds[:, :3, 3] *= unit
    positions = positions * unit
    all_names = _unique_names(_read_nodes(doc).names)
    return SkinnedMesh(
        str(mesh.get("name") or node.get("name") or f"mesh_{node['mesh']}"),
        positions.astype(np.float32), normals.astype(np.float32), joints.astype(np.int32),
        weights.astype(np.float32), indices.astype(np.uint32), [all_names[j] for j in joint_nodes],
        inverse_binds, _base_color(doc, parts[0][5]),
    )  # fmt: skip


def _primitive(doc: _Document, prim: dict, ptr: str) -> tuple | None:
    """(positions, normals, joints, weights, indices, material) of a triangle primitive, or None for
    points, lines and primitives without skinning attributes."""
    if not isinstance(prim, dict):
        raise doc.error(ptr, "expected an object")
    attrs = doc.obj(prim, "attributes", ptr)
    if doc.integer(prim, "mode", ptr, default=TRIANGLES) != TRIANGLES or not {
        "POSITION",
        "JOINTS_0",
        "WEIGHTS_0",
    } <= set(attrs):
        return None
    aptr = f"{ptr}/attributes"
    positions = _read(doc, attrs["POSITION"], f"{aptr}/POSITION", "VEC3", (FLOAT,))
    normals = _read(doc, attrs["NORMAL"], f"{aptr}/NORMAL", "VEC3", (FLOAT,)) if "NORMAL" in attrs else None
    joints = _read(doc, attrs["JOINTS_0"], f"{aptr}/JOINTS_0", "VEC4", (5121, 5123))
    weights = _read(doc, attrs["WEIGHTS_0"], f"{aptr}/WEIGHTS_0", "VEC4", (FLOAT, 5121, 5123))
    n = len(positions)
    for name, values in (("NORMAL", normals), ("JOINTS_0", joints), ("WEIGHTS_0", weights)):
        if values is not None and len(values) != n:
            raise doc.error(f"{aptr}/{name}", f"{len(values)} elements for {n} positions")
    total = weights.sum(axis=1, keepdims=True)
    if np.any(total <= 0.0) or np.any(weights < 0.0):
        raise doc.error(f"{aptr}/WEIGHTS_0", "every vertex needs non-negative joint weights with a positive sum")
    if "indices" in prim:
        indices = _read(doc, prim["indices"], f"{ptr}/indices", "SCALAR", (5121, 5123, 5125))[:, 0].astype(np.int64)
        if indices.size and indices.max() >= n:
            raise doc.error(f"{ptr}/indices", f"an index {indices.max()} is not below the {n} vertices")
    else:
        indices = np.arange(n)
    if len(indices) % 3:
        raise doc.error(ptr, f"{len(indices)} indices do not make whole triangles")
    if normals is None:
        normals = smooth_normals(positions, indices)
    return positions, normals, joints.astype(np.int64), weights / total, indices, prim.get("material")


def _read(doc: _Document, index: object, ref: str, kind: str, components: tuple[int, ...]) -> np.ndarray:
    """Accessor ``index`` as float64 ``(count, width)``: floats as they are, normalized integers divided as the
    spec says, other integers as their values."""
    acc, ptr = doc.item("accessors", index, ref)
    if doc.string(acc, "type", ptr) != kind:
        raise doc.error(f"{ptr}/type", f"expected type {kind}")
    component = doc.integer(acc, "componentType", ptr)
    if component not in components:
        raise doc.error(f"{ptr}/componentType", f"expected one of {components}, not {component}")
    count = doc.integer(acc, "count", ptr, minimum=1)
    if "bufferView" not in acc:
        raise doc.error(ptr, "an accessor without bufferView holds no mesh data")
    offset = doc.integer(acc, "byteOffset", ptr, default=0)
    dtype = np.dtype(COMPONENT_DTYPES[component])
    raw = doc._gather(acc["bufferView"], f"{ptr}/bufferView", ptr, offset, count, dtype, WIDTHS[kind], strided=True)
    values = raw.astype(np.float64)
    if acc.get("normalized", False):
        values = np.maximum(values / NORMALIZED_DIVISORS[component], -1.0)
    if not np.all(np.isfinite(values)):
        raise doc.error(ptr, "an element is not a finite number")
    return values


def smooth_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Per-vertex normals: the area-weighted sum of the normals of the triangles around each vertex."""
    tri = indices.reshape(-1, 3)
    face = np.cross(positions[tri[:, 1]] - positions[tri[:, 0]], positions[tri[:, 2]] - positions[tri[:, 0]])
    normals = np.zeros_like(positions, dtype=np.float64)
    for k in range(3):
        np.add.at(normals, tri[:, k], face)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.where(length > 0.0, normals / np.maximum(length, 1e-30), [0.0, 1.0, 0.0])


def _base_color(doc: _Document, material: object) -> tuple[float, float, float]:
    """The base colour factor of a material (white for none or a textured one whose factor is 1)."""
    if material is None:
        return (0.8, 0.8, 0.8)
    mat, ptr = doc.item("materials", material, "/material")
    pbr = doc.obj(mat, "pbrMetallicRoughness", ptr, required=False)
    factor = doc.numbers(pbr, "baseColorFactor", f"{ptr}/pbrMetallicRoughness", 4)
    return (0.8, 0.8, 0.8) if factor is None else tuple(float(c) for c in factor[:3])
