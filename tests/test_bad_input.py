"""Bad input at the CLI's entry points (#30): exit 2 and one message naming the file, field or value; never a
traceback, never a folder left behind. In process (``cli.main``), no Ray, no rendering."""

from __future__ import annotations

import shutil
import socket
import sqlite3
import subprocess
import sys

import pytest

from orchestrator.cli import main
from orchestrator.config import ConfigError, load_config
from orchestrator.store import ResultStore, StoreError
from tests.conftest import CHECKPOINT, ROOT


def run(capsys, *argv) -> tuple[int, str]:
    code = main(list(argv))
    err = capsys.readouterr().err
    return code, err


@pytest.fixture()
def not_stores(tmp_path):
    text = tmp_path / "notes.sqlite"
    text.write_text("not a database\n")
    empty = tmp_path / "empty.sqlite"
    empty.touch()
    other = tmp_path / "other.sqlite"
    with sqlite3.connect(other) as db:
        db.execute("CREATE TABLE songs (title TEXT)")
    return {"text": text, "empty": empty, "other": other}


@pytest.mark.parametrize("kind", ["text", "empty", "other"])
@pytest.mark.parametrize("command", ["status", "report", "saliency", "dashboard"])
def test_a_file_that_is_not_a_results_store_exits_2_naming_it(capsys, not_stores, kind, command):
    path = not_stores[kind]
    code, err = run(capsys, command, str(path))
    assert code == 2 and str(path) in err and "Traceback" not in err
    assert err.count("\n") == 1, err  # one line
    assert not path.with_suffix(".report").exists()  # report made no folder


def test_a_store_where_none_can_be_written_exits_2(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for path in (blocker / "runs" / "x.sqlite", "/proc/pcd-no-such-dir/x.sqlite"):
        with pytest.raises(StoreError, match="x.sqlite"):
            ResultStore(path)
    assert ResultStore(tmp_path / "fine.sqlite").path.is_file()


def test_stored_errors_carry_no_terminal_colour_codes(tmp_path):
    from tests.test_store_and_grid import spec

    store = ResultStore(tmp_path / "s.sqlite")
    s = spec()
    store.register("sw", [s])
    store.fail(s.trial_id, "\x1b[36mray::SimulatorWorker.run_trial()\x1b[39m \x1b[1;31mValueError\x1b[0m: bad", True)
    ((_, _, error),) = store.failures()
    assert error == "ray::SimulatorWorker.run_trial() ValueError: bad"


def config(tmp_path, store="runs/x.sqlite", checkpoint=CHECKPOINT, episodes=2):
    path = tmp_path / "sweep.yaml"
    path.write_text(f"name: bad_input\nstore: {store}\ntasks: [pick_cube]\npolicies: {{p: {checkpoint}}}\n"
                    f"grid: {{method: [base, pcd], alpha: [1.0]}}\nepisodes: {episodes}\n")
    return path


def test_config_values_that_used_to_pass(tmp_path):
    with pytest.raises(ConfigError, match="'store'"):
        load_config(config(tmp_path, store='""'))
    slash = config(tmp_path)
    slash.write_text(slash.read_text().replace("name: bad_input", "name: team/sweep"))
    with pytest.raises(ConfigError, match="no '/'"):  # it is a file stem and a dashboard URL part
        load_config(slash)
    with pytest.raises(ConfigError, match="2,000,000,000,000 trials"):  # capped before expansion, not a MemoryError
        load_config(config(tmp_path, episodes=1_000_000_000_000))
    bad = tmp_path / "ckpt"
    shutil.copytree(CHECKPOINT, bad)
    weights = bad / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[: weights.stat().st_size // 2])
    with pytest.raises(ConfigError, match=r"policies\.p.*model.safetensors is damaged"):
        load_config(config(tmp_path, checkpoint=bad))
    (bad / "config.json").write_text('{"family": "transformer"}')
    with pytest.raises(ConfigError, match="unknown policy family 'transformer'"):
        load_config(config(tmp_path, checkpoint=bad))


@pytest.mark.parametrize("value", ["0", "-1", "two"])
def test_worker_counts_below_one_exit_2(capsys, tmp_path, value):
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", str(config(tmp_path)), "--dry-run", "--simulators", value])
    assert exit_.value.code == 2 and "--simulators" in capsys.readouterr().err


def test_serve_refuses_damaged_checkpoints_and_busy_ports(capsys, tmp_path):
    bad = tmp_path / "ckpt"
    shutil.copytree(CHECKPOINT, bad)
    (bad / "model.safetensors").write_bytes(b"\x00" * 100)
    code, err = run(capsys, "serve", str(bad))
    assert code == 2 and "model.safetensors is damaged" in err and str(bad) in err
    (bad / "config.json").write_text("{not json")
    code, err = run(capsys, "serve", str(bad))
    assert code == 2 and "config.json is not valid JSON" in err
    code, err = run(capsys, "serve", str(tmp_path / "nothing"))
    assert code == 2 and "no checkpoint at" in err
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        busy = taken.getsockname()[1]
        code, err = run(capsys, "serve", str(CHECKPOINT), "--port", str(busy))
        assert code == 2 and f"127.0.0.1:{busy}" in err and "Traceback" not in err
        ResultStore(tmp_path / "d.sqlite").close()
        code, err = run(capsys, "dashboard", str(tmp_path / "d.sqlite"), "--port", str(busy))
        assert code == 2 and f"127.0.0.1:{busy}" in err
    with pytest.raises(SystemExit) as exit_:
        main(["serve", str(CHECKPOINT), "--port", "70000"])
    assert exit_.value.code == 2 and "1-65535" in capsys.readouterr().err


def test_the_size_cap_bounds_every_shipped_config_from_above():
    from orchestrator.axes import trial_bound
    from orchestrator.grid import expand
    from tests.conftest import ROOT

    for path in sorted((ROOT / "configs" / "studies").glob("*.yaml")):
        if path.name == "bridge.yaml":  # needs the Bridge assets in a fresh process: tests/test_bridge.py
            continue
        cfg = load_config(path)
        assert len(expand(cfg)) <= trial_bound(cfg) <= 1_000_000, path


HOLD = """
import sys, time
from orchestrator.store import store_lock
with store_lock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(float(sys.argv[2]))
"""


def _holder(path, seconds):
    import subprocess
    import sys

    child = subprocess.Popen([sys.executable, "-c", HOLD, str(path), str(seconds)], stdout=subprocess.PIPE,
                             text=True, cwd=CHECKPOINT.parents[1])
    assert child.stdout.readline().strip() == "held"
    return child


def test_a_second_driver_on_a_store_exits_2_naming_the_first(capsys, tmp_path):
    """Two drivers on one store re-ran trials and threw them away: now the second one stops before Ray
    starts, naming the first one's PID; with --wait it waits its turn."""
    import threading
    import time

    from orchestrator.store import StoreBusyError, store_lock

    store = tmp_path / "runs" / "x.sqlite"
    child = _holder(store, 30)
    try:
        with pytest.raises(StoreBusyError, match=f"pid {child.pid}"), store_lock(store):
            pass
        code, err = run(capsys, "sweep", str(config(tmp_path, store=store)))
        assert code == 2 and f"pid {child.pid}" in err and "--wait" in err
    finally:
        child.kill()
        child.wait()
    with store_lock(store), store_lock(store):  # free again once the holder died; re-entrant in one process
        pass
    child = _holder(store, 1.5)
    got, t0 = [], time.monotonic()

    def wait_for_it():
        with store_lock(store, wait=True):
            got.append(time.monotonic() - t0)  # the lock is ours once the holder's 1.5 s are over

    waiter = threading.Thread(target=wait_for_it)
    waiter.start()
    waiter.join(timeout=0.5)
    assert waiter.is_alive()  # still waiting on the holder
    waiter.join(timeout=20)
    assert not waiter.is_alive() and child.wait() == 0 and len(got) == 1 and got[0] >= 1.0


def _sweep_yaml(tmp_path, simulators: int):
    path = tmp_path / "many.yaml"
    path.write_text(f"name: many\nstore: {tmp_path}/m.sqlite\ntasks: [pick_cube]\npolicies: {{ar: {CHECKPOINT}}}\n"
                    f"grid: {{method: [base]}}\nepisodes: 2\nresources: {{simulators: {simulators}}}\n")
    return path


def test_a_local_simulator_count_is_capped_at_the_machine_unless_oversubscribed(capsys, tmp_path, monkeypatch):
    """#44.2: `simulators: 64` on 2 cores would start 64 workers of ~0.9 GB; a local run is capped at what the
    cores and memory hold, with one line saying so, and the dry-run says the same; --oversubscribe keeps it."""
    from orchestrator import sweep

    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setattr(sweep, "machine_capacity", lambda: (2, 24.0))
    cfg = load_config(_sweep_yaml(tmp_path, 64))
    capped, line = sweep.simulator_cap(cfg)
    assert capped.resources.simulators == 2 and "64 capped at 2" in line and "2 cores" in line
    kept, line = sweep.simulator_cap(cfg, oversubscribe=True)
    assert kept.resources.simulators == 64 and "--oversubscribe" in line
    monkeypatch.setattr(sweep, "machine_capacity", lambda: (16, 5.5))  # memory binds: (5.5 - 2) // 1 = 3
    assert sweep.simulator_cap(cfg)[0].resources.simulators == 3
    assert sweep.simulator_cap(load_config(_sweep_yaml(tmp_path, 2)))[1] is None  # fits: nothing to say
    monkeypatch.setattr(sweep, "machine_capacity", lambda: (2, 24.0))
    assert main(["sweep", str(_sweep_yaml(tmp_path, 64)), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "resources.simulators: 64 capped at 2" in out
    assert main(["sweep", str(_sweep_yaml(tmp_path, 64)), "--dry-run", "--oversubscribe"]) == 0
    assert "64 kept (--oversubscribe)" in capsys.readouterr().out


COMMITTED_STORES = [ROOT / "results" / "bridge.sqlite", ROOT / "results" / "positive_control.sqlite",
                    ROOT / "results" / "preregistered.sqlite", ROOT / "experiments" / "cue_attempts" / "results.sqlite"]


def _journal(path) -> int:
    """The SQLite header's write version: 1 rollback journal, 2 WAL."""
    return path.read_bytes()[18]


def test_committed_stores_are_self_contained_and_a_writer_leaves_them_so(tmp_path):
    """#44.4: a committed store in WAL mode needs a -shm file beside it to be read; rollback-journal mode does
    not. Every committed store is in that mode, a writer's close leaves one so, and a reader writes nothing."""
    for path in COMMITTED_STORES:
        assert _journal(path) == 1, f"{path} is in WAL mode: open and close it with a ResultStore writer"
    store = ResultStore(tmp_path / "s.sqlite")
    assert _journal(tmp_path / "s.sqlite") == 2  # WAL while the writer works
    store.close()
    assert _journal(tmp_path / "s.sqlite") == 1 and sorted(p.name for p in tmp_path.iterdir()) == ["s.sqlite"]
    shutil.copy(COMMITTED_STORES[1], tmp_path / "pc.sqlite")
    reader = ResultStore(tmp_path / "pc.sqlite", readonly=True)
    assert reader.results() and reader.counts()
    reader.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pc.sqlite", "s.sqlite"]  # no -shm, no -wal


@pytest.fixture
def read_only_folder(tmp_path):
    """A folder that even root cannot write: a read-only bind mount (skipped where mounting is not allowed)."""
    src, ro = tmp_path / "src", tmp_path / "ro"
    src.mkdir()
    ro.mkdir()
    if subprocess.run(["mount", "--bind", str(src), str(ro)], capture_output=True).returncode != 0:
        pytest.skip("no read-only folder: this user cannot bind-mount")
    try:
        if subprocess.run(["mount", "-o", "remount,bind,ro", str(ro)], capture_output=True).returncode != 0:
            pytest.skip("no read-only folder: this user cannot remount read-only")
        yield src, ro
    finally:
        subprocess.run(["umount", str(ro)], capture_output=True)


def test_status_and_report_read_a_store_in_a_read_only_folder(capsys, tmp_path, read_only_folder):
    """#44.4: `pcd status` and `pcd report` exited 2 ("unable to open database file") on a valid store whose
    folder cannot be written; a store left in WAL mode (a killed writer's) opens immutable there."""
    import sqlite3 as sq

    src, ro = read_only_folder
    shutil.copy(COMMITTED_STORES[1], src / "pc.sqlite")
    shutil.copy(COMMITTED_STORES[1], src / "wal.sqlite")
    db = sq.connect(src / "wal.sqlite")
    db.execute("PRAGMA journal_mode=WAL")
    db.close()
    assert _journal(src / "wal.sqlite") == 2
    for name in ("pc.sqlite", "wal.sqlite"):
        assert main(["status", str(ro / name)]) == 0, capsys.readouterr().err
        assert "trials" in capsys.readouterr().out
    # the report (tables and figures of thousands of trials, ~10 s) once, on the harder case
    assert main(["report", str(ro / "wal.sqlite"), "--out", str(tmp_path / "out-wal")]) == 0
    assert sorted(p.name for p in src.iterdir()) == ["pc.sqlite", "wal.sqlite"]


def test_a_sweep_whose_store_cannot_be_written_exits_2_without_a_traceback(capsys, tmp_path, read_only_folder):
    """#44.5: the lock file was created before the friendly check, so a store in a read-only folder, or one
    whose parent is a file, ended in a traceback and exit 1."""
    _, ro = read_only_folder
    (tmp_path / "file").write_text("")
    for store in (ro / "s.sqlite", tmp_path / "file" / "s.sqlite"):
        assert main(["sweep", str(config(tmp_path)), "--store", str(store)]) == 2
        err = capsys.readouterr().err
        assert "cannot write beside it" in err and "Traceback" not in err, err


def test_a_hard_linked_copy_of_a_store_is_the_same_store_to_the_driver_lock(tmp_path):
    """#44.7: the one-driver lock went by path, so a hard link let a second driver in."""
    import os

    from orchestrator.store import store_lock

    ResultStore(tmp_path / "a.sqlite").close()
    os.link(tmp_path / "a.sqlite", tmp_path / "b.sqlite")
    with store_lock(tmp_path / "a.sqlite"):
        probe = subprocess.run([sys.executable, "-c", "import sys\nfrom orchestrator.store import store_lock\n"
                                f"with store_lock({str(tmp_path / 'b.sqlite')!r}): pass"],
                               cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert probe.returncode != 0 and "StoreBusyError" in probe.stderr and f"pid {os.getpid()}" in probe.stderr
    with store_lock(tmp_path / "b.sqlite"), store_lock(tmp_path / "a.sqlite"):  # free again; re-entrant in a process
        pass


def test_the_readmes_exit_2_cases_that_ended_in_a_traceback(capsys, tmp_path):
    """#44.5: each of these exited 1 with a traceback where the README promises exit 2 and one line."""
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(config(tmp_path).read_bytes() + b"# caf\xe9\n")
    as_file = tmp_path / "a_file"
    as_file.write_text("")
    store = str(ROOT / "results" / "positive_control.sqlite")
    cases = [(["sweep", str(bad), "--dry-run"], "not UTF-8"),
             (["report", store, "--out", str(as_file)], "is a file, not a folder"),
             (["serve", str(CHECKPOINT), "--host", "no-such-host.invalid", "--port", "8199"], "--host no-such-host"),
             (["dashboard", store, "--host", "no-such-host.invalid"], "--host no-such-host")]
    for argv, words in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert words in err and err.count("\n") == 1 and "Traceback" not in err, (argv, err)


def test_a_checkpoint_with_bad_values_or_another_familys_weights_is_refused_before_it_loads(capsys, tmp_path):
    """#44.5: bad values in config.json reached `pcd serve` as a TypeError, and another family's weights under
    a checkpoint's config passed the dry-run and failed in every trial."""
    import json

    bad = tmp_path / "bad"
    shutil.copytree(CHECKPOINT, bad)
    meta = json.loads((bad / "config.json").read_text())
    meta["config"]["num_bins"] = "many"
    (bad / "config.json").write_text(json.dumps(meta))
    assert main(["serve", str(bad), "--port", "8199"]) == 2
    assert "does not describe a policy of family 'ar'" in capsys.readouterr().err
    swapped = tmp_path / "swapped"
    shutil.copytree(CHECKPOINT, swapped)
    shutil.copy(ROOT / "checkpoints" / "diffusion_pick_cube" / "model.safetensors", swapped / "model.safetensors")
    with pytest.raises(ConfigError, match="holds the weights of a diffusion policy"):
        load_config(config(tmp_path, checkpoint=swapped))


def test_every_shipped_checkpoint_holds_its_own_familys_weights():
    """The family markers (workers/policies/families.py) against every committed checkpoint."""
    from workers.policies import check_checkpoint, checkpoint_family

    folders = [p.parent for p in sorted(ROOT.glob("checkpoints/*/config.json"))]
    folders += [p.parent for p in sorted(ROOT.glob("experiments/cue_attempts/checkpoints/*/config.json"))]
    families = {check_checkpoint(str(f)) for f in folders}
    assert {"ar", "diffusion", "flow"} <= families and all(check_checkpoint(str(f)) == checkpoint_family(str(f))
                                                           for f in folders)


def test_on_a_cluster_the_simulator_count_is_checked_against_its_resources(tmp_path, monkeypatch, capsys):
    """#44.2: on a cluster (RAY_ADDRESS) nothing is capped (an autoscaler may add nodes), but a count the
    cluster's CPUs or memory cannot hold now is one warning line."""
    import ray

    from orchestrator import sweep

    monkeypatch.setenv("RAY_ADDRESS", "ray://head:10001")
    monkeypatch.setattr(ray, "init", lambda **kwargs: None)
    monkeypatch.setattr(ray, "cluster_resources", lambda: {"CPU": 4.0, "memory": 8e9})
    cfg = load_config(_sweep_yaml(tmp_path, 64))
    assert sweep.simulator_cap(cfg) == (cfg, None)
    sweep.init_ray(cfg)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "64 simulator worker(s)" in err and "4 CPUs and 8.0 GB" in err, err
    sweep.init_ray(load_config(_sweep_yaml(tmp_path, 2)))
    assert capsys.readouterr().err == ""


def test_each_sub_grid_s_shifts_are_checked_against_its_own_tasks(tmp_path):
    """A sub-grid's shifts need only fit the tasks it runs on (a study over a fixed and a shifted task)."""
    path = tmp_path / "two.yaml"
    path.write_text(f"name: two\nstore: {tmp_path / 'two.sqlite'}\ntasks: [pick_cube, put_on_plate]\n"
                    f"policies: {{p: {CHECKPOINT}}}\nsubgrids:\n- {{tasks: [pick_cube], shift: [train]}}\n"
                    "- {tasks: [put_on_plate], shift: [train, dim]}\nepisodes: 1\n")
    assert load_config(path).name == "two"
    path.write_text(path.read_text().replace("{tasks: [pick_cube], shift: [train]}", "{shift: [dim]}"))
    with pytest.raises(ConfigError, match=r"tasks \['pick_cube'\] have no scene shifts"):
        load_config(path)
