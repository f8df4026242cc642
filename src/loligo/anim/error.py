"""The error metric: how far a decoded clip is from its reference, as ACL measures it.

For every bone, three virtual vertices sit at the *shell distance* along the bone's local x, y and z axes.
Both clips are taken to object space through the whole hierarchy; the error of a bone at a sample is the
largest distance between where a vertex lands with the reference and with the candidate. The clip's error
is the maximum over all bones and all reference samples.

Two ways to compose the hierarchy, which agree exactly unless a parent has non-uniform scale:

- ``"matrix"`` (default): full affine 4x4 matrices, what :func:`loligo.math.transform.forward_kinematics`
  and a matrix scene graph show on screen (non-uniform scale shears the children).
- ``"qvv"``: ACL's own composition (rtm ``qvv_mul``): rotations multiply, scales multiply per component in
  the child's frame, and only when a scale is negative does the pair go through a 3x4 matrix. Use it to
  reproduce ACL's published error figures on clips with non-uniform scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loligo.anim.clip import Clip
from loligo.errors import LoligoError
from loligo.math.quat import matrix_to_quat, quat_conj, quat_mul, quat_normalize, quat_rotate
from loligo.math.transform import compose_matrices, forward_kinematics

COMPOSITIONS = ("matrix", "qvv")

# Samples per block of forward kinematics: bounds memory to a few MB per block on any clip length.
_CHUNK = 512


@dataclass
class LocalErrors:
    """Local-space (parent space) errors of every sub-track, the BitSquid post's measure.

    ``rotation (B,)`` largest rotation angle in radians, ``translation (B,)`` largest distance in metres,
    ``scale (B,)`` largest absolute difference of a scale component; each the maximum over all samples.
    """

    rotation: np.ndarray
    translation: np.ndarray
    scale: np.ndarray


@dataclass
class ErrorReport:
    """Object-space error of a candidate clip against a reference, in metres.

    ``errors (S, B)`` holds the error of every bone at every reference sample; ``bone_max (B,)`` its maxima.
    ``local`` is filled when local-space errors were asked for.
    """

    bone_names: list[str]
    times: np.ndarray
    errors: np.ndarray
    shell: np.ndarray
    local: LocalErrors | None = None

    @property
    def bone_max(self) -> np.ndarray:
        """Largest error of every bone over the clip, ``(B,)`` metres."""
        return self.errors.max(axis=0)

    @property
    def max(self) -> float:
        """Largest error over every bone and sample, metres."""
        return float(self.errors.max())

    @property
    def p99(self) -> float:
        """99th percentile over every (sample, bone) error."""
        return float(np.percentile(self.errors, 99.0))

    @property
    def mean(self) -> float:
        """Mean over every (sample, bone) error, metres."""
        return float(self.errors.mean())

    @property
    def worst_bone(self) -> int:
        return int(np.unravel_index(np.argmax(self.errors), self.errors.shape)[1])

    @property
    def worst_bone_name(self) -> str:
        return self.bone_names[self.worst_bone]

    @property
    def worst_sample(self) -> int:
        return int(np.unravel_index(np.argmax(self.errors), self.errors.shape)[0])

    @property
    def worst_time(self) -> float:
        """Time of the worst sample in seconds."""
        return float(self.times[self.worst_sample])

    def bones_worst_first(self) -> list[tuple[int, str, float]]:
        """``(index, name, max error in metres)`` of every bone, largest error first."""
        bone_max = self.bone_max
        order = np.argsort(-bone_max, kind="stable")
        return [(int(b), self.bone_names[b], float(bone_max[b])) for b in order]

    def __repr__(self) -> str:
        return (
            f"ErrorReport(max {self.max * 100:.4g} cm at {self.worst_bone_name!r} sample {self.worst_sample}, "
            f"p99 {self.p99 * 100:.4g} cm, mean {self.mean * 100:.4g} cm; {len(self.bone_names)} bones, "
            f"{self.errors.shape[0]} samples, shell {float(self.shell.max()) * 100:g} cm)"
        )

    def to_dict(self) -> dict:
        """A JSON-ready summary (metres, seconds, radians)."""
        out = {
            "max_error_m": self.max,
            "p99_error_m": self.p99,
            "mean_error_m": self.mean,
            "worst_bone": {"index": self.worst_bone, "name": self.worst_bone_name},
            "worst_sample": {"index": self.worst_sample, "time_s": self.worst_time},
            "samples": int(self.errors.shape[0]),
            "bones": [{"index": b, "name": n, "max_error_m": e} for b, n, e in self.bones_worst_first()],
        }
        if self.local is not None:
            for entry in out["bones"]:
                b = entry["index"]
                entry["local_rotation_rad"] = float(self.local.rotation[b])
                entry["local_translation_m"] = float(self.local.translation[b])
                entry["local_scale"] = float(self.local.scale[b])
        return out


def measure_error(
    reference: Clip,
    candidate: Clip,
    shell: float | np.ndarray = 0.03,
    local: bool = False,
    composition: str = "matrix",
) -> ErrorReport:
    """Object-space error of ``candidate`` against ``reference`` at every reference sample.

    ``shell`` is the virtual vertex distance in metres, one number or one per bone ``(B,)``. The candidate
    must have the same bones (by name, with the same parents; its order may differ). When its sample rate or
    count differs, it is evaluated at the reference's sample times with :meth:`Clip.sample`.
    ``local=True`` adds per-track local-space errors (:class:`LocalErrors`). ``composition`` is ``"matrix"``
    or ``"qvv"`` (see the module docstring).
    """
    if composition not in COMPOSITIONS:
        raise LoligoError(f"unknown composition {composition!r}: expected one of {', '.join(COMPOSITIONS)}")
    vertex_errors = _matrix_vertex_errors if composition == "matrix" else _qvv_vertex_errors
    order = _matching_bones(reference, candidate)
    ref_rot, ref_tr, ref_sc = reference.rotations, reference.translations, reference.scales
    cand_rot, cand_tr, cand_sc = _candidate_at_reference_times(reference, candidate)
    cand_rot, cand_tr, cand_sc = cand_rot[:, order], cand_tr[:, order], cand_sc[:, order]

    b = reference.num_bones
    shell_arr = np.broadcast_to(np.asarray(shell, dtype=np.float64), (b,)).copy()
    if not np.all(np.isfinite(shell_arr)) or np.any(shell_arr < 0.0):
        raise LoligoError(f"shell distance must be a non-negative number of metres, not {shell}")

    parents = reference.skeleton.parents
    errors = np.empty((reference.num_samples, b))
    for start in range(0, reference.num_samples, _CHUNK):
        block = slice(start, start + _CHUNK)
        errors[block] = vertex_errors(
            (ref_rot[block], ref_tr[block], ref_sc[block]), (cand_rot[block], cand_tr[block], cand_sc[block]),
            parents, shell_arr,
        )  # fmt: skip

    local_errors = None
    if local:
        local_errors = LocalErrors(
            rotation=_rotation_angle(ref_rot, cand_rot).max(axis=0),
            translation=np.linalg.norm(ref_tr - cand_tr, axis=-1).max(axis=0),
            scale=np.abs(ref_sc - cand_sc).max(axis=(0, 2)),
        )
    return ErrorReport(
        bone_names=list(reference.skeleton.names),
        times=reference.times(),
        errors=errors,
        shell=shell_arr,
        local=local_errors,
    )


Tracks = tuple[np.ndarray, np.ndarray, np.ndarray]


def _matrix_vertex_errors(ref: Tracks, cand: Tracks, parents: np.ndarray, shell: np.ndarray) -> np.ndarray:
    """Errors ``(S, B)`` with object space from full affine matrices."""
    diff = forward_kinematics(compose_matrices(*ref), parents) - forward_kinematics(compose_matrices(*cand), parents)
    # Vertex k sits at shell * e_k in bone space: it moves by shell * column k of the linear part plus the
    # move of the origin.
    moved = diff[..., :3, :3] * shell[None, :, None, None] + diff[..., :3, 3:4]
    return np.linalg.norm(moved, axis=-2).max(axis=-1)


def _qvv_vertex_errors(ref: Tracks, cand: Tracks, parents: np.ndarray, shell: np.ndarray) -> np.ndarray:
    """Errors ``(S, B)`` with object space composed as ACL does (rtm ``qvv_mul``, ``qvv_mul_point3``)."""
    ref_obj = _qvv_object_space(*ref, parents)
    cand_obj = _qvv_object_space(*cand, parents)
    errors = np.zeros(ref[0].shape[:2])
    for k in range(3):
        vertex = np.zeros((len(shell), 3))
        vertex[:, k] = shell
        moved = [quat_rotate(r, s * vertex) + t for r, t, s in (ref_obj, cand_obj)]
        errors = np.maximum(errors, np.linalg.norm(moved[0] - moved[1], axis=-1))
    return errors


def _qvv_object_space(rot: np.ndarray, tr: np.ndarray, sc: np.ndarray, parents: np.ndarray) -> Tracks:
    """Object-space (rotation, translation, scale) of every bone, parents first, as rtm ``qvv_mul`` composes."""
    rot, tr, sc = rot.copy(), tr.copy(), sc.copy()
    for b, p in enumerate(parents):
        if p < 0:
            continue
        child = (rot[:, b].copy(), tr[:, b].copy(), sc[:, b].copy())
        prot, ptr, psc = rot[:, p], tr[:, p], sc[:, p]
        rot[:, b] = quat_mul(prot, child[0])
        tr[:, b] = quat_rotate(prot, psc * child[1]) + ptr
        sc[:, b] = psc * child[2]
        negative = np.any(np.minimum(psc, child[2]) < 0.0, axis=-1)
        if np.any(negative):
            # rtm's negative-scale path: multiply 3x4 matrices, strip the scale from the axes, give each axis
            # the sign of the combined scale, and read the rotation back.
            m = compose_matrices(prot[negative], ptr[negative], psc[negative]) @ compose_matrices(
                child[0][negative], child[1][negative], child[2][negative]
            )
            lengths = np.linalg.norm(m[:, :3, :3], axis=1, keepdims=True)
            axes = m[:, :3, :3] / np.where(lengths > 0.0, lengths, 1.0)  # a zero scale leaves a zero axis
            axes *= np.where(sc[:, b][negative] < 0.0, -1.0, 1.0)[:, None, :]
            rot[negative, b] = matrix_to_quat(axes)
            tr[negative, b] = m[:, :3, 3]
    return rot, tr, sc


def _rotation_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle in radians between rotations ``a`` and ``b``, accurate for tiny angles.

    ``arccos`` of the dot product (``quat_angle``) cannot resolve angles under about 3e-8 rad, so identical
    clips would show a spurious error; the half-angle from the vector part of the difference can.
    """
    d = quat_mul(quat_conj(quat_normalize(a)), quat_normalize(b))
    return 2.0 * np.arctan2(np.linalg.norm(d[..., :3], axis=-1), np.abs(d[..., 3]))


def _matching_bones(reference: Clip, candidate: Clip) -> np.ndarray:
    """Index into the candidate's bones for every reference bone; the hierarchies must be the same."""
    ref_names = reference.skeleton.names
    cand_names = candidate.skeleton.names
    if sorted(ref_names) != sorted(cand_names):
        missing = sorted(set(ref_names) - set(cand_names))
        extra = sorted(set(cand_names) - set(ref_names))
        raise LoligoError(
            f"the clips have different skeletons: candidate lacks {missing[:5]} and has extra {extra[:5]}"
            if missing or extra
            else "the clips have different skeletons"
        )
    position = {n: i for i, n in enumerate(cand_names)}
    order = np.array([position[n] for n in ref_names], dtype=np.int64)
    for i, p in enumerate(reference.skeleton.parents):
        cp = candidate.skeleton.parents[order[i]]
        ref_parent = ref_names[p] if p >= 0 else None
        cand_parent = cand_names[cp] if cp >= 0 else None
        if ref_parent != cand_parent:
            raise LoligoError(
                f"bone {ref_names[i]!r} has parent {ref_parent!r} in the reference but {cand_parent!r} in the candidate"
            )
    return order


def _candidate_at_reference_times(reference: Clip, candidate: Clip) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The candidate's tracks ``(S, B, 4|3)`` at the reference's sample times."""
    if candidate.sample_rate == reference.sample_rate and candidate.num_samples == reference.num_samples:
        return candidate.rotations, candidate.translations, candidate.scales
    poses = [candidate.sample(t) for t in reference.times()]
    return tuple(np.stack([p[k] for p in poses]) for k in range(3))  # type: ignore[return-value]
