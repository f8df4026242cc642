"""The catalogue of a compressed library: one SQLite file (WAL mode) with a row per source clip.

Only the client process that runs ``loligo library compress`` writes it (the workers return their results), one
transaction per clip, after the clip's ``.lanim`` file has been written and renamed into place: a row that says
``done`` always names a complete file. Readers (``status``, ``verify``, ``PoseDataset``) may open it while a run
is writing. The schema carries a version (SQLite's ``user_version``); :data:`MIGRATIONS` brings an older file
up to date when it is opened, in one transaction.
"""

from __future__ import annotations

import os
import sqlite3
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

from loligo.errors import LoligoError

CATALOGUE_NAME = "catalogue.sqlite3"

# Step i brings a file of schema version i to version i + 1. Never edit a shipped step: add one.
MIGRATIONS: tuple[str, ...] = (
    """
    CREATE TABLE clips (
        source TEXT PRIMARY KEY,         -- path below the source root, '/' separated
        source_bytes INTEGER NOT NULL,
        sha256 TEXT NOT NULL,            -- of the source file
        settings TEXT NOT NULL,          -- canonical JSON of the compression settings
        output TEXT,                     -- path below the library root
        raw_bytes INTEGER,               -- 10 float32 per bone per sample, as ACL counts
        compressed_bytes INTEGER,        -- the .lanim without names and bind pose
        max_error_m REAL,
        p99_error_m REAL,
        seconds REAL,                    -- load + compress + verify on the worker
        status TEXT NOT NULL CHECK (status IN ('done', 'failed')),
        error TEXT,                      -- one line, for failed clips
        bones INTEGER,
        samples INTEGER,
        rate REAL                        -- Hz
    );
    CREATE INDEX clips_status ON clips (status);
    CREATE INDEX clips_sha256 ON clips (sha256);
    CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);  -- source_root, ...
    """,
    """
    ALTER TABLE clips ADD COLUMN file_bytes INTEGER;     -- the whole .lanim file
    ALTER TABLE clips ADD COLUMN duration_s REAL;
    ALTER TABLE clips ADD COLUMN format TEXT;            -- bvh, gltf, acl, npz
    UPDATE clips SET duration_s = (samples - 1) / rate WHERE rate > 0;
    UPDATE clips SET format = CASE
        WHEN lower(source) LIKE '%.bvh' THEN 'bvh'
        WHEN lower(source) LIKE '%.acl.sjson' THEN 'acl'
        WHEN lower(source) LIKE '%.npz' THEN 'npz'
        ELSE 'gltf' END;
    CREATE INDEX clips_duration ON clips (duration_s);
    CREATE INDEX clips_max_error ON clips (max_error_m);
    """,
)
SCHEMA_VERSION = len(MIGRATIONS)

COLUMNS = (
    "source", "source_bytes", "sha256", "settings", "output", "raw_bytes", "compressed_bytes", "file_bytes",
    "max_error_m", "p99_error_m", "seconds", "status", "error", "bones", "samples", "rate", "duration_s", "format",
)  # fmt: skip


class CatalogueError(LoligoError):
    """The catalogue file is missing, damaged, or from a newer loligo."""


@dataclass(frozen=True)
class ClipRecord:
    """One catalogue row; lengths in metres, times in seconds, sizes in bytes."""

    source: str
    source_bytes: int
    sha256: str
    settings: str
    status: str
    output: str | None = None
    raw_bytes: int | None = None
    compressed_bytes: int | None = None
    file_bytes: int | None = None
    max_error_m: float | None = None
    p99_error_m: float | None = None
    seconds: float | None = None
    error: str | None = None
    bones: int | None = None
    samples: int | None = None
    rate: float | None = None
    duration_s: float | None = None
    format: str | None = None


def migrate(conn: sqlite3.Connection, target: int = SCHEMA_VERSION) -> int:
    """Apply the migrations from the file's version up to ``target`` in one transaction; the new version."""
    version = conn.execute("PRAGMA user_version").fetchone()[0]
    if version > SCHEMA_VERSION:
        raise CatalogueError(f"schema version {version} is newer than this loligo's ({SCHEMA_VERSION}): upgrade loligo")
    if version >= target:
        return version
    conn.execute("BEGIN IMMEDIATE")
    try:
        for step in MIGRATIONS[version:target]:
            for statement in _statements(step):
                conn.execute(statement)
        conn.execute(f"PRAGMA user_version = {int(target)}")
        conn.execute("COMMIT")
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    return target


def _statements(script: str) -> Iterator[str]:
    # executescript() would commit the open transaction; run each statement inside ours instead.
    lines = [line.split("--")[0] for line in script.splitlines()]
    for statement in "\n".join(lines).split(";"):
        if statement.strip():
            yield statement


class Catalogue:
    """The catalogue of the library at ``root`` (the file ``root/catalogue.sqlite3``)."""

    def __init__(self, root: str | os.PathLike[str], create: bool = False) -> None:
        self.root = Path(root)
        self.path = self.root / CATALOGUE_NAME
        if not self.path.is_file():
            if not create:
                raise CatalogueError(f"{self.path}: no catalogue here: run `loligo library compress SRC {root}` first")
            self.root.mkdir(parents=True, exist_ok=True)
        try:
            # isolation_level=None: transactions are explicit (BEGIN ... COMMIT), one per clip.
            self.conn = sqlite3.connect(self.path, isolation_level=None, timeout=30.0)
            self.conn.row_factory = sqlite3.Row
            self.conn.execute("PRAGMA journal_mode = WAL")
            # NORMAL in WAL mode: a power cut may lose the last commits, never leave the file inconsistent.
            self.conn.execute("PRAGMA synchronous = NORMAL")
            migrate(self.conn)
        except sqlite3.DatabaseError as exc:
            raise CatalogueError(f"{self.path}: not a loligo catalogue ({exc})") from None

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> Catalogue:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def record(self, rec: ClipRecord) -> None:
        """Insert or replace the row of ``rec.source`` in one transaction."""
        values = {c: getattr(rec, c) for c in COLUMNS}
        placeholders = ", ".join(f":{c}" for c in COLUMNS)
        with self.conn:  # commits, or rolls back on error
            self.conn.execute("BEGIN IMMEDIATE")
            self.conn.execute(f"INSERT OR REPLACE INTO clips ({', '.join(COLUMNS)}) VALUES ({placeholders})", values)

    def prior_keys(self) -> dict[str, tuple[str, str, str, str | None]]:
        """``source -> (status, sha256, settings, output)`` of every clip recorded."""
        rows = self.conn.execute("SELECT source, status, sha256, settings, output FROM clips")
        return {r["source"]: (r["status"], r["sha256"], r["settings"], r["output"]) for r in rows}

    def rows(self, where: str | None = None, params: Mapping[str, object] | tuple = (), order: str = "source",
             limit: int | None = None) -> list[ClipRecord]:  # fmt: skip
        """Rows matching an SQL ``WHERE`` expression over the columns (all without one), sorted by ``order``."""
        sql = f"SELECT {', '.join(COLUMNS)} FROM clips"
        if where:
            sql += f" WHERE {where}"
        sql += f" ORDER BY {order}" + ("" if limit is None else f" LIMIT {int(limit)}")
        try:
            cursor = self.conn.execute(sql, params)
        except sqlite3.Error as exc:
            raise CatalogueError(f"{self.path}: bad filter {where!r}: {exc}") from None
        return [ClipRecord(**dict(r)) for r in cursor]

    def totals(self) -> dict[str, dict[str, float]]:
        """Per status: ``clips``, ``source_bytes``, ``raw_bytes``, ``compressed_bytes``, ``file_bytes``,
        ``seconds``, ``max_error_m``."""
        rows = self.conn.execute(
            "SELECT status, count(*) AS clips, total(source_bytes) AS source_bytes, total(raw_bytes) AS raw_bytes,"
            " total(compressed_bytes) AS compressed_bytes, total(file_bytes) AS file_bytes, total(seconds) AS seconds,"
            " max(max_error_m) AS max_error_m FROM clips GROUP BY status"
        )
        return {d.pop("status"): d for d in map(dict, rows)}

    def set_meta(self, key: str, value: str) -> None:
        with self.conn:
            self.conn.execute("BEGIN IMMEDIATE")
            self.conn.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, value))

    def meta(self, key: str) -> str | None:
        row = self.conn.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else row["value"]

    @property
    def version(self) -> int:
        return self.conn.execute("PRAGMA user_version").fetchone()[0]
