"""The real ``loligo`` command, run as a user runs it: a new process in a folder of the test's own."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def loligo(*args: object, cwd: Path, code: int | None = 0, stdin: str | None = None) -> subprocess.CompletedProcess:
    """Run ``loligo ARGS`` in ``cwd``; check the exit code (unless ``code`` is None)."""
    done = subprocess.run(
        [sys.executable, "-m", "loligo", *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=600,
        input=stdin,
    )  # fmt: skip
    if code is not None:
        assert done.returncode == code, f"exit {done.returncode}\n{done.stdout}\n{done.stderr}"
    return done
