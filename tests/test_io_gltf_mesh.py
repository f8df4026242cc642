"""The glTF skinned-mesh reader: the Khronos sample characters, random meshes written and read back
(hypothesis), and one-line errors with the JSON pointer of bad data."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.errors import FormatError
from loligo.io import load_clips
from loligo.io.gltf_mesh import read_skinned_mesh


def test_cesium_man_and_the_fox_have_their_meshes_and_skins() -> None:
    man = read_skinned_mesh(DATA / "gltf/cesium_man.gltf")
    assert man.positions.shape == (3273, 3) and len(man.indices) == 14016 and len(man.joint_names) == 19
    fox = read_skinned_mesh(DATA / "gltf/Fox.glb", unit=0.01)
    assert fox.positions.shape == (1728, 3) and len(fox.indices) == 1728  # not indexed
    assert 0.7 < np.ptp(fox.positions[:, 1]) < 0.9  # 79 cm tall in metres
    for mesh, path in ((man, "cesium_man.gltf"), (fox, "Fox.glb")):
        assert np.allclose(mesh.weights.sum(axis=1), 1.0, atol=1e-6)
        assert mesh.joints.min() >= 0 and mesh.joints.max() < len(mesh.joint_names)
        assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-3)  # the fox's are computed
        assert mesh.indices.max() < len(mesh.positions)
        # Every joint is a bone of the animation the same file holds (the renderer binds them by name).
        assert set(mesh.joint_names) <= set(load_clips(DATA / "gltf" / path)[0].skeleton.names)
        assert np.allclose(mesh.inverse_binds[:, 3], [0, 0, 0, 1])  # read as rows: the last row is affine


def test_a_file_without_a_skinned_mesh_has_none() -> None:
    assert read_skinned_mesh(DATA / "gltf/box_animated.gltf") is None


def _write(path: Path, positions: np.ndarray, joints: np.ndarray, weights: np.ndarray, indices: np.ndarray,
           ibm: np.ndarray, **extra: object) -> None:  # fmt: skip
    """A minimal glTF: one node with the mesh and a skin of ``len(ibm)`` joint nodes."""
    blobs = [positions.astype("<f4"), joints.astype("<u2"), weights.astype("<f4"), indices.astype("<u4"),
             ibm.transpose(0, 2, 1).astype("<f4")]  # fmt: skip
    data, views, offset = b"", [], 0
    for blob in blobs:
        raw = blob.tobytes()
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(raw)})
        data += raw
        offset += len(raw)
    accessors = [
        {"bufferView": 0, "componentType": 5126, "count": len(positions), "type": "VEC3"},
        {"bufferView": 1, "componentType": 5123, "count": len(joints), "type": "VEC4"},
        {"bufferView": 2, "componentType": 5126, "count": len(weights), "type": "VEC4"},
        {"bufferView": 3, "componentType": 5125, "count": len(indices), "type": "SCALAR"},
        {"bufferView": 4, "componentType": 5126, "count": len(ibm), "type": "MAT4"},
    ]
    n = len(ibm)
    doc = {
        "asset": {"version": "2.0"},
        "buffers": [
            {"byteLength": len(data), "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}
        ],
        "bufferViews": views,
        "accessors": accessors,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2}, "indices": 3}]}],
        "skins": [{"joints": list(range(1, n + 1)), "inverseBindMatrices": 4}],
        "nodes": [{"mesh": 0, "skin": 0}] + [{"name": f"j{i}"} for i in range(n)],
        **extra,
    }
    path.write_text(json.dumps(doc))


@st.composite
def meshes(draw: st.DrawFn) -> tuple:
    triangles, vertices, joints = draw(st.integers(1, 20)), draw(st.integers(3, 40)), draw(st.integers(1, 6))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    positions = rng.uniform(-2, 2, (vertices, 3)).astype(np.float32)
    joint_ids = rng.integers(0, joints, (vertices, 4))
    weights = rng.uniform(0.0, 1.0, (vertices, 4)).astype(np.float32) + np.float32(0.01)
    indices = rng.integers(0, vertices, 3 * triangles)
    ibm = np.tile(np.eye(4), (joints, 1, 1))
    ibm[:, :3, 3] = rng.uniform(-1, 1, (joints, 3))
    return positions, joint_ids, weights, indices, ibm


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(meshes(), st.sampled_from([1.0, 0.01]))
def test_a_written_mesh_reads_back(tmp_path: Path, mesh: tuple, unit: float) -> None:
    positions, joints, weights, indices, ibm = mesh
    path = tmp_path / "mesh.gltf"
    _write(path, *mesh)
    got = read_skinned_mesh(path, unit)
    assert np.allclose(got.positions, positions * unit, rtol=1e-6)
    assert np.array_equal(got.joints, joints) and np.array_equal(got.indices, indices)
    assert np.allclose(got.weights, weights / weights.sum(axis=1, keepdims=True), atol=1e-6)
    assert np.allclose(got.inverse_binds[:, :3, :3], ibm[:, :3, :3])
    assert np.allclose(got.inverse_binds[:, :3, 3], ibm[:, :3, 3] * unit, atol=1e-6)
    assert got.joint_names == [f"j{i}" for i in range(len(ibm))]


@pytest.mark.parametrize(
    ("change", "where", "message"),
    [
        (lambda j, i: (j + 9, i), "/meshes/0/primitives", "JOINTS_0 value"),
        (lambda j, i: (j, i + 100), "/meshes/0/primitives/0/indices", "is not below the 3 vertices"),
        (lambda j, i: (j, i[:2]), "/meshes/0/primitives/0", "whole triangles"),
    ],
)
def test_bad_mesh_data_names_the_place(tmp_path: Path, change, where: str, message: str) -> None:
    positions = np.eye(3, dtype=np.float32)
    joints, indices = change(np.zeros((3, 4), int), np.arange(3))
    path = tmp_path / "bad.gltf"
    _write(path, positions, joints, np.ones((3, 4)), indices, np.eye(4)[None])
    with pytest.raises(FormatError, match=message) as info:
        read_skinned_mesh(path)
    assert where in str(info.value) and "bad.gltf" in str(info.value)
