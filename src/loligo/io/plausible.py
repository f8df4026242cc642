"""Is a clip the size of the thing it shows? A skeleton read in the wrong unit is a 23 cm person or a 60 m
fox, and everything computed from it (errors, bounds, shells) is off by the same factor."""

from __future__ import annotations

import math

import numpy as np

from loligo.anim.clip import Clip
from loligo.io.units import describe_unit

# Heights (metres) a rig of people or animals plausibly has, and the smallest rig checked (fewer bones: a
# prop, a box, a door, whose size says nothing).
PLAUSIBLE_HEIGHT = (0.3, 3.0)
MIN_BONES = 8
# Units to suggest, most likely first, and what they are known for.
LIKELY_UNITS = (("0.056444", 0.056444, "CMU-style BVH"), ("cm", 0.01, ""), ("in", 0.0254, ""), ("mm", 0.001, ""),
                ("m", 1.0, ""), ("ft", 0.3048, ""))  # fmt: skip


def clip_height(clip: Clip) -> float:
    """Highest minus lowest joint over the whole clip along y, metres.

    y is up in glTF (by its specification), in BVH by convention and in the shared ACL clips; guessing the up
    axis from the motion fails on clips that travel or lie down.
    """
    with np.errstate(all="ignore"):  # a clip of huge values has no finite height: inf, not a warning
        y = clip.positions()[..., 1]
        return float(y.max() - y.min())


def height_warning(clip: Clip, unit: float, source: str) -> str | None:
    """One line naming the likely units if ``clip`` (read with ``unit`` metres per file unit) is implausibly
    tall or small for a character; None if it looks right or is not a character rig."""
    if clip.num_bones < MIN_BONES:
        return None
    height = clip_height(clip)
    low, high = PLAUSIBLE_HEIGHT
    if low <= height <= high or height == 0.0 or not math.isfinite(height):
        return None
    in_file_units = height / unit
    likely = [
        f"--unit {name} ({what + ': ' if what else ''}{in_file_units * metres:.2g} m)"
        for name, metres, what in LIKELY_UNITS
        if metres != unit and low <= in_file_units * metres <= high
    ]
    hint = f"likely {' or '.join(likely[:2])}" if likely else "check --unit"
    return f"{source}: the skeleton is {height:.3g} m tall read in {describe_unit(unit)}; {hint}"
