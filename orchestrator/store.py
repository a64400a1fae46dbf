"""The results store: SQLite in WAL mode, one row per trial, idempotent writes.

A trial row moves pending -> running -> ok | failed. ``finish`` only ever writes a row that is
not yet ``ok``, inside one transaction, so a trial lands exactly once however often it ran
(retries, a resumed sweep, a duplicate result from a restarted actor). Readers (``pcd status``,
dashboards) open the file read-only and can read while a sweep writes.

    store = ResultStore("runs/quickstart.sqlite")
    store.register(specs)               # new trials become pending; known ones are kept as they are
    store.finish(trial_id, result)      # True the first time, False ever after

A writer checks before each write that the file it opened is still the one at its path: if the
store was replaced under a running sweep (a ``git stash`` / ``git checkout`` of a committed store,
a copy over it), SQLite would go on writing to the old, unlinked file and every trial finished
from then on would vanish with the process. Instead the writer copies everything it holds to
``<store>.recovered-<time>.sqlite`` and stops with ``StoreReplacedError`` naming that copy.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import sqlite3
import tempfile
import time
import urllib.parse
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

from orchestrator.spec import TrialSpec
from orchestrator.store_schema import SchemaError, migrate, migrated_copy

ANSI_ESCAPE = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")  # CSI sequences: colours, cursor moves


class StoreReplacedError(RuntimeError):
    """The store's file was replaced or deleted while this process was writing to it."""


class StoreError(ValueError):
    """The path given as a results store cannot be one: not SQLite, empty, another program's database, or
    in a folder this process cannot write to."""


class StoreBusyError(RuntimeError):
    """Another driver is writing this store (it holds ``<store>.lock``)."""


_HELD: dict[str, list[int]] = {}  # store file identity ("device-inode") -> [lock fd, depth] held by this process


@contextlib.contextmanager
def store_lock(path: str | Path, wait: bool = False, out=None) -> Iterator[None]:
    """One driver per store: ``<store>.lock`` beside it (it names the holder), and a lock on the store file's
    identity (``identity_lock_dir()/<device>-<inode>.lock``, so a hard-linked copy of the store under another
    name is the same store), both flock'ed for as long as the block runs (the kernel drops them when the
    process dies, so a killed driver leaves no stale lock). Another driver on the same store gets
    StoreBusyError naming the holder's PID, or with ``wait`` blocks until it is free. Re-entrant within a
    process (several sweeps of one `pcd sweep` call on one store)."""
    key = str(Path(path).resolve())
    fds: list[int] = []
    try:
        try:
            Path(key).parent.mkdir(parents=True, exist_ok=True)
            fds.append(os.open(key + ".lock", os.O_RDWR | os.O_CREAT, 0o644))
            os.close(os.open(key, os.O_RDWR | os.O_CREAT, 0o644))  # the store's inode, before anyone can link it
        except OSError as err:  # a read-only folder, a parent that is a file: the store could not be written
            raise StoreError(f"results store {path}: cannot write beside it ({err.filename or key}: "
                             f"{err.strerror}); give the sweep a store in a folder this user can write to "
                             "(--store)") from err
        st = os.stat(key)
        ident = f"{st.st_dev}-{st.st_ino}"
        if ident in _HELD:
            _HELD[ident][1] += 1
            try:
                yield
            finally:
                _HELD[ident][1] -= 1
            return
        folder = identity_lock_dir()
        folder.mkdir(parents=True, exist_ok=True)
        fds.append(os.open(folder / f"{ident}.lock", os.O_RDWR | os.O_CREAT, 0o644))
        for fd in fds:  # the path's lock first; each lock's file names its holder
            _take(fd, path, wait, out)
        for fd in fds:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}".encode(), 0)
        _HELD[ident] = [fds[0], 1]
        try:
            yield
        finally:
            del _HELD[ident]
    finally:
        for fd in fds:
            os.close(fd)  # closing a descriptor releases its flock


def identity_lock_dir() -> Path:
    """Where the per-file-identity driver locks live (one folder per machine and user)."""

    return Path(os.environ.get("XDG_RUNTIME_DIR") or tempfile.gettempdir()) / f"pcd-store-locks-{os.getuid()}"


def _take(fd: int, path, wait: bool, out) -> None:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "a process"
        if not wait:
            raise StoreBusyError(f"results store {path} is being written by another driver ({holder}); "
                                 "let it finish, stop it, or rerun with --wait") from None
        if out is not None:
            print(f"waiting for {holder} to finish with {path} ...", file=out, flush=True)
        fcntl.flock(fd, fcntl.LOCK_EX)


def _reader_uri(path: Path) -> str:
    """How a reader opens a store without writing beside it. A store in rollback-journal mode (what a writer
    leaves, and every committed store) opens read-only as it is. One in WAL mode needs its ``-shm`` file:
    where the store or its folder cannot be written (no writer can be at work there), it opens immutable,
    which reads the file as it stands; otherwise read-only, beside a writer that may be running."""
    with open(path, "rb") as f:
        wal = f.read(20)[18:19] == b"\x02"  # the header's write version: 2 is WAL
    quoted = urllib.parse.quote(str(path.resolve()))
    if wal and not (os.access(path, os.W_OK) and os.access(path.parent, os.W_OK)):
        return f"file:{quoted}?immutable=1"
    return f"file:{quoted}?mode=ro"


class ResultStore:
    def __init__(self, path: str | Path, readonly: bool = False):
        self.path = Path(path)
        self._identity = None  # a writer's (device, inode) of the file it opened
        self._recovered: Path | None = None
        try:
            if readonly:
                self._open_reader()
            else:
                self._open_writer()
        except SchemaError as err:
            raise StoreError(str(err)) from err
        except sqlite3.DatabaseError as err:  # "file is not a database", "unable to open database file", ...
            raise StoreError(f"results store {self.path}: {err} (is it a results store, in a folder this "
                             "user can write to?)") from err
        self.db.row_factory = sqlite3.Row

    def _open_reader(self) -> None:
        if not self.path.is_file():
            raise FileNotFoundError(f"no results store at {self.path}")
        if self.path.stat().st_size == 0:
            raise StoreError(f"results store {self.path} is an empty file, not a results store")
        db = sqlite3.connect(_reader_uri(self.path), uri=True, timeout=30)
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if "trials" not in tables:
            db.close()
            raise StoreError(f"{self.path} is an SQLite file but not a results store (it has no trials table"
                             + (f"; its tables: {', '.join(sorted(tables))})" if tables else ")"))
        self.db = migrated_copy(db, self.path)  # an older store is read through a migrated copy in memory

    def _open_writer(self) -> None:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise StoreError(f"results store {self.path}: cannot create its folder ({err.strerror})") from err
        if not os.access(self.path.parent, os.W_OK):
            raise StoreError(f"results store {self.path}: its folder {self.path.parent} is not writable "
                             "(SQLite writes a journal beside the store)")
        self.db = sqlite3.connect(self.path, timeout=30, isolation_level=None)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        migrate(self.db, self.path)
        self._identity = self._file_identity()

    def _file_identity(self) -> tuple[int, int] | None:
        try:
            st = os.stat(self.path.resolve())
        except FileNotFoundError:
            return None
        return st.st_dev, st.st_ino

    def _check_file(self) -> None:
        """Before a write: the file at our path must still be the file we opened (module docstring)."""
        if self._identity is None or self._file_identity() == self._identity:
            return  # a reader's writes are refused by SQLite itself
        copy = self._recovered
        if copy is None:  # once: later writes name the same copy
            copy = self.path.with_name(f"{self.path.stem}.recovered-{time.strftime('%Y%m%d-%H%M%S')}.sqlite")
            target = sqlite3.connect(copy)
            try:
                self.db.backup(target)  # reads through our open handle: the old file, all we wrote to it
            finally:
                target.close()
            self._recovered = copy
        raise StoreReplacedError(
            f"results store {self.path} was replaced or deleted while this process was writing to it; "
            f"everything this process had stored is saved in {copy}. Put that file back at {self.path} "
            "(nothing running on it), then rerun the same command to resume.")

    def close(self) -> None:
        """A writer leaves the store in rollback-journal mode, its WAL folded in: one self-contained file that
        readers open without writing beside it (a committed store, a read-only folder). Where another
        connection still has it open, it stays in WAL mode and that one's close does this."""
        if self._identity is not None:
            with contextlib.suppress(sqlite3.Error):
                self.db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
                self.db.execute("PRAGMA journal_mode=DELETE")
        self.db.close()

    def register(self, sweep: str, specs: list[TrialSpec]) -> int:
        """Add unseen trials as pending and make every one of them a member of ``sweep`` (a trial another
        sweep registered first is shared, not copied); returns how many trials were new."""
        self._check_file()
        now = time.time()
        with self.db:
            new = self.db.executemany(
                "INSERT OR IGNORE INTO trials (trial_id, sweep, spec, status, created_at, updated_at) "
                "VALUES (?, ?, ?, 'pending', ?, ?)",
                [(s.trial_id, sweep, s.to_json(), now, now) for s in specs]).rowcount
            self.db.executemany("INSERT OR IGNORE INTO sweep_trials (sweep, trial_id) VALUES (?, ?)",
                                [(sweep, s.trial_id) for s in specs])
            return new

    def record_sweep(self, name: str, study: str | None, config_json: str, trial_ids: list[str]) -> None:
        """Which trials a sweep (a study) is made of: a trial shared by two studies (a base cell, say)
        is stored once and belongs to both."""
        self._check_file()
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO sweeps (name, study, config, updated_at) VALUES (?, ?, ?, ?)",
                            (name, study, config_json, time.time()))
            self.db.execute("DELETE FROM sweep_trials WHERE sweep=?", (name,))  # the config as it is now
            self.db.executemany("INSERT OR IGNORE INTO sweep_trials (sweep, trial_id) VALUES (?, ?)",
                                [(name, t) for t in trial_ids])

    def put_diagnostic(self, key: str, kind: str, result: dict) -> None:
        """A pre-study diagnostic (e.g. object reliance), keyed by everything it depends on; rewriting a
        key replaces it, in one statement, so a reader sees the old or the new result, never half."""
        self._check_file()
        self.db.execute("INSERT OR REPLACE INTO diagnostics (key, kind, result, updated_at) VALUES (?, ?, ?, ?)",
                        (key, kind, json.dumps(result), time.time()))

    def diagnostics(self, kind: str | None = None) -> list[dict]:
        """Stored diagnostics (oldest first)."""
        rows = self.db.execute("SELECT key, kind, result FROM diagnostics" + (" WHERE kind = ?" if kind else "")
                               + " ORDER BY updated_at, key", (kind,) if kind else ()).fetchall()
        return [{"key": r["key"], "kind": r["kind"], **json.loads(r["result"])} for r in rows]

    def has_diagnostic(self, key: str) -> bool:
        return self.db.execute("SELECT 1 FROM diagnostics WHERE key = ?", (key,)).fetchone() is not None

    def sweeps(self) -> list[dict]:
        """Recorded sweeps (name, study, config), oldest first; [] for a store written before sweeps were."""
        rows = self.db.execute("SELECT name, study, config FROM sweeps ORDER BY updated_at").fetchall()
        return [{"name": r["name"], "study": r["study"], "config": json.loads(r["config"])} for r in rows]

    def sweep_names(self) -> list[str]:
        """Every sweep that registered trials, recorded or not (a store from before sweeps were recorded)."""
        q = "SELECT sweep FROM trials UNION SELECT sweep FROM sweep_trials"
        return sorted(r[0] for r in self.db.execute(q))

    def _member(self, sweep: str | None, current: bool = False) -> tuple[str, tuple]:
        """The one membership rule: a sweep's trials are its sweep_trials rows (``register`` and
        ``record_sweep`` write them), wherever a trial was first registered (a store from before sweep_trials
        existed has them from its migration: store_schema). ``sweep=None`` is the whole store, or with
        ``current`` the trials some sweep's config holds now (see ``outside``)."""
        if sweep is None:
            return (" AND trial_id IN (SELECT trial_id FROM sweep_trials)", ()) if current else ("", ())
        return " AND trial_id IN (SELECT trial_id FROM sweep_trials WHERE sweep=?)", (sweep,)

    def attempts(self, trial_id: str) -> int:
        row = self.db.execute("SELECT attempts FROM trials WHERE trial_id=?", (trial_id,)).fetchone()
        return 0 if row is None else row[0]

    def trial(self, trial_id: str) -> tuple[TrialSpec, dict | None, str] | None:
        """(spec, result or None, status) of one trial; None where the store has no such trial."""
        row = self.db.execute("SELECT spec, result, status FROM trials WHERE trial_id=?", (trial_id,)).fetchone()
        if row is None:
            return None
        return TrialSpec.from_json(row["spec"]), None if row["result"] is None else json.loads(row["result"]), \
            row["status"]

    def finish_times(self) -> list[tuple[str, dict, float]]:
        """(trial id, result, finished at) of every finished trial, in the order they finished."""
        rows = self.db.execute("SELECT trial_id, result, finished_at FROM trials WHERE status='ok' "
                               "ORDER BY finished_at").fetchall()
        return [(r["trial_id"], json.loads(r["result"]), r["finished_at"]) for r in rows]

    def failed(self, trial_ids: list[str]) -> list[str]:
        """Those of ``trial_ids`` that failed (retries spent, or the error was final)."""
        rows = self._rows(trial_ids)
        return [t for t in trial_ids if t in rows and rows[t]["status"] == "failed"]

    def todo(self, trial_ids: list[str], max_attempts: int) -> list[str]:
        """Trials of this sweep still to run: not ok, and not failed for good."""
        rows = self._rows(trial_ids)
        return [t for t in trial_ids if t in rows and rows[t]["status"] != "ok"
                and not (rows[t]["status"] == "failed" and rows[t]["attempts"] >= max_attempts)]

    def start(self, trial_id: str, worker: str) -> int:
        """Mark running and count the attempt; returns the attempt number."""
        self._check_file()
        with self.db:
            self.db.execute("UPDATE trials SET status='running', attempts=attempts+1, worker=?, updated_at=? "
                            "WHERE trial_id=? AND status!='ok'", (worker, time.time(), trial_id))
            return self.attempts(trial_id)

    def finish(self, trial_id: str, result: dict, provenance: dict | None = None) -> bool:
        """Store a trial's result, and what produced it (``workers.provenance``), once."""
        self._check_file()
        now = time.time()
        with self.db:
            cur = self.db.execute(
                "UPDATE trials SET status='ok', result=?, provenance=?, error=NULL, updated_at=?, finished_at=? "
                "WHERE trial_id=? AND status!='ok'",
                (json.dumps(result, sort_keys=True), None if provenance is None else json.dumps(provenance,
                 sort_keys=True), now, now, trial_id))
            return cur.rowcount == 1

    def provenance(self, sweep: str | None = None) -> dict[str, dict | None]:
        """trial id -> what produced it (None: finished before trials recorded it), for finished trials."""
        where, args = self._member(sweep)
        q = "SELECT trial_id, provenance FROM trials WHERE status='ok'" + where
        return {t: None if p is None else json.loads(p) for t, p in self.db.execute(q, args)}

    def fail(self, trial_id: str, error: str, final: bool) -> None:
        """Record an error; ``final=False`` puts the trial back to pending for a retry. Terminal colour codes
        (Ray colours the tracebacks it forwards) are stripped: the stored text is read in reports and SQL."""
        error = ANSI_ESCAPE.sub("", error)
        self._check_file()
        with self.db:
            self.db.execute("UPDATE trials SET status=?, error=?, updated_at=? WHERE trial_id=? AND status!='ok'",
                            ("failed" if final else "pending", error[-4000:], time.time(), trial_id))

    def release_running(self) -> int:
        """Trials left 'running' by a killed driver go back to pending (their attempt stays counted)."""
        self._check_file()
        with self.db:
            return self.db.execute("UPDATE trials SET status='pending' WHERE status='running'").rowcount

    def _rows(self, trial_ids: list[str] | None = None) -> dict[str, sqlite3.Row]:
        rows = self.db.execute("SELECT * FROM trials").fetchall()
        wanted = None if trial_ids is None else set(trial_ids)
        return {r["trial_id"]: r for r in rows if wanted is None or r["trial_id"] in wanted}

    def counts(self, sweep: str | None = None, *, current: bool = False) -> Counter:
        """Trials by status: the store's (``current``: those some sweep holds now), or one sweep's members'."""
        where, args = self._member(sweep, current)
        q = "SELECT status, COUNT(*) FROM trials WHERE 1=1" + where + " GROUP BY status"
        return Counter(dict(self.db.execute(q, args).fetchall()))

    def outside(self) -> Counter:
        """Trials by status that no sweep's config holds any more: registered under an earlier version of a
        config (a replaced checkpoint, a dropped arm). They are kept, never rerun unless a config asks for
        them again, and left out of the store-wide views (``current=True``)."""
        q = ("SELECT status, COUNT(*) FROM trials WHERE trial_id NOT IN (SELECT trial_id FROM sweep_trials) "
             "GROUP BY status")
        return Counter(dict(self.db.execute(q).fetchall()))

    def results(self, sweep: str | None = None, *, current: bool = False) -> list[tuple[TrialSpec, dict]]:
        """Finished trials: the store's (``current``: those some sweep holds now), or one sweep's members'
        (wherever they were first run)."""
        where, args = self._member(sweep, current)
        q = "SELECT spec, result FROM trials WHERE status='ok'" + where + " ORDER BY trial_id"
        return [(TrialSpec.from_json(s), json.loads(r)) for s, r in self.db.execute(q, args)]

    def failures(self, sweep: str | None = None) -> list[tuple[str, int, str]]:
        """(trial id, attempts, last error) of trials that recorded an error: the store's, or a sweep's."""
        where, args = self._member(sweep)
        q = "SELECT trial_id, attempts, error FROM trials WHERE error IS NOT NULL" + where
        return [tuple(r) for r in self.db.execute(q, args)]
