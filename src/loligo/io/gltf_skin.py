"""The skinned meshes of a glTF file, as far as a viewer needs them to draw the skin over an animated clip.

What is read: every node with both ``mesh`` and ``skin``, its triangle primitives' ``POSITION``, ``JOINTS_0``,
``WEIGHTS_0`` and indices, and the skin's joints and inverse bind matrices. Materials, normals, textures and
morph targets are not. The main glTF reader (:mod:`loligo.io.gltf`) reads the animations; this module reuses its
checked document access.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from loligo.anim.clip import Clip
from loligo.errors import FormatError
from loligo.io.gltf import COMPONENT_DTYPES, NORMALIZED_DIVISORS, _Document

TRIANGLES = 4
_WIDTHS = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}


@dataclass
class SkinMesh:
    """Triangles skinned to named joints: ``positions (V, 3)`` metres in bind pose, ``indices (3T,)``,
    ``vertex_joints (V, 4)`` into ``joint_names``, ``vertex_weights (V, 4)`` summing to 1, and the
    ``inverse_binds (J, 4, 4)`` of the joints (metres)."""

    positions: np.ndarray
    indices: np.ndarray
    vertex_joints: np.ndarray
    vertex_weights: np.ndarray
    joint_names: list[str]
    inverse_binds: np.ndarray

    def skinning_matrices(self, clip: Clip) -> np.ndarray:
        """Row-major 3x4 skinning matrices ``(S, J, 12)`` float32 of every joint at every sample of ``clip``
        (its object space), or raise :class:`FormatError` when the clip lacks a joint."""
        names = clip.skeleton.names
        if len(set(self.joint_names)) < len(self.joint_names):
            raise FormatError("the skin's joints do not have unique names: cannot match them to the clip's bones")
        missing = [n for n in self.joint_names if n not in names]
        if missing:
            raise FormatError(f"the clip has no bone {missing[0]!r} that the skin uses")
        world = clip.to_object_space()[:, [clip.skeleton.index(n) for n in self.joint_names]]
        return (
            (world @ self.inverse_binds)[..., :3, :]
            .reshape(clip.num_samples, len(self.joint_names), 12)
            .astype(np.float32)
        )


def _read_accessor(doc: _Document, index: Any, ref: str, kinds: tuple[str, ...]) -> np.ndarray:
    """An accessor as float64 ``(count, width)`` (normalized integers scaled to 0..1), without sparse data."""
    acc, ptr = doc.item("accessors", index, ref)
    kind = doc.string(acc, "type", ptr)
    if kind not in kinds:
        raise doc.error(f"{ptr}/type", f"expected type {' or '.join(kinds)}, not {kind!r}")
    component = doc.integer(acc, "componentType", ptr)
    if component not in COMPONENT_DTYPES:
        raise doc.error(f"{ptr}/componentType", f"unknown component type {component}")
    if "bufferView" not in acc or "sparse" in acc:
        raise doc.error(ptr, "expected an accessor with a bufferView and no sparse data")
    count = doc.integer(acc, "count", ptr, minimum=1)
    dtype = np.dtype(COMPONENT_DTYPES[component])
    raw = doc._gather(
        acc["bufferView"], f"{ptr}/bufferView", ptr, doc.integer(acc, "byteOffset", ptr, default=0),
        count, dtype, _WIDTHS[kind], strided=True,
    )  # fmt: skip
    values = raw.astype(np.float64)
    if acc.get("normalized") is True and component in NORMALIZED_DIVISORS:
        values /= NORMALIZED_DIVISORS[component]
    if not np.all(np.isfinite(values)):
        raise doc.error(ptr, "holds a value that is not a finite number")
    return values


def _node_name(doc: _Document, i: int) -> str:
    node, ptr = doc.item("nodes", i, "/nodes")
    return doc.string(node, "name", ptr, default=f"node_{i}")


def read_gltf_skin(path: str | os.PathLike[str], unit: float = 1.0) -> SkinMesh | None:
    """The skinned triangles of a glTF file (every skinned mesh node), or None when it has none."""
    doc = _Document.load(path)
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    joint_names: list[str] = []
    inverse_binds: list[np.ndarray] = []
    for i, node in enumerate(doc.array(doc.root, "nodes", "")):
        if not isinstance(node, dict) or "mesh" not in node or "skin" not in node:
            continue
        skin, sptr = doc.item("skins", node["skin"], f"/nodes/{i}/skin")
        joints = doc.array(skin, "joints", sptr)
        if "inverseBindMatrices" in skin:
            ibm = _read_accessor(doc, skin["inverseBindMatrices"], f"{sptr}/inverseBindMatrices", ("MAT4",))
            ibm = ibm.reshape(-1, 4, 4).transpose(0, 2, 1)  # glTF matrices are column-major
        else:
            ibm = np.tile(np.eye(4), (len(joints), 1, 1))
        if ibm.shape[0] < len(joints):
            raise doc.error(f"{sptr}/inverseBindMatrices", f"expected {len(joints)} matrices, not {ibm.shape[0]}")
        first_joint = len(joint_names)
        joint_names += [_node_name(doc, j) for j in joints]
        inverse_binds.append(ibm[: len(joints)])
        mesh, mptr = doc.item("meshes", node["mesh"], f"/nodes/{i}/mesh")
        for k, primitive in enumerate(doc.array(mesh, "primitives", mptr)):
            part = _read_primitive(doc, primitive, f"{mptr}/primitives/{k}", len(joints))
            if part is not None:
                parts.append((part[0], part[1], part[2] + first_joint, part[3]))
    if not parts:
        return None
    ibm = np.concatenate(inverse_binds)
    ibm[:, :3, 3] *= unit  # metres, as the clip's translations
    offsets = np.cumsum([0] + [p[0].shape[0] for p in parts[:-1]])
    return SkinMesh(
        positions=np.concatenate([p[0] for p in parts]) * unit,
        indices=np.concatenate([p[1] + o for p, o in zip(parts, offsets, strict=True)]),
        vertex_joints=np.concatenate([p[2] for p in parts]),
        vertex_weights=np.concatenate([p[3] for p in parts]),
        joint_names=joint_names,
        inverse_binds=ibm,
    )


def _read_primitive(
    doc: _Document, primitive: Any, ptr: str, joints: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Positions, indices, joints and weights of one triangle primitive (None for points, lines, strips)."""
    if not isinstance(primitive, dict):
        raise doc.error(ptr, "expected an object")
    attributes = doc.obj(primitive, "attributes", ptr)
    if primitive.get("mode", TRIANGLES) != TRIANGLES or not {"POSITION", "JOINTS_0", "WEIGHTS_0"} <= set(attributes):
        return None
    aptr = f"{ptr}/attributes"
    positions = _read_accessor(doc, attributes["POSITION"], f"{aptr}/POSITION", ("VEC3",))
    vertex_joints = _read_accessor(doc, attributes["JOINTS_0"], f"{aptr}/JOINTS_0", ("VEC4",)).astype(np.int64)
    weights = _read_accessor(doc, attributes["WEIGHTS_0"], f"{aptr}/WEIGHTS_0", ("VEC4",))
    v = positions.shape[0]
    if vertex_joints.shape[0] != v or weights.shape[0] != v:
        raise doc.error(aptr, "POSITION, JOINTS_0 and WEIGHTS_0 must have the same count")
    if np.any(vertex_joints < 0) or np.any(vertex_joints >= joints):
        raise doc.error(f"{aptr}/JOINTS_0", f"a joint index is outside the skin's {joints} joints")
    if "indices" in primitive:
        indices = _read_accessor(doc, primitive["indices"], f"{ptr}/indices", ("SCALAR",))[:, 0].astype(np.int64)
    else:
        indices = np.arange(v)
    if np.any(indices < 0) or np.any(indices >= v) or indices.size % 3:
        raise doc.error(f"{ptr}/indices", f"expected whole triangles of vertex indices below {v}")
    total = weights.sum(axis=1, keepdims=True)
    weights = np.where(total > 0, weights / np.where(total > 0, total, 1.0), [[1.0, 0.0, 0.0, 0.0]])
    return positions, indices, vertex_joints, weights
