"""``loligo compress``, ``decompress`` and ``stats``: what a user types and relies on."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
from conftest import DATA
from typer.testing import CliRunner

from loligo.anim.error import measure_error
from loligo.anim.runtime import CompressedClip
from loligo.cli.main import app
from loligo.io import load_clip

ACL = DATA / "acl"
runner = CliRunner()


def run(*args) -> str:
    result = runner.invoke(app, [str(a) for a in args], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return result.stdout  # warnings go to stderr


def run_real(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "loligo", *map(str, args)], capture_output=True, text=True, timeout=300
    )


def test_compress_one_file_writes_a_lanim_and_reports_its_figures_as_json(tmp_path):
    out = tmp_path / "c.lanim"
    line = run("compress", ACL / "127_14.acl.sjson", "-o", out, "--json")
    figures = json.loads(line)
    clip = load_clip(ACL / "127_14.acl.sjson")
    compressed = CompressedClip.load(out)
    assert figures["raw_bytes"] == clip.raw_size
    assert figures["compressed_bytes"] == compressed.sizes()["compressed"]
    assert figures["ratio"] == clip.raw_size / figures["compressed_bytes"]
    assert figures["max_error_cm"] <= 0.01
    assert figures["seconds"] > 0 and figures["p99_error_cm"] <= figures["max_error_cm"]
    assert compressed.source == "127_14.acl.sjson" and compressed.profile == "default"


def test_error_shell_and_unit_options_are_lengths(tmp_path):
    out = tmp_path / "c.lanim"
    figures = json.loads(run("compress", ACL / "76_07.acl.sjson", "-o", out, "--error", "1mm", "--shell", "10cm",
                             "--unit", "cm", "--json"))  # fmt: skip
    compressed = CompressedClip.load(out)
    assert compressed.threshold == 1e-3 and compressed.shell == 0.1
    assert figures["max_error_cm"] <= 0.1


def test_a_folder_compresses_in_parallel_and_a_bad_file_is_reported_while_the_others_go_on(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    for name in ("81_16", "82_01", "93_01"):
        shutil.copy(ACL / f"{name}.acl.sjson", src)
    (src / "broken.acl.sjson").write_text("version = 1\nclip = {")
    result = run_real("compress", src, "--output-dir", tmp_path / "out", "--jobs", "2", "--json")
    assert result.returncode == 2
    rows = [json.loads(line) for line in result.stdout.splitlines()]
    names = ["81_16.acl.sjson", "82_01.acl.sjson", "93_01.acl.sjson", "broken.acl.sjson"]
    assert [r["input"].rsplit("/", 1)[-1] for r in rows] == names
    bad = [r for r in rows if "error" in r]
    assert len(bad) == 1 and "broken.acl.sjson" in bad[0]["error"] and "\n" not in bad[0]["error"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["81_16.lanim", "82_01.lanim", "93_01.lanim"]


def test_decompress_writes_a_clip_at_the_asked_rate_that_matches_the_original(tmp_path):
    lanim = tmp_path / "c.lanim"
    run("compress", ACL / "127_14.acl.sjson", "-o", lanim)
    same = tmp_path / "same.npz"
    run("decompress", lanim, "-o", same)
    clip = load_clip(ACL / "127_14.acl.sjson")
    assert measure_error(clip, load_clip(same)).max <= 1e-4
    double = tmp_path / "double.acl.sjson"
    run("decompress", lanim, "-o", double, "--rate", "48")
    fine = load_clip(double)
    assert fine.sample_rate == 48 and fine.num_samples == 2 * clip.num_samples - 1
    # Every other sample of the 48 Hz clip is a raw sample time.
    np.testing.assert_allclose(fine.translations[::2], load_clip(same).translations, atol=1e-6)


def test_stats_accounts_for_every_byte(tmp_path):
    lanim = tmp_path / "c.lanim"
    run("compress", ACL / "49_15.acl.sjson", "-o", lanim)
    st = json.loads(run("stats", lanim, "--json"))
    b = st["bytes"]
    assert b["total"] == lanim.stat().st_size
    assert b["compressed"] + b["names"] == b["total"]
    stream_parts = sum(t["key_bytes"] + t["segment_record_bytes"] for t in st["by_track_type"].values())
    assert abs(stream_parts - b["stream"]) < 1
    assert st["by_track_type"]["rotation"]["keys"] == st["by_track_type"]["rotation"]["tracks"] * st["samples"]
    assert 0 < st["by_track_type"]["rotation"]["bits_per_key"] < 64
    assert st["jump_frames"] >= 7 and st["jump_frame_share"] < 0.02
    assert sum(st["encodings"].values()) == sum(t["tracks"] for t in st["by_track_type"].values())
    text = run("stats", lanim)
    assert "jump frames" in text and "bits per key" in text


def test_damaged_files_are_one_line_errors_with_exit_code_2(tmp_path):
    lanim = tmp_path / "c.lanim"
    run("compress", ACL / "81_16.acl.sjson", "-o", lanim)
    data = bytearray(lanim.read_bytes())
    data[40] ^= 0xFF
    lanim.write_bytes(bytes(data))
    for args in (
        ("stats", lanim),
        ("decompress", lanim, "-o", tmp_path / "x.npz"),
        ("compress", tmp_path / "none.bvh"),
    ):
        result = run_real(*args)
        assert result.returncode == 2
        assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert not (tmp_path / "x.npz").exists()
