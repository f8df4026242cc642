"""The package's public face: every name the root exports resolves, and importing it stays light."""

from __future__ import annotations

import subprocess
import sys

import loligo


def test_every_exported_name_resolves() -> None:
    for name in loligo.__all__:
        assert getattr(loligo, name) is not None, name


def test_import_loligo_loads_neither_numpy_nor_numba() -> None:
    code = "import sys, loligo; print('numpy' in sys.modules, 'numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_the_runtime_exports_its_players_and_the_root_gives_the_same_objects() -> None:
    import loligo.anim.runtime as runtime

    assert set(runtime.__all__) == {"BatchPlayer", "CompressedClip", "Playback", "PlaybackJob", "sample_many"}
    for name in ("BatchPlayer", "CompressedClip", "Playback", "sample_many"):
        assert getattr(loligo, name) is getattr(runtime, name), name
