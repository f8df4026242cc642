"""Where the benchmarks find the project's shared data, and the units of its files.

The data lives beside the project checkout (``../shared``), never inside the package. ``LOLIGO_SHARED``
overrides the place (for an installed package run outside a checkout).
"""

from __future__ import annotations

import os
from pathlib import Path

from loligo.errors import LoligoError

# Metres per file unit of the shared BVH files (``../shared/data/README.md``); ACL's reference figures were
# measured on the same conversions.
BVH_UNITS = {
    "01_01": 0.056444,
    "12_01": 0.056444,
    "bvhpython_test_mocapbank": 0.01,
    "ofxbvh_vicon_daito": 0.01,
    "pybvh_bvh_test1": 0.056444,
    "pybvh_bvh_test2": 0.01,
    "pybvh_bvh_test3_fingers": 0.1,
    "pymo_AV_8Walk_Meredith_HVHA_Rep1": 0.0254,
}


def shared_dir() -> Path:
    """The shared folder: ``$LOLIGO_SHARED``, else ``../shared`` beside the checkout or the working directory."""
    env = os.environ.get("LOLIGO_SHARED")
    candidates = [Path(env)] if env else []
    candidates += [Path(__file__).resolve().parents[3].parent / "shared", Path.cwd().resolve().parent / "shared"]
    for c in candidates:
        if (c / "data").is_dir():
            return c
    raise LoligoError(
        "the shared data folder is missing: expected ../shared/data beside the project (or set LOLIGO_SHARED)"
    )
