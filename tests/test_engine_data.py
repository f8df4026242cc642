"""The shipped clips: real CMU files with their licence note, compressed once and cached by content and version."""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA

import loligo.data
from loligo.data import SHIPPED, cache_dir, compiled_clips
from loligo.errors import LoligoError
from loligo.io import load_clips


def test_shipped_files_are_unmodified_shared_clips_under_2_mb_with_their_licence() -> None:
    folder = files("loligo.data")
    total = 0
    for shipped in SHIPPED:
        data = (folder / shipped.file_name).read_bytes()
        originals = list(DATA.rglob(shipped.file_name))
        assert len(originals) == 1 and originals[0].read_bytes() == data
        total += len(data)
    assert total <= 2_000_000
    note = (folder / "README.md").read_text()
    assert "mocap.cs.cmu.edu" in note and "NSF EIA-0196217" in note and "must not" in note
    assert all(s.file_name in note for s in SHIPPED)
    assert "MIT License" in (folder / "LICENSE_acl-test-data_MIT.txt").read_text()


def test_cache_dir_follows_the_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv("LOLIGO_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "xdg" / "loligo"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache_dir() == Path.home() / ".cache" / "loligo"
    monkeypatch.setenv("LOLIGO_CACHE_DIR", str(tmp_path / "mine"))
    assert cache_dir() == tmp_path / "mine"


def test_first_call_compresses_and_caches_later_calls_load(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[str, int, int]] = []
    clips = compiled_clips(tmp_path, on_compress=lambda *a: calls.append(a))
    assert [c[1:] for c in calls] == [(0, 3), (1, 3), (2, 3), (3, 3)]
    assert [c.name for c in clips] == [s.stem for s in SHIPPED]
    cached = sorted(tmp_path.glob("*.lanim"))
    assert len(cached) == 3 and not list(tmp_path.glob("*.tmp"))
    # The cached clip plays the shipped motion: decoded within the 0.01 cm bound's order of the source.
    source = load_clips(DATA / "acl" / "127_14.acl.sjson")[0]
    decoded = clips[1].decompress()
    assert decoded.num_samples == source.num_samples
    assert np.abs(decoded.positions() - source.positions()).max() < 1e-3

    stamps = {p: p.stat().st_mtime_ns for p in cached}
    calls.clear()
    again = compiled_clips(tmp_path, on_compress=lambda *a: calls.append(a))
    assert calls == [] and {p: p.stat().st_mtime_ns for p in cached} == stamps
    assert [c.to_bytes() for c in again] == [c.to_bytes() for c in clips]

    # A damaged file is compiled again; a new library version uses new files.
    cached[0].write_bytes(cached[0].read_bytes()[:-7])
    compiled_clips(tmp_path, on_compress=lambda *a: calls.append(a))
    assert [c[1:] for c in calls] == [(0, 1), (1, 1)]
    key = loligo.data._cache_key(b"clip")
    assert loligo.data._cache_key(b"clip 2") != key
    monkeypatch.setattr(loligo.data, "__version__", "999.0")
    assert loligo.data._cache_key(b"clip") != key


def test_cache_in_an_unwritable_place_is_one_library_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(LoligoError, match=r"cannot write the compiled clips under .*cache: .*LOLIGO_CACHE_DIR"):
        compiled_clips(blocker / "cache")
    assert os.listdir(tmp_path) == ["file"]
