"""Shared test paths: the real data lives in ../shared/data beside the project (never copied in)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# Numba counts its runtime's allocations only when this is set before it loads (the allocation tests read them).
os.environ.setdefault("NUMBA_NRT_STATS", "1")

from loligo.bench.shared import BVH_UNITS

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
REFERENCE = ROOT.parent / "shared" / "reference"

if not DATA.is_dir():
    raise RuntimeError(f"the shared data folder is missing: expected {DATA} beside the project")


@pytest.fixture(scope="module")
def env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The environment of a user whose cache already holds the compiled clips (compiled once per test module)."""
    from loligo.data import compiled_clips  # here: collecting the other tests needs no NumPy

    cache = tmp_path_factory.mktemp("cache")
    compiled_clips(cache)
    return {**os.environ, "LOLIGO_CACHE_DIR": str(cache), "COLUMNS": "120"}


__all__ = ["BVH_UNITS", "DATA", "REFERENCE", "ROOT"]
