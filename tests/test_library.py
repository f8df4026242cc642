"""`loligo library`: a tree of real clips compressed on Dask distributed (a local cluster, and a real
`dask scheduler` with two `dask worker` processes on 127.0.0.1), killed and resumed, with a bad file in it."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import DATA

import loligo
from loligo.io import format_of, load_clip, unit_of
from loligo.library.catalogue import CATALOGUE_NAME, Catalogue
from loligo.library.run import LOOPBACK_CLI, compress_library, dask_client, plan, verify_library
from loligo.library.tree import Settings

SMALL = ["81_16", "82_01", "76_07", "93_01", "103_01", "140_05"]  # real CMU clips of 2 to 6 samples, 44 bones
BAD = "broken/bad.bvh"
BIN = Path(sys.executable).parent


def make_tree(root: Path, copies: int = 1) -> Path:
    """The small shared clips (``copies`` times, in folders), one glTF with its side file, and a bad BVH."""
    for k in range(copies):
        for name in SMALL:
            dest = root / f"set{k}" / f"{name}.acl.sjson"
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(DATA / "acl" / f"{name}.acl.sjson", dest)
    shutil.copyfile(DATA / "gltf" / "SimpleSkin.gltf", root / "SimpleSkin.gltf")
    (root / BAD).parent.mkdir(parents=True)
    (root / BAD).write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    (root / "notes.txt").write_text("not a clip: ignored")
    return root


def expected_bytes(src: Path, settings: Settings = Settings()) -> dict[str, bytes]:
    """What the public API makes of every good clip of the tree: the library must hold exactly these files."""
    out = {}
    for path in sorted(src.rglob("*")):
        rel = path.relative_to(src).as_posix()
        if path.suffix in (".sjson", ".gltf") and rel != BAD:
            packed = loligo.compress(load_clip(path), error=settings.error_m, shell=settings.shell_m, source=path.name,
                                     source_format=format_of(path), source_unit=unit_of(path))  # fmt: skip
            out[rel + ".lanim"] = packed.to_bytes()
    return out


def tree_bytes(dst: Path) -> dict[str, bytes]:
    return {p.relative_to(dst).as_posix(): p.read_bytes() for p in sorted(dst.rglob("*.lanim"))}


def cli(*args: str | Path, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "loligo", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, **kw)  # fmt: skip


def done_rows(dst: Path) -> int:
    try:
        with sqlite3.connect(f"file:{dst / CATALOGUE_NAME}?mode=ro", uri=True) as conn:
            return conn.execute("SELECT count(*) FROM clips WHERE status = 'done'").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0


def wait_for_rows(dst: Path, n: int, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while done_rows(dst) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no clip recorded in time"
        time.sleep(0.02)


def kill_group(proc: subprocess.Popen) -> None:
    """End a process the test started and everything it started (a cluster's worker processes)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


def test_local_cluster_compresses_records_verifies_and_a_rerun_does_nothing(tmp_path):
    src, dst = make_tree(tmp_path / "src"), tmp_path / "lib"
    job = plan(src, dst, Settings())
    assert job.total == len(SMALL) + 2 and len(job.todo) == job.total
    with dask_client(workers=2) as client:
        info = client.scheduler_info()
        assert info["address"].startswith("tcp://127.0.0.1:") and len(info["workers"]) == 2
        assert all(address.startswith("tcp://127.0.0.1:") for address in info["workers"])
        summary = compress_library(job, client)
        checked = verify_library(dst, client)
    assert (summary.done, summary.failed, summary.lost) == (len(SMALL) + 1, 1, 0)
    assert tree_bytes(dst) == expected_bytes(src)
    assert all(result["ok"] for _, result in checked) and len(checked) == len(SMALL) + 1
    with Catalogue(dst) as cat:
        (failed,) = cat.rows("status = 'failed'")
        good = cat.rows("status = 'done'")
    assert failed.source == BAD and failed.error.startswith(str(src / BAD)) and "\n" not in failed.error
    for row in good:
        assert row.max_error_m <= 1e-4 and row.raw_bytes > row.compressed_bytes > 0 and row.bones > 0
        assert (dst / row.output).stat().st_size == row.file_bytes

    status = subprocess.run([sys.executable, "-m", "loligo", "library", "status", str(dst), "--json"],
                            capture_output=True, text=True, timeout=120)  # fmt: skip
    report = json.loads(status.stdout)
    assert (report["done"], report["failed"], report["failures"][0]["source"]) == (len(SMALL) + 1, 1, BAD)
    assert report["ratio"] > 1 and report["max_error_cm"] <= 0.01

    before = {p: p.stat().st_mtime_ns for p in dst.rglob("*.lanim")}
    rerun = cli("library", "compress", src, dst, "--json")
    out, err = rerun.communicate(timeout=120)
    assert rerun.returncode == 0, err
    assert json.loads(out)["skipped"] == len(SMALL) + 2  # the bad file too: it is still the same bad file
    assert {p: p.stat().st_mtime_ns for p in dst.rglob("*.lanim")} == before


def test_sigint_then_sigkill_of_the_client_lose_only_the_clips_in_flight(tmp_path):
    src, dst = make_tree(tmp_path / "src", copies=4), tmp_path / "lib"
    args = ("library", "compress", src, dst, "--workers", "1")
    first = cli(*args)
    try:
        wait_for_rows(dst, 1, first)
        first.send_signal(signal.SIGINT)
        _, err = first.communicate(timeout=60)
        assert first.returncode == 130 and "rerun the same command" in err
    finally:
        kill_group(first)
    after_sigint = done_rows(dst)
    second = cli(*args)
    try:
        wait_for_rows(dst, after_sigint + 1, second)
        os.kill(second.pid, signal.SIGKILL)  # the client only; its cluster dies with it or is ended below
    finally:
        kill_group(second)
    assert done_rows(dst) < len(SMALL) * 4 + 1, "the run ended before it was killed: nothing was tested"
    third = cli(*args, "--json")
    out, err = third.communicate(timeout=300)
    summary = json.loads(out)
    assert third.returncode == 2 and summary["failed"] == 1, err  # the bad file, recorded once
    assert summary["skipped"] == done_rows(dst) - summary["done"]
    assert not list(dst.rglob("*.tmp"))  # no half-written file where a process died
    assert tree_bytes(dst) == expected_bytes(src)


@pytest.fixture
def dask_cluster(tmp_path):
    """A real `dask scheduler` and two `dask worker` processes on 127.0.0.1: ``(address, worker processes)``."""
    info = tmp_path / "scheduler.json"
    procs = [
        subprocess.Popen(
            [BIN / "dask", "scheduler", *LOOPBACK_CLI, "--port", "0", "--scheduler-file", info],
            start_new_session=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        deadline = time.monotonic() + 60
        while not info.is_file() or not info.read_text().strip():
            assert time.monotonic() < deadline and procs[0].poll() is None, "the scheduler did not start"
            time.sleep(0.05)
        address = json.loads(info.read_text())["address"]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [BIN / "dask", "worker", address, "--nthreads", "1", "--no-nanny", *LOOPBACK_CLI],
                    start_new_session=True,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, procs[1:]
    finally:
        for p in procs:
            kill_group(p)


def test_external_scheduler_finishes_the_tree_when_a_worker_is_killed(tmp_path, dask_cluster):
    address, workers = dask_cluster
    src, dst = make_tree(tmp_path / "src", copies=4), tmp_path / "lib"
    run = cli("library", "compress", src, dst, "--scheduler", address, "--json")
    try:
        wait_for_rows(dst, 1, run)
        os.killpg(workers[0].pid, signal.SIGKILL)
        out, err = run.communicate(timeout=300)
    finally:
        kill_group(run)
    summary = json.loads(out)
    assert (summary["done"], summary["failed"], summary["lost"]) == (len(SMALL) * 4 + 1, 1, 0), err
    assert tree_bytes(dst) == expected_bytes(src)
    verify = subprocess.run([sys.executable, "-m", "loligo", "library", "verify", str(dst), "--scheduler", address],
                            capture_output=True, text=True, timeout=300)  # fmt: skip
    assert verify.returncode == 0, verify.stderr
    assert f"{len(SMALL) * 4 + 1} of {len(SMALL) * 4 + 1} files verified" in verify.stdout


def test_unreachable_scheduler_and_missing_library_give_one_line(tmp_path):
    run = cli("library", "compress", make_tree(tmp_path / "src"), tmp_path / "lib", "--scheduler", "tcp://127.0.0.1:9")
    _, err = run.communicate(timeout=120)
    assert run.returncode == 2 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err
    assert "Traceback" not in err
    status = subprocess.run([sys.executable, "-m", "loligo", "library", "status", str(tmp_path / "none")],
                            capture_output=True, text=True, timeout=120)  # fmt: skip
    assert status.returncode == 2 and "no catalogue here" in status.stderr and "Traceback" not in status.stderr
