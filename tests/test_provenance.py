"""The store's schema version and migrations (orchestrator/store_schema.py), and what produced each trial
(workers/provenance.py): recorded beside the result, never in the trial id, and named where a cell mixes
code versions."""

from __future__ import annotations

import hashlib
import json
import sqlite3
import subprocess

import pytest

from orchestrator.report import write_report
from orchestrator.store import ResultStore, StoreError
from orchestrator.store_schema import SCHEMA_VERSION
from orchestrator.sweep import status_report
from tests.conftest import ROOT
from tests.fixture_store import result, spec
from workers.provenance import code_version

COMMITTED = subprocess.run(["git", "ls-files", "*.sqlite"], cwd=ROOT, capture_output=True, text=True).stdout.split()


def md5(path) -> str:
    return hashlib.md5(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("name", COMMITTED)
def test_every_committed_store_migrates_and_reads_the_same_either_way(tmp_path, name):
    """A reader migrates an in-memory copy and leaves the file alone; a writer migrates the file; both then
    hold the same trials, sweeps and diagnostics."""
    original = ROOT / name
    before = md5(original)
    reader = ResultStore(original, readonly=True)
    seen = (reader.counts(), reader.sweep_names(), [s["name"] for s in reader.sweeps()], len(reader.diagnostics()),
            reader.outside(), len(reader.results()))
    assert set(reader.provenance().values()) <= {None}
    reader.close()
    if not original.with_name(original.name + "-wal").exists():  # else a sweep is writing it right now
        assert md5(original) == before, "a reader never writes"
    copy = tmp_path / "store.sqlite"
    source, target = sqlite3.connect(f"file:{original}?mode=ro", uri=True), sqlite3.connect(copy)
    source.backup(target)  # not a file copy: a store a sweep is writing keeps recent trials in its WAL
    source.close(), target.close()
    writer = ResultStore(copy)
    assert writer.db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert (writer.counts(), writer.sweep_names(), [s["name"] for s in writer.sweeps()], len(writer.diagnostics()),
            writer.outside(), len(writer.results())) == seen
    writer.close()


def unversioned_store(path) -> None:
    """A store as the first versions wrote it: the trials table only, no membership, no version."""
    db = sqlite3.connect(path)
    db.executescript("""CREATE TABLE trials (trial_id TEXT PRIMARY KEY, sweep TEXT NOT NULL, spec TEXT NOT NULL,
        status TEXT NOT NULL, attempts INTEGER NOT NULL DEFAULT 0, result TEXT, error TEXT, worker TEXT,
        created_at REAL NOT NULL, updated_at REAL NOT NULL, finished_at REAL)""")
    for sweep, seeds in (("a", range(3)), ("b", range(3, 5))):
        for seed in seeds:
            s = spec("base", 0.0, seed)
            db.execute("INSERT INTO trials VALUES (?, ?, ?, 'ok', 1, ?, NULL, 'w', 0, 0, 0)",
                       (s.trial_id, sweep, s.to_json(), json.dumps(result(True))))
    db.commit()
    db.close()


def test_an_unversioned_store_reads_by_its_registering_sweeps_and_migrates_in_place(tmp_path):
    path = tmp_path / "old.sqlite"
    unversioned_store(path)
    reader = ResultStore(path, readonly=True)
    assert reader.sweep_names() == ["a", "b"] and reader.counts("a")["ok"] == 3 and reader.counts("b")["ok"] == 2
    assert reader.sweeps() == [] and reader.diagnostics() == [] and not reader.outside()
    reader.close()
    assert sqlite3.connect(path).execute("PRAGMA user_version").fetchone()[0] == 0, "the reader left it as it was"
    writer = ResultStore(path)
    assert writer.counts("a")["ok"] == 3 and writer.provenance("b") == {spec("base", 0.0, s).trial_id: None
                                                                         for s in (3, 4)}
    writer.close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert db.execute("SELECT COUNT(*) FROM sweep_trials").fetchone()[0] == 5


def test_a_store_from_newer_code_is_refused_by_name(tmp_path):
    path = tmp_path / "new.sqlite"
    ResultStore(path).close()
    db = sqlite3.connect(path)
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    db.commit()
    db.close()
    for readonly in (True, False):
        with pytest.raises(StoreError, match=f"schema version {SCHEMA_VERSION + 1}, newer than this code's"):
            ResultStore(path, readonly=readonly)


def stamped(commit: str) -> dict:
    return {"code": {"commit": commit, "dirty": False}, "packages": "sha256:p", "assets": None}


def test_a_cell_that_mixes_code_versions_is_named_in_status_and_report(tmp_path):
    path = tmp_path / "mixed.sqlite"
    store = ResultStore(path)
    specs = [spec("base", 0.0, s) for s in range(4)] + [spec("pcd", 0.5, s) for s in range(4)]
    store.register("mixed", specs)
    for s in specs:
        commit = "b" * 40 if s.method == "pcd" and s.seed >= 2 else "a" * 40
        assert store.finish(s.trial_id, result(True), stamped(commit))
    store.close()
    status = status_report(path)
    assert "warning: 1 cell(s) mix trials from different code versions" in status
    assert "pick_cube/train toy_policy pcd α=0.5 gt+gt+telea: 2 on aaaaaaaaaa, 2 on bbbbbbbbbb" in status
    write_report(path, tmp_path / "report")
    readme = (tmp_path / "report" / "README.md").read_text()
    assert readme.startswith("> warning: 1 cell(s) mix") and "2 on bbbbbbbbbb" in readme


def test_one_code_version_is_no_warning_and_an_unrecorded_trial_beside_it_is_one(tmp_path):
    path = tmp_path / "one.sqlite"
    store = ResultStore(path)
    specs = [spec("base", 0.0, s) for s in range(3)]
    store.register("one", specs)
    store.finish(specs[0].trial_id, result(True), stamped("a" * 40))
    store.finish(specs[1].trial_id, result(True), stamped("a" * 40))
    store.close()
    assert "warning" not in status_report(path)
    store = ResultStore(path)
    store.finish(specs[2].trial_id, result(True))  # an old driver's trial: nothing recorded
    store.close()
    assert "base -: 2 on aaaaaaaaaa, 1 on unrecorded" in status_report(path)


def test_the_code_version_is_dirty_for_code_but_not_for_a_results_store(tmp_path, monkeypatch):
    monkeypatch.delenv("PCD_CODE_VERSION", raising=False)
    repo = tmp_path / "repo"
    repo.mkdir()
    git = ["git", "-C", str(repo), "-c", "user.email=t@t", "-c", "user.name=t"]
    subprocess.run([*git, "init", "-q"], check=True)
    (repo / "code.py").write_text("x = 1\n")
    (repo / "runs.sqlite").write_bytes(b"v1")
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-qm", "c"], check=True)
    head = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    assert code_version(repo) == {"commit": head, "dirty": False}
    (repo / "runs.sqlite").write_bytes(b"v2")
    assert code_version(repo) == {"commit": head, "dirty": False}
    (repo / "code.py").write_text("x = 2\n")
    assert code_version(repo) == {"commit": head, "dirty": True}
    assert code_version(tmp_path) == {"commit": None, "dirty": None}  # not a checkout
    monkeypatch.setenv("PCD_CODE_VERSION", "v1.2")
    assert code_version(tmp_path) == {"commit": "v1.2", "dirty": None}
