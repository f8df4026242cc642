"""What the renderer draws for a unit: a model made of instanced, skinned shapes, and the meshes they use.

A skeleton without a mesh (the CMU captures) is drawn as one box per bone, spanning from the bone to each
child in the bind pose: the box is rigid on its bone (one joint, weight 1). A skinned mesh (glTF) is one
instance whose vertices blend up to four joints of its skin palette (world matrix times inverse bind).
Lengths are metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from loligo.anim.skeleton import Skeleton
from loligo.errors import FormatError
from loligo.io.gltf_mesh import SkinnedMesh
from loligo.math.transform import compose_matrices, forward_kinematics

BOX_MESH, GROUND_MESH = 0, 1


@dataclass(frozen=True)
class Material:
    """A material: the back-end's shader ``program`` and whether it blends (translucent: drawn back to front
    after the opaque draws of its layer)."""

    name: str
    program: str
    translucent: bool = False


# Material id = index + 1; 0 is what state commands carry.
MATERIALS = (
    Material("ground", "ground"),
    Material("character", "skinned"),
    Material("ghost", "skinned", translucent=True),
    Material("prop", "skinned"),  # world-space boxes on no unit (Renderer.set_props)
)
MATERIAL_IDS = {m.name: i + 1 for i, m in enumerate(MATERIALS)}


@dataclass
class Geometry:
    """An indexed triangle mesh: ``positions``/``normals (V, 3)`` float32, ``joints (V, 4)`` int (rows of the
    instance's skinning matrices), ``weights (V, 4)`` float32 summing to 1, ``indices (3T,)`` uint32."""

    positions: np.ndarray
    normals: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    indices: np.ndarray

    @classmethod
    def rigid(cls, positions: np.ndarray, normals: np.ndarray, indices: np.ndarray) -> Geometry:
        """A mesh moved by one joint only (row 0 of the instance's matrices)."""
        v = len(positions)
        weights = np.zeros((v, 4), np.float32)
        weights[:, 0] = 1.0
        return cls(positions.astype(np.float32), normals.astype(np.float32), np.zeros((v, 4), np.int32), weights,
                   indices.astype(np.uint32))  # fmt: skip


def box_geometry() -> Geometry:
    """The unit cube ``-0.5 .. 0.5`` with flat-shaded faces (24 vertices, 12 triangles)."""
    positions, normals, indices = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = np.eye(3)[(axis + 1) % 3] * 0.5, np.eye(3)[(axis + 2) % 3] * 0.5  # u x v = n: counter-clockwise
            if sign < 0:
                u = -u
            base = len(positions)
            positions += [n * 0.5 - u - v, n * 0.5 + u - v, n * 0.5 + u + v, n * 0.5 - u + v]
            normals += [n] * 4
            indices += [base, base + 1, base + 2, base, base + 2, base + 3]
    return Geometry.rigid(np.array(positions), np.array(normals), np.array(indices))


def ground_geometry() -> Geometry:
    """A 1 x 1 square on the plane y = 0 facing up (scaled by its instance matrix)."""
    positions = np.array([[-0.5, 0, -0.5], [-0.5, 0, 0.5], [0.5, 0, 0.5], [0.5, 0, -0.5]])
    return Geometry.rigid(positions, np.tile([0.0, 1.0, 0.0], (4, 1)), np.array([0, 1, 2, 0, 2, 3]))


@dataclass
class Model:
    """Instances ``shapes (S, 3, 4)`` of ``mesh``, shape ``s`` riding on bone ``shape_bones[s]`` of the unit
    (skinned: the shape's vertices read the unit's skin palette instead, built from ``joint_bones (J,)`` and
    ``inverse_binds (J, 3, 4)``). ``radius`` bounds the model around its ``centre_bone`` (culling)."""

    mesh: int
    material: int
    shapes: np.ndarray
    shape_bones: np.ndarray
    radius: float
    centre_bone: int = 0
    skinned: bool = False
    joint_bones: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    inverse_binds: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 4), np.float32))


Pose = tuple[np.ndarray, np.ndarray, np.ndarray]  # local rotations (B, 4), translations and scales (B, 3)


def centre_bone(skeleton: Skeleton) -> int:
    """The first bone with more than one child (the pelvis of a humanoid), else the first bone: what the
    character's bounding sphere follows (a root above it may be a placement the body wanders away from)."""
    return next((b for b in range(skeleton.num_bones) if len(skeleton.children(b)) > 1), 0)


def bone_boxes(skeleton: Skeleton, pose: Pose | None = None, material: int = MATERIAL_IDS["character"]) -> Model:
    """One box per parent-to-child segment of ``pose`` (default: the bind pose; a clip's first frame is safer,
    as some files' bind poses do not match their motion), on the parent bone, 30 % of its length across within
    4 .. 11 cm; and a small cube on each leaf bone (hands, feet, head tops). A root with one child is a
    placement, not a body part: no box joins it to its child."""
    rotations, translations, scales = pose or (
        skeleton.bind_rotations,
        skeleton.bind_translations,
        skeleton.bind_scales,
    )
    shapes, bones = [], []
    for b, p in enumerate(skeleton.parents):
        t = np.asarray(translations[b], np.float64)
        length = float(np.linalg.norm(t))
        placement = p >= 0 and skeleton.parents[p] < 0 and len(skeleton.children(p)) == 1
        if p >= 0 and length > 0.01 and not placement:
            shapes.append(_segment_box(t, length, float(np.clip(0.3 * length, 0.04, 0.11))))
            bones.append(p)
    for b in range(skeleton.num_bones):
        if not skeleton.children(b):
            box = np.zeros((3, 4))
            box[:, :3] = np.eye(3) * 0.08
            shapes.append(box)
            bones.append(b)
    centre = centre_bone(skeleton)
    world = forward_kinematics(compose_matrices(np.asarray(rotations), np.asarray(translations), np.asarray(scales)),
                               skeleton.parents)  # fmt: skip
    reach = np.linalg.norm(world[:, :3, 3] - world[centre, :3, 3], axis=1).max() if skeleton.num_bones else 0.0
    return Model(BOX_MESH, material, np.array(shapes, np.float32).reshape(-1, 3, 4),
                 np.array(bones, np.int32), float(reach) * 1.3 + 0.2, centre)  # fmt: skip


def _segment_box(t: np.ndarray, length: float, width: float) -> np.ndarray:
    """The 3x4 matrix taking the unit cube to a box from the origin to ``t``, ``width`` across."""
    x = t / length
    helper = np.array([0.0, 1.0, 0.0]) if abs(x[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    m = np.zeros((3, 4))
    m[:, 0], m[:, 1], m[:, 2], m[:, 3] = x * length, y * width, z * width, t / 2.0
    return m


def skinned_model(
    mesh: SkinnedMesh, skeleton: Skeleton, mesh_id: int, material: int = MATERIAL_IDS["character"]
) -> tuple[Model, Geometry]:
    """The model of a glTF skinned mesh on the bones of ``skeleton`` (its joints found by name) and its geometry
    (to upload as ``mesh_id``)."""
    missing = [n for n in mesh.joint_names if n not in skeleton.names]
    if missing:
        raise FormatError(f"the skin's joint {missing[0]!r} is not a bone of the animation's skeleton")
    joint_bones = np.array([skeleton.index(n) for n in mesh.joint_names], np.int32)
    # The mesh's space is not the skeleton's (ancestors of the joints may turn it): twice its own extent bounds
    # it around any bone of it.
    radius = 2.0 * float(np.linalg.norm(mesh.positions - mesh.positions.mean(axis=0), axis=1).max()) + 0.2
    model = Model(mesh_id, material, np.eye(3, 4, dtype=np.float32)[None], np.zeros(1, np.int32), radius,
                  centre_bone(skeleton),
                  skinned=True, joint_bones=joint_bones, inverse_binds=mesh.inverse_binds[:, :3, :].astype(np.float32))  # fmt: skip
    geometry = Geometry(mesh.positions, mesh.normals, mesh.joints, mesh.weights, mesh.indices)
    return model, geometry
