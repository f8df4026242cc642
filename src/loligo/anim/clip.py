"""A uniformly sampled animation clip: local-space tracks of every bone, in metres and seconds."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from loligo.anim.skeleton import Skeleton
from loligo.errors import FormatError
from loligo.math.quat import make_continuous, quat_angle, quat_nlerp, quat_normalize
from loligo.math.transform import compose_matrices, forward_kinematics


class TrackKind(enum.IntEnum):
    """What a sub-track (one bone's rotation, translation or scale) does over the clip."""

    DEFAULT = 0  # identity rotation, zero translation, unit scale at every sample
    CONSTANT = 1  # the same value at every sample
    ANIMATED = 2


SUB_TRACKS = ("rotation", "translation", "scale")


@dataclass
class TrackTable:
    """Classification of every sub-track: ``kinds (B, 3)`` with columns rotation, translation, scale."""

    kinds: np.ndarray

    def count(self, sub_track: str, kind: TrackKind) -> int:
        return int(np.count_nonzero(self.kinds[:, SUB_TRACKS.index(sub_track)] == kind))

    def counts(self) -> dict[str, dict[str, int]]:
        """``{"rotation": {"default": n, "constant": n, "animated": n}, ...}``."""
        return {s: {k.name.lower(): self.count(s, k) for k in TrackKind} for s in SUB_TRACKS}


@dataclass(eq=False)
class Clip:
    """Samples at ``sample_rate`` Hz: ``rotations (S, B, 4)`` unit quaternions (x, y, z, w),
    ``translations (S, B, 3)`` metres, ``scales (S, B, 3)``; all local (parent) space."""

    skeleton: Skeleton
    sample_rate: float
    rotations: np.ndarray
    translations: np.ndarray
    scales: np.ndarray = field(default=None)  # type: ignore[assignment]
    name: str = ""

    def __post_init__(self) -> None:
        self.rotations = np.asarray(self.rotations, dtype=np.float64)
        self.translations = np.asarray(self.translations, dtype=np.float64)
        if self.scales is None:
            self.scales = np.ones(self.translations.shape)
        self.scales = np.asarray(self.scales, dtype=np.float64)
        self.sample_rate = float(self.sample_rate)
        self.validate()

    def validate(self) -> None:
        """Raise :class:`FormatError` for inconsistent shapes, a bad rate, or non-finite values."""
        b = self.skeleton.num_bones
        s = self.rotations.shape[0] if self.rotations.ndim == 3 else -1
        for arr, width, what in ((self.rotations, 4, "rotations"), (self.translations, 3, "translations"),
                                 (self.scales, 3, "scales")):  # fmt: skip
            if arr.shape != (s, b, width):
                raise FormatError(f"{what} have shape {arr.shape}, expected ({max(s, 0)}, {b}, {width})")
            if not np.all(np.isfinite(arr)):
                bad = np.argwhere(~np.isfinite(arr))[0]
                raise FormatError(
                    f"{what} of bone {self.skeleton.names[bad[1]]!r} at sample {bad[0]} is not a finite number"
                )
        if s < 1:
            raise FormatError("a clip needs at least one sample")
        if not (np.isfinite(self.sample_rate) and self.sample_rate > 0):
            raise FormatError(f"sample rate must be a positive number, not {self.sample_rate}")

    def __repr__(self) -> str:
        return (
            f"Clip({self.name!r}: {self.num_bones} bones, {self.num_samples} samples at {self.sample_rate:g} Hz, "
            f"{self.duration:.4g} s, {self.raw_size:,} raw bytes)"
        )

    @property
    def num_samples(self) -> int:
        return self.rotations.shape[0]

    @property
    def num_bones(self) -> int:
        return self.skeleton.num_bones

    @property
    def duration(self) -> float:
        """Seconds from the first sample to the last."""
        return (self.num_samples - 1) / self.sample_rate

    @property
    def raw_size(self) -> int:
        """Bytes as ACL counts them: 10 float32 (rotation, translation, scale) per bone per sample."""
        return 10 * 4 * self.num_bones * self.num_samples

    def times(self) -> np.ndarray:
        """Time of every sample in seconds."""
        return np.arange(self.num_samples) / self.sample_rate

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose at time ``t`` (clamped) by interpolating the two nearest samples: nlerp on the shorter arc
        for rotations, lerp for translations and scales. Returns ``(B, 4), (B, 3), (B, 3)``."""
        x = np.clip(t * self.sample_rate, 0.0, self.num_samples - 1)
        i = min(int(np.floor(x)), self.num_samples - 1)
        j = min(i + 1, self.num_samples - 1)
        u = x - i
        rot = quat_nlerp(self.rotations[i], self.rotations[j], np.full(self.num_bones, u))
        tr = (1.0 - u) * self.translations[i] + u * self.translations[j]
        sc = (1.0 - u) * self.scales[i] + u * self.scales[j]
        return rot, tr, sc

    def local_matrices(self) -> np.ndarray:
        """Local 4x4 matrices ``(S, B, 4, 4)``."""
        return compose_matrices(self.rotations, self.translations, self.scales)

    def to_object_space(self) -> np.ndarray:
        """Object-space 4x4 matrices ``(S, B, 4, 4)`` of every bone at every sample (forward kinematics)."""
        return forward_kinematics(self.local_matrices(), self.skeleton.parents)

    def positions(self) -> np.ndarray:
        """Object-space position of every bone at every sample, ``(S, B, 3)`` metres."""
        return self.to_object_space()[..., :3, 3]

    def classify_tracks(
        self, rotation_tol: float = 1e-5, translation_tol: float = 1e-6, scale_tol: float = 1e-6
    ) -> TrackTable:
        """Classify every sub-track as default, constant or animated.

        Tolerances: radians for rotations, metres for translations, absolute for scales; a sub-track is
        constant when every sample is within the tolerance of the first one.
        """
        rot = make_continuous(quat_normalize(self.rotations), axis=0)
        kinds = np.full((self.num_bones, 3), TrackKind.ANIMATED, dtype=np.int8)
        ident = np.array([0.0, 0.0, 0.0, 1.0])
        rot_default = np.all(quat_angle(rot, ident) <= rotation_tol, axis=0)
        rot_const = np.all(quat_angle(rot, rot[:1]) <= rotation_tol, axis=0)
        tr = self.translations
        tr_default = np.all(np.linalg.norm(tr, axis=-1) <= translation_tol, axis=0)
        tr_const = np.all(np.linalg.norm(tr - tr[:1], axis=-1) <= translation_tol, axis=0)
        sc = self.scales
        sc_default = np.all(np.max(np.abs(sc - 1.0), axis=-1) <= scale_tol, axis=0)
        sc_const = np.all(np.max(np.abs(sc - sc[:1]), axis=-1) <= scale_tol, axis=0)
        for col, (is_default, is_const) in enumerate(
            ((rot_default, rot_const), (tr_default, tr_const), (sc_default, sc_const))
        ):
            kinds[is_const, col] = TrackKind.CONSTANT
            kinds[is_default, col] = TrackKind.DEFAULT
        return TrackTable(kinds)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Clip):
            return NotImplemented
        return (
            self.skeleton == other.skeleton
            and self.sample_rate == other.sample_rate
            and np.array_equal(self.rotations, other.rotations)
            and np.array_equal(self.translations, other.translations)
            and np.array_equal(self.scales, other.scales)
        )
