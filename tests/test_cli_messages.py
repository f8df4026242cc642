"""What the commands and the Python objects say, as a new user reads it: no Python internals, short
summaries, help that reads, a dead engine port named as such."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import numpy as np
from cli_run import loligo
from conftest import DATA
from typer.testing import CliRunner

from loligo.anim.error import measure_error
from loligo.anim.offline import compress
from loligo.cli.main import app
from loligo.io import load_clip
from loligo.io.units import parse_unit

TEST2 = DATA / "bvh" / "pybvh_bvh_test2.bvh"


def test_messages_say_what_a_file_is_and_what_the_cli_can_do_with_it(tmp_path):
    lanim = loligo("stats", DATA / "bvh" / "12_01.bvh", cwd=tmp_path, code=2).stderr.strip()
    assert lanim.endswith("12_01.bvh: offset 0: not a .lanim file: it looks like a BVH file")
    tracks = loligo("compress", DATA / "acl" / "track_list_float3f.acl.sjson", cwd=tmp_path, code=2).stderr.strip()
    assert tracks.endswith("this is an ACL track list, not a clip: loligo inspect shows its tracks; compress, "
                           "convert and diff need a clip")  # fmt: skip
    try:
        parse_unit(np.float64(-1.1))
    except ValueError as exc:
        assert str(exc) == "unit must be a positive number of metres, not -1.1"


def test_packed_clips_and_error_reports_print_as_short_summaries():
    clip = load_clip(TEST2)
    packed = compress(clip, error=1e-3, source="pybvh_bvh_test2.bvh", source_format="bvh", source_unit=0.01)
    report = measure_error(clip, packed.decompress())
    assert repr(clip) == "Clip('pybvh_bvh_test2': 23 bones, 61 samples at 120 Hz, 0.5 s, 56,120 raw bytes)"
    assert str(packed).startswith("CompressedClip('pybvh_bvh_test2' from 'pybvh_bvh_test2.bvh' (bvh, 0.01 m per unit)"
                                  ": 23 bones, 61 samples at 120 Hz, default profile, bound 0.1 cm, ")  # fmt: skip
    assert str(report).startswith("ErrorReport(max ") and "23 bones, 61 samples, shell 3 cm" in str(report)
    assert max(len(repr(x)) for x in (clip, packed, report)) < 250


def test_help_shows_readable_defaults_every_unit_name_and_no_bool_type():
    def help_of(*command: str) -> str:
        result = CliRunner().invoke(app, [*command, "--help"], catch_exceptions=False)
        return " ".join(result.stdout.replace("│", " ").split())

    for command in ("compress", "convert", "decompress", "diff", "inspect", "stats", "demo"):
        text = help_of(command)
        assert "<bool>" not in text and "0.01666" not in text, command
    assert "[default: 1/60 s]" in help_of("demo")
    compress_help = help_of("compress")
    assert "m, cm, mm, dm, in, ft" in compress_help and "[default: 0.01cm]" in compress_help


def test_profile_view_of_a_dead_port_says_the_engine_is_unreachable_and_keeps_retrying(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    proc = subprocess.Popen(
        [sys.executable, "-m", "loligo", "profile", "view", "--connect", f"127.0.0.1:{port}"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
    )  # fmt: skip
    try:
        lines = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not any("(attempt 2)" in line for line in lines):
            lines.append(proc.stderr.readline())
        assert proc.poll() is None  # still running, still trying
    finally:
        proc.kill()
        proc.communicate()
    assert lines[0].strip() == (
        f"the engine at 127.0.0.1:{port} is unreachable (Connection refused); retrying every 0.5 s (attempt 1)"
    )
    assert "(attempt 2)" in lines[-1]
