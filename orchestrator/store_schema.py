"""The results store's schema, its version, and the migrations that bring an older store up to it.

A store carries its schema version in SQLite's ``PRAGMA user_version``. A writer migrates the file it
opens, in one transaction; a reader of an older store migrates an in-memory copy (a reader never writes)
and a store from a newer version of this code is refused by name. Each migration is one function from
version ``n`` to ``n + 1``; the code that reads a store only ever sees the current schema.

    0  any store written before the schema was versioned (it may lack the sweeps, sweep_trials and
       diagnostics tables, which came one at a time)
    1  every table present, and sweep membership recorded: a store whose sweep_trials is empty gets one
       row per trial, its registering sweep (what readers assumed of such stores before)
    2  ``trials.provenance``: what produced each finished trial (code version, package set, assets);
       trials finished before it have NULL
"""

from __future__ import annotations

import sqlite3

SCHEMA_VERSION = 2

TABLES = """
CREATE TABLE IF NOT EXISTS trials (
    trial_id    TEXT PRIMARY KEY,
    sweep       TEXT NOT NULL,  -- the sweep that first registered it (provenance; membership: sweep_trials)
    spec        TEXT NOT NULL,
    status      TEXT NOT NULL CHECK (status IN ('pending', 'running', 'ok', 'failed')),
    attempts    INTEGER NOT NULL DEFAULT 0,
    result      TEXT,
    error       TEXT,
    worker      TEXT,
    created_at  REAL NOT NULL,
    updated_at  REAL NOT NULL,
    finished_at REAL
);
CREATE INDEX IF NOT EXISTS trials_status ON trials (status);
CREATE TABLE IF NOT EXISTS sweeps (
    name        TEXT PRIMARY KEY,
    study       TEXT,
    config      TEXT NOT NULL,
    updated_at  REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS sweep_trials (
    sweep       TEXT NOT NULL,
    trial_id    TEXT NOT NULL,
    PRIMARY KEY (sweep, trial_id)
);
CREATE TABLE IF NOT EXISTS diagnostics (
    key         TEXT PRIMARY KEY,
    kind        TEXT NOT NULL,
    result      TEXT NOT NULL,
    updated_at  REAL NOT NULL
);
"""


class SchemaError(ValueError):
    """A store written by a newer version of this code than the one reading it."""


def _statements(script: str) -> list[str]:
    """``script`` split into whole statements (a ``;`` inside a comment does not end one)."""
    out, buf = [], ""
    for line in script.splitlines(keepends=True):
        buf += line
        if sqlite3.complete_statement(buf):
            out.append(buf)
            buf = ""
    return out


def _to_1(db: sqlite3.Connection) -> None:
    for statement in _statements(TABLES):  # not executescript: it would commit the migration's transaction
        db.execute(statement)
    if db.execute("SELECT 1 FROM sweep_trials LIMIT 1").fetchone() is None:
        db.execute("INSERT OR IGNORE INTO sweep_trials (sweep, trial_id) SELECT sweep, trial_id FROM trials")


def _to_2(db: sqlite3.Connection) -> None:
    db.execute("ALTER TABLE trials ADD COLUMN provenance TEXT")


MIGRATIONS = (_to_1, _to_2)  # MIGRATIONS[n] takes a store from version n to n + 1
assert len(MIGRATIONS) == SCHEMA_VERSION


def version(db: sqlite3.Connection) -> int:
    return db.execute("PRAGMA user_version").fetchone()[0]


def check_readable(db: sqlite3.Connection, where) -> int:
    """The store's version; SchemaError for one newer than this code."""
    found = version(db)
    if found > SCHEMA_VERSION:
        raise SchemaError(f"results store {where} has schema version {found}, newer than this code's "
                          f"({SCHEMA_VERSION}): read it with the version of this project that wrote it, or update")
    return found


def migrate(db: sqlite3.Connection, where) -> int:
    """Bring ``db`` (an autocommit connection) to SCHEMA_VERSION in one transaction; returns the version it
    had (0 for a new file)."""
    found = check_readable(db, where)
    if found == SCHEMA_VERSION:
        return found
    db.execute("BEGIN IMMEDIATE")
    try:
        found = check_readable(db, where)  # another writer may have migrated it while we waited
        for step in MIGRATIONS[found:]:  # a new file too: version 0, no tables yet
            step(db)
        db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        db.execute("COMMIT")
    except BaseException:
        db.execute("ROLLBACK")
        raise
    return found


def migrated_copy(db: sqlite3.Connection, where) -> sqlite3.Connection:
    """A reader's view of a store: the connection itself where it is current, else an in-memory copy
    brought to the current schema (the file is never written)."""
    if check_readable(db, where) == SCHEMA_VERSION:
        return db
    copy = sqlite3.connect(":memory:", isolation_level=None)
    db.backup(copy)
    db.close()
    migrate(copy, where)
    return copy
