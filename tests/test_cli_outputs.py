"""Where outputs land, as a new user meets it: the folder or file asked for, the permissions a plain open()
gives, nothing replaced without --force, every animation of a glTF file, many inputs at once."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

from cli_run import loligo
from conftest import DATA

from loligo.anim.runtime import CompressedClip
from loligo.io import load_clip
from loligo.io.atomic import atomic_write

TEST2 = DATA / "bvh" / "pybvh_bvh_test2.bvh"
ACL = DATA / "acl" / "82_01.acl.sjson"
FOX = DATA / "gltf" / "Fox.glb"


def _mode(path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_outputs_get_the_mode_of_a_plain_open_and_keep_the_mode_of_the_file_they_replace(tmp_path):
    script = (
        "import os, sys; os.umask(0o027); from loligo.cli.main import main; sys.argv = ['loligo'] + sys.argv[1:]; "
        "main()"
    )
    for out in ("a.bvh", "a.acl.sjson", "a.npz"):
        subprocess.run([sys.executable, "-c", script, "convert", TEST2, "-o", out], cwd=tmp_path, check=True,
                       capture_output=True)  # fmt: skip
        assert _mode(tmp_path / out) == 0o640, out
    (tmp_path / "a.bvh").chmod(0o604)
    loligo("convert", TEST2, "-o", "a.bvh", "--force", cwd=tmp_path)
    assert _mode(tmp_path / "a.bvh") == 0o604
    # The one helper every writer goes through (.lanim, clips, traces, the demo cache).
    old = os.umask(0o022)
    try:
        with atomic_write(tmp_path / "trace.json") as f:
            f.write("{}")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "trace.json") == 0o644


def test_dash_o_is_a_folder_only_when_it_says_so_and_one_file_takes_one_input(tmp_path):
    done = loligo("convert", TEST2, ACL, "-o", "both.npz", cwd=tmp_path, code=2)
    assert "names one file but there are 2 inputs" in done.stderr and not (tmp_path / "both.npz").exists()
    loligo("convert", TEST2, "-o", "newdir/", "--to", "npz", cwd=tmp_path)
    assert (tmp_path / "newdir" / "pybvh_bvh_test2.npz").is_file()
    loligo("convert", TEST2, ACL, "--output-dir", "explicit", "--to", "bvh", cwd=tmp_path)
    assert sorted(p.name for p in (tmp_path / "explicit").iterdir()) == ["82_01.bvh", "pybvh_bvh_test2.bvh"]
    loligo("convert", ACL, "-o", "newdir", "--to", "npz", cwd=tmp_path)  # an existing folder is a folder
    assert (tmp_path / "newdir" / "82_01.npz").is_file()


def test_outputs_go_to_the_current_folder_and_an_existing_file_is_never_replaced_without_force(tmp_path):
    src, work = tmp_path / "data", tmp_path / "work"
    src.mkdir()
    work.mkdir()
    (src / "t.bvh").write_bytes(TEST2.read_bytes())
    loligo("compress", src / "t.bvh", "--error", "1mm", cwd=work)
    assert [p.name for p in src.iterdir()] == ["t.bvh"] and (work / "t.lanim").is_file()
    before = (work / "t.lanim").read_bytes()
    done = loligo("compress", src / "t.bvh", "--error", "1cm", cwd=work, code=2)
    assert done.stderr.strip() == "error: t.lanim: exists; use --force to replace it"
    assert (work / "t.lanim").read_bytes() == before
    loligo("compress", src / "t.bvh", "--error", "1cm", "--force", cwd=work)
    assert CompressedClip.load(work / "t.lanim").threshold == 0.01


def test_every_animation_of_a_gltf_file_unless_one_is_picked(tmp_path):
    written = loligo("convert", FOX, "--to", "npz", "-o", "fox/", cwd=tmp_path).stdout
    assert sorted(p.name for p in (tmp_path / "fox").iterdir()) == ["Fox-Run.npz", "Fox-Survey.npz", "Fox-Walk.npz"]
    assert written.count("wrote ") == 3
    done = loligo("convert", FOX, "-o", "fox.npz", cwd=tmp_path, code=2)
    assert "holds 3 animations (Survey, Walk, Run)" in done.stderr and "--clip" in done.stderr
    loligo("convert", FOX, "-o", "walk.npz", "--clip", "Walk", cwd=tmp_path)
    loligo("convert", FOX, "-o", "run.npz", "--clip", "2", cwd=tmp_path)
    assert load_clip(tmp_path / "walk.npz").num_samples == 22 and load_clip(tmp_path / "run.npz").num_samples == 36
    loligo("compress", FOX, "--clip", "Walk", "--output-dir", "packed", "--unit", "cm", cwd=tmp_path)
    assert [p.name for p in (tmp_path / "packed").iterdir()] == ["Fox-Walk.lanim"]
    assert CompressedClip.load(tmp_path / "packed" / "Fox-Walk.lanim").name == "Walk"


def test_convert_and_decompress_take_many_files_and_folders(tmp_path):
    (tmp_path / "in" / "a").mkdir(parents=True)
    (tmp_path / "in" / "a" / "x.bvh").write_bytes(TEST2.read_bytes())
    (tmp_path / "in" / "y.acl.sjson").write_bytes(ACL.read_bytes())
    flat = loligo("convert", "in", "--to", "npz", "--output-dir", "flat", cwd=tmp_path).stdout
    assert [p.name for p in (tmp_path / "flat").iterdir()] == ["y.npz"] and "wrote flat/y.npz" in flat
    quiet = loligo("convert", "in", "-r", "--to", "npz", "--output-dir", "deep", "--quiet", cwd=tmp_path)
    assert quiet.stdout == quiet.stderr == ""
    assert (tmp_path / "deep" / "a" / "x.npz").is_file() and (tmp_path / "deep" / "y.npz").is_file()
    loligo("convert", "in", "-r", "--to", "lanim", cwd=tmp_path, code=2)
    loligo("compress", "deep", "-r", "--output-dir", "packed", "--error", "1cm", "--quiet", cwd=tmp_path)
    loligo("decompress", "packed", "-r", "--output-dir", "back", "-q", cwd=tmp_path)
    assert (tmp_path / "back" / "a" / "x.npz").is_file() and (tmp_path / "back" / "y.npz").is_file()


def test_inspect_and_diff_read_a_lanim_directly(tmp_path):
    loligo("convert", ACL, "-o", "c.npz", cwd=tmp_path)
    loligo("compress", "c.npz", "--error", "1mm", "-o", "c.lanim", cwd=tmp_path)
    import json

    summary = json.loads(loligo("inspect", "c.lanim", "--json", cwd=tmp_path).stdout)
    assert summary["format"] == "lanim" and summary["clips"][0]["bones"] == load_clip(ACL).num_bones
    report = json.loads(loligo("diff", ACL, "c.lanim", "--json", cwd=tmp_path).stdout)
    assert report["max_error_m"] <= 1e-3
