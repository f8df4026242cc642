"""Shared test paths: the real data lives in ../shared/data beside the project (never copied in)."""

from __future__ import annotations

from pathlib import Path

from loligo.bench.shared import BVH_UNITS

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
REFERENCE = ROOT.parent / "shared" / "reference"

if not DATA.is_dir():
    raise RuntimeError(f"the shared data folder is missing: expected {DATA} beside the project")

__all__ = ["BVH_UNITS", "DATA", "REFERENCE", "ROOT"]
