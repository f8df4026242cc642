"""Shared by the script tests: the shipped clips and a game loop on a script written into a folder."""

from __future__ import annotations

import functools
from pathlib import Path

from loligo.data import compiled_clips
from loligo.script.loop import GameLoop

ROOT = Path(__file__).resolve().parents[1]
CROWD_GAME = ROOT / "examples" / "crowd_game"


@functools.cache
def shipped_clips() -> tuple:
    return tuple(compiled_clips())


def game_loop(path: Path, reports: list | None = None, **options: object) -> GameLoop:
    """A loop on the shipped clips; reported errors are appended to ``reports`` as ``(frame, message)``."""
    report = (lambda frame, message: reports.append((frame, message))) if reports is not None else None
    return GameLoop(path, list(shipped_clips()), report=report, **options)
