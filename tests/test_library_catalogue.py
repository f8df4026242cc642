"""The library's SQLite catalogue: schema migrations, transactional rows, filters, clear errors."""

from __future__ import annotations

import sqlite3

import pytest

from loligo.library.catalogue import CATALOGUE_NAME, SCHEMA_VERSION, Catalogue, CatalogueError, ClipRecord, migrate


def _row(source: str, **kw) -> ClipRecord:
    base = {"source_bytes": 10, "sha256": "ab" * 32, "settings": "{}", "status": "done", "output": source + ".lanim",
            "bones": 3, "samples": 31, "rate": 30.0, "duration_s": 1.0, "format": "bvh", "max_error_m": 1e-5}  # fmt: skip
    return ClipRecord(source=source, **{**base, **kw})


def test_a_version_1_catalogue_is_migrated_keeping_its_rows(tmp_path):
    conn = sqlite3.connect(tmp_path / CATALOGUE_NAME, isolation_level=None)
    assert migrate(conn, target=1) == 1
    conn.execute(
        "INSERT INTO clips (source, source_bytes, sha256, settings, output, status, samples, rate) "
        "VALUES ('a/walk.bvh', 5, 'x', '{}', 'a/walk.bvh.lanim', 'done', 61, 30.0)"
    )
    conn.close()
    with Catalogue(tmp_path) as cat:
        assert cat.version == SCHEMA_VERSION
        (row,) = cat.rows()
        assert (row.source, row.format, row.duration_s) == ("a/walk.bvh", "bvh", pytest.approx(2.0))
        # The indexes of the newest schema are there.
        names = {r[0] for r in cat.conn.execute("SELECT name FROM sqlite_master WHERE type = 'index'")}
        assert {"clips_status", "clips_sha256", "clips_duration", "clips_max_error"} <= names
        assert cat.conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_a_catalogue_from_a_newer_loligo_is_refused(tmp_path):
    Catalogue(tmp_path, create=True).close()
    conn = sqlite3.connect(tmp_path / CATALOGUE_NAME)
    conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    conn.close()
    with pytest.raises(CatalogueError, match="newer than this loligo"):
        Catalogue(tmp_path)


def test_missing_and_damaged_catalogues_give_one_line(tmp_path):
    with pytest.raises(CatalogueError, match="no catalogue here"):
        Catalogue(tmp_path / "nothing")
    (tmp_path / CATALOGUE_NAME).write_bytes(b"not a database at all" * 100)
    with pytest.raises(CatalogueError, match="not a loligo catalogue"):
        Catalogue(tmp_path)


def test_rows_are_replaced_per_source_and_filtered_by_sql(tmp_path):
    with Catalogue(tmp_path, create=True) as cat:
        cat.record(_row("b.bvh", status="failed", output=None, error="b.bvh: line 1: expected HIERARCHY"))
        cat.record(_row("a.bvh", duration_s=3.0))
        cat.record(_row("b.bvh", duration_s=0.5))  # the rerun that worked replaces the failure
        assert [r.source for r in cat.rows()] == ["a.bvh", "b.bvh"]
        assert [r.source for r in cat.rows("duration_s > :d", {"d": 1.0})] == ["a.bvh"]
        assert cat.totals()["done"]["clips"] == 2 and "failed" not in cat.totals()
        with pytest.raises(CatalogueError, match="bad filter"):
            cat.rows("no_such_column = 1")


def test_a_row_that_fails_to_write_leaves_the_previous_one(tmp_path):
    with Catalogue(tmp_path, create=True) as cat:
        cat.record(_row("a.bvh"))
        with pytest.raises(sqlite3.IntegrityError):
            cat.record(_row("a.bvh", status="half-written"))  # the CHECK constraint rolls the transaction back
        assert [r.status for r in cat.rows()] == ["done"]
