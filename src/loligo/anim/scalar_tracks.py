"""Uniformly sampled tracks that are not a skeleton: ACL track lists (float1f..float4f, vector4f, qvvf)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from loligo.errors import FormatError

# Components per sample of each track type; a qvvf sample is rotation (x, y, z, w), translation, scale.
TRACK_WIDTHS = {"float1f": 1, "float2f": 2, "float3f": 3, "float4f": 4, "vector4f": 4, "qvvf": 10}


@dataclass(eq=False)
class ScalarTrack:
    """One track: ``samples (S, width)`` float64 values in the file's own units.

    ``precision`` is the error allowed when compressing (None when the file gives none); ``settings`` keeps
    the other per-track fields the file gives (``output_index``, ``parent_index``, ``shell_distance``,
    ``bind_rotation`` ...), as read.
    """

    name: str
    type: str
    samples: np.ndarray
    precision: float | None = None
    settings: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.type not in TRACK_WIDTHS:
            raise FormatError(
                f"track {self.name!r}: unknown type {self.type!r}, expected one of {', '.join(TRACK_WIDTHS)}"
            )
        self.samples = np.asarray(self.samples, dtype=np.float64)
        width = TRACK_WIDTHS[self.type]
        if self.samples.ndim != 2 or self.samples.shape[1] != width:
            raise FormatError(
                f"track {self.name!r} ({self.type}) has samples of shape {self.samples.shape}, expected (S, {width})"
            )
        if not np.all(np.isfinite(self.samples)):
            bad = np.argwhere(~np.isfinite(self.samples))[0]
            raise FormatError(f"track {self.name!r}: sample {bad[0]} component {bad[1]} is not a finite number")

    @property
    def width(self) -> int:
        """Components per sample."""
        return TRACK_WIDTHS[self.type]


@dataclass(eq=False)
class ScalarTrackSet:
    """Tracks that share one sample count and ``sample_rate`` (Hz)."""

    tracks: list[ScalarTrack]
    sample_rate: float
    name: str = ""

    def __post_init__(self) -> None:
        self.sample_rate = float(self.sample_rate)
        if not (np.isfinite(self.sample_rate) and self.sample_rate > 0):
            raise FormatError(f"sample rate must be a positive number, not {self.sample_rate}")
        counts = {t.samples.shape[0] for t in self.tracks}
        if len(counts) > 1:
            raise FormatError(f"tracks have different sample counts: {sorted(counts)}")

    @property
    def names(self) -> list[str]:
        return [t.name for t in self.tracks]

    @property
    def types(self) -> list[str]:
        return [t.type for t in self.tracks]

    @property
    def num_tracks(self) -> int:
        return len(self.tracks)

    @property
    def num_samples(self) -> int:
        return self.tracks[0].samples.shape[0] if self.tracks else 0

    @property
    def duration(self) -> float:
        """Seconds from the first sample to the last."""
        return max(self.num_samples - 1, 0) / self.sample_rate

    @property
    def raw_size(self) -> int:
        """Bytes as float32 values: components per sample x samples, summed over tracks."""
        return 4 * self.num_samples * sum(t.width for t in self.tracks)

    def count_constant(self, tolerance: float = 0.0) -> int:
        """How many tracks keep every component within ``tolerance`` of their first sample."""
        return sum(bool(np.all(np.abs(t.samples - t.samples[:1]) <= tolerance)) for t in self.tracks)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ScalarTrackSet):
            return NotImplemented
        return (
            self.sample_rate == other.sample_rate
            and self.names == other.names
            and self.types == other.types
            and all(np.array_equal(a.samples, b.samples) for a, b in zip(self.tracks, other.tracks, strict=True))
            and [t.precision for t in self.tracks] == [t.precision for t in other.tracks]
        )
