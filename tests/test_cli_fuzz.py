"""A CLI fuzz test per reader: hypothesis edits real shared files (numbers swapped for hostile ones, spans cut or
duplicated, bytes overwritten) and runs the real ``loligo`` command on them in a subprocess with an address-space
limit and a timeout. Exit 0 or 2, never a traceback, never over the limit or the time; and what a command
writes reads back (no garbage out)."""

from __future__ import annotations

import re
import resource
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.errors import LoligoError
from loligo.io import load_clip

ADDRESS_SPACE_BYTES = 3 << 30
TIMEOUT_SECONDS = 120

_HOSTILE_NUMBERS = [
    "NaN", "-Infinity", "1e308", "-1e308", "1e999", "5e-324", "0", "-1", "-0", "4294967295", "18446744073709551616",
    "9" * 400, "²", "١٢", "0x10", "1e15", "20000000", "1.5",
]  # fmt: skip
_HOSTILE_TEXT = ["[/x]", "[bold]", '"\\ud800"', "\\udfff", "[[[[[[[[", "}}}", "../", "%2F", "\x00", "{", '"', "\u202e"]
_NUMBER = re.compile(rb"-?[0-9]+(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?")


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE_BYTES, ADDRESS_SPACE_BYTES))


def run_loligo(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "loligo", *args],
        cwd=cwd, capture_output=True, text=True, errors="replace", timeout=TIMEOUT_SECONDS, preexec_fn=_limits,
    )  # fmt: skip


@st.composite
def text_edits(draw: st.DrawFn, data: bytes) -> bytes:
    """1 to 3 edits: a number replaced by a hostile one, hostile text inserted, or a span cut or repeated."""
    numbers = list(_NUMBER.finditer(data))
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["number", "number", "insert", "cut", "repeat"]))
        if kind == "number" and numbers:
            m = numbers[draw(st.integers(0, len(numbers) - 1))]
            data = data[: m.start()] + draw(st.sampled_from(_HOSTILE_NUMBERS)).encode() + data[m.end() :]
            numbers = list(_NUMBER.finditer(data))
            continue
        at = draw(st.integers(0, len(data)))
        if kind == "insert":
            data = data[:at] + draw(st.sampled_from(_HOSTILE_TEXT)).encode() + data[at:]
        else:
            end = min(len(data), at + draw(st.integers(1, 200)))
            data = data[:at] + (data[at:end] * 2 if kind == "repeat" else b"") + data[end:]
        numbers = list(_NUMBER.finditer(data))
    return data


@st.composite
def byte_edits(draw: st.DrawFn, data: bytes) -> bytes:
    """1 to 4 edits of a binary file: a 4-byte field set to an extreme value, bytes flipped, or a cut."""
    data = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, max(len(data) - 4, 0)))
        kind = draw(st.sampled_from(["field", "flip", "cut"]))
        if kind == "field":
            value = draw(st.sampled_from([0, 1, 0x7FFFFFFF, 0xFFFFFFFF, 0x7F800000, 0x7FC00000, 0xFF7FFFFF]))
            data[at : at + 4] = value.to_bytes(4, "little")
        elif kind == "flip":
            data[at] ^= 1 << draw(st.integers(0, 7))
        else:
            data = data[:at]
    return bytes(data)


def check_run(result: subprocess.CompletedProcess[str], *outputs: Path) -> None:
    """Exit 0 or 2; never a traceback; an error is one line; an output written reads back."""
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    assert result.returncode in (0, 2), (result.returncode, result.stderr[-3000:])
    if result.returncode == 2:
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert lines and lines[-1].startswith("error: "), result.stderr[-3000:]
        assert all(not out.exists() for out in outputs if out.suffix != ".lanim"), "a failed run left an output"
        return
    for out in outputs:
        if out.exists() and out.suffix != ".lanim":
            try:
                clip = load_clip(out)
            except LoligoError as exc:
                raise AssertionError(f"loligo wrote a file it cannot read back: {exc}") from None
            assert clip.num_samples >= 1


_FUZZ = settings(
    max_examples=5, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
)

_TEXT_READERS = {
    "bvh": (DATA / "bvh" / "pybvh_bvh_test2.bvh", ".bvh", ["inspect --json", "convert OUT.npz", "compress -o OUT.lanim"]),
    "gltf": (DATA / "gltf" / "box_animated.gltf", ".gltf", ["inspect --json", "convert OUT.bvh"]),
    "acl": (DATA / "acl" / "format_reference.acl.sjson", ".acl.sjson", ["inspect", "convert OUT.bvh"]),
}  # fmt: skip


def fuzz_once(factory: pytest.TempPathFactory, suffix: str, data: bytes, command: str) -> None:
    """Write ``data`` as ``edited<suffix>`` in a new folder and check ``loligo COMMAND`` on it (``OUT`` in the
    command names an output beside it)."""
    folder = factory.mktemp(suffix.strip("."))
    path = folder / f"edited{suffix}"
    path.write_bytes(data)
    words = command.replace("OUT", str(folder / "out")).split()
    args = [words[0], str(path), *words[1:]]
    check_run(run_loligo(*args, cwd=folder), *(Path(a) for a in args if "out." in a))


@pytest.mark.parametrize("reader", sorted(_TEXT_READERS))
def test_edited_text_files_through_the_cli(reader: str, tmp_path_factory: pytest.TempPathFactory) -> None:
    source, suffix, commands = _TEXT_READERS[reader]

    @_FUZZ
    @given(data=text_edits(source.read_bytes()), command=st.sampled_from(commands))
    def run(data: bytes, command: str) -> None:
        fuzz_once(tmp_path_factory, suffix, data, command)

    run()


def test_edited_glb_through_the_cli(tmp_path_factory: pytest.TempPathFactory) -> None:
    source = DATA / "gltf" / "Fox.glb"

    @_FUZZ
    @given(data=byte_edits(source.read_bytes()), command=st.sampled_from(["inspect --json", "convert OUT.npz"]))
    def run(data: bytes, command: str) -> None:
        fuzz_once(tmp_path_factory, ".glb", data, command)

    run()


def test_edited_sjson_syntax_through_the_cli(tmp_path_factory: pytest.TempPathFactory) -> None:
    """SJSON syntax itself (brackets, strings, comments, commas) on a track list."""
    source = DATA / "acl" / "track_list_float3f.acl.sjson"
    syntax = st.sampled_from(["[", "]", "{", "}", ",", "=", ":", '"', '"""', "//", "/*", "*/", "\\", "\n", "true"])

    @_FUZZ
    @given(
        cuts=st.lists(st.tuples(st.integers(0, source.stat().st_size), syntax, st.booleans()), min_size=1, max_size=4)
    )
    def run(cuts: list[tuple[int, str, bool]]) -> None:
        data = source.read_bytes()
        for at, token, replace in cuts:
            data = data[:at] + token.encode() + data[at + (1 if replace else 0) :]
        fuzz_once(tmp_path_factory, ".acl.sjson", data, "inspect --json")

    run()


@pytest.fixture(scope="module")
def lanim(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    folder = tmp_path_factory.mktemp("lanim")
    out = folder / "clip.lanim"
    result = run_loligo("compress", str(DATA / "bvh" / "pybvh_bvh_test2.bvh"), "-o", str(out), cwd=folder)
    assert result.returncode == 0, result.stderr
    return out.read_bytes()


def test_edited_lanim_through_the_cli(lanim: bytes, tmp_path_factory: pytest.TempPathFactory) -> None:
    @_FUZZ
    @given(data=byte_edits(lanim), command=st.sampled_from(["stats", "decompress -o OUT.bvh", "decompress -o OUT.npz"]))
    def run(data: bytes, command: str) -> None:
        fuzz_once(tmp_path_factory, ".lanim", data, command)

    run()
