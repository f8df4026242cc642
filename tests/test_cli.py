"""The `loligo` command itself: the entry point a user types, as a real subprocess."""

from __future__ import annotations

import subprocess
import sys

import loligo

COMMANDS = ["inspect", "convert", "diff", "compress", "decompress", "stats", "bench", "profile", "view"]


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "loligo", *args], capture_output=True, text=True, timeout=120)


def test_help_lists_every_command() -> None:
    out = _run("--help")
    assert out.returncode == 0, out.stderr
    for name in COMMANDS:
        assert name in out.stdout, f"{name} missing from --help"


def test_version() -> None:
    out = _run("--version")
    assert out.returncode == 0
    assert out.stdout.strip() == f"loligo {loligo.__version__}"


def test_an_unknown_command_is_a_usage_error() -> None:
    out = _run("no-such-command")
    assert out.returncode == 2
    assert "No such command" in out.stderr
    assert "Traceback" not in out.stderr


def test_a_missing_file_is_one_line_with_exit_code_2() -> None:
    out = _run("inspect", "no/such/file.bvh")
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "no/such/file.bvh" in lines[0]
