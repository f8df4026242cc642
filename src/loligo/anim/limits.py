"""Limits on the size of a decoded clip, so that a file claiming more than it holds cannot exhaust memory.

A reader allocates what the file's data vouches for; where a file only states a count (a BVH without
channels, an ACL clip whose tracks hold no samples, a glTF key time far away, ``decompress --rate``) the
decoded clip is bounded by :func:`check_clip_size`: at most ``max_bone_samples()`` samples x bones (one
bone sample is a rotation, translation and scale: about 80 bytes as a Clip, a few times that while
compressing; see docs/hostile-input.md) and at most :data:`MAX_SAMPLE_RATE` Hz. ``loligo --max-bone-samples N``
raises the first limit for one run.
"""

from __future__ import annotations

import math

from loligo.errors import FormatError

DEFAULT_MAX_BONE_SAMPLES = 1 << 22
MAX_SAMPLE_RATE = 1_000_000.0
RAISE_HINT = "raise it with `loligo --max-bone-samples N`"

_limit = DEFAULT_MAX_BONE_SAMPLES


def max_bone_samples() -> int:
    return _limit


def set_max_bone_samples(limit: int) -> None:
    """Change the limit for this process (the command line's ``--max-bone-samples``)."""
    global _limit
    if limit < 1:
        raise ValueError(f"the bone-sample limit must be positive, not {limit}")
    _limit = limit


def check_clip_size(samples: float, bones: int, source: str | None = None, where: str | None = None) -> None:
    """Raise FormatError when a clip of ``samples`` x ``bones`` would be over the limit."""
    total = samples * max(bones, 1)
    if not total <= _limit:  # also refuses NaN
        raise FormatError(
            f"{_count(samples)} samples x {bones} bones = {_count(total)} bone samples is over the limit of "
            f"{_limit} ({RAISE_HINT})",
            source,
            where,
        )


def check_sample_rate(rate: float, source: str | None = None, where: str | None = None) -> None:
    """Raise FormatError unless ``rate`` is a finite positive number of Hz up to MAX_SAMPLE_RATE."""
    if not (math.isfinite(rate) and 0.0 < rate <= MAX_SAMPLE_RATE):
        raise FormatError(
            f"expected a sample rate above 0 and at most {MAX_SAMPLE_RATE:g} Hz, not {rate:g}", source, where
        )


def _count(value: float) -> str:
    return str(int(value)) if math.isfinite(value) and value < 1e15 else f"{value:.3g}"
