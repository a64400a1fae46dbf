"""Faults with the real services: each run must store every trial exactly once, and its aggregate
must equal an uninterrupted run's (episodes are deterministic given their seed)."""

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time

import pytest
import ray

from orchestrator.config import SweepConfig
from orchestrator.grid import expand
from orchestrator.scheduler import Scheduler
from orchestrator.store import ResultStore
from orchestrator.sweep import start_services
from tests.conftest import CHECKPOINT, ROOT

pytestmark = [pytest.mark.sim, pytest.mark.ray]
KEYS = ("success_any", "success_final", "first_success_step", "steps", "mask_failures")
# Episodes capped at 25 steps (pick_cube's horizon is 50): still ~3 s each, long enough to fault one mid-episode.
MAX_STEPS = 25


def config(store, **placement):
    return SweepConfig.model_validate(dict(
        name="faults", store=str(store), tasks=["pick_cube"], policies={"ar": str(CHECKPOINT)},
        grid={"method": ["base", "pcd"], "alpha": [1.0]}, episodes=2, max_steps=MAX_STEPS,
        resources={"simulators": 1, "max_attempts": 3, **placement}))


def run(store_path, chaos=None, **placement):
    """Locally the policy and the GT + Telea masker run inside the simulator worker by default (their
    crash is a worker death); ``masker_placement="actor"`` / ``policy_placement="replica"`` put them in
    their own actors."""
    cfg = config(store_path, **placement)
    specs = {s.trial_id: s for s in expand(cfg)}
    store = ResultStore(store_path)
    store.register(cfg.name, list(specs.values()))
    policies, masker, make_worker, _ = start_services(cfg)
    events = []
    sched = Scheduler(store, specs, make_worker, num_workers=1, max_attempts=3, recycle_after=100,
                      trial_timeout_s=300, on_event=lambda kind, tid, info: events.append(kind))
    thread = threading.Thread(target=chaos, args=(sched, policies, masker), daemon=True) if chaos else None
    try:
        if thread:
            thread.start()
        sched.run(list(specs))
    finally:
        for actor in [a for a in [*policies.values(), masker] if a is not None and not isinstance(a, tuple)]:
            ray.kill(actor, no_restart=True)
    rows = store.db.execute("SELECT trial_id, status, result FROM trials").fetchall()
    assert len(rows) == len(specs) == 4 and all(r[1] == "ok" for r in rows), [tuple(r) for r in rows]
    return {tid: {k: r[k] for k in KEYS} for tid, r in ((s.trial_id, res) for s, res in store.results())}, events


def when_second_trial_is_running(sched, seconds=1.0, method=None):
    """Block until a trial after the first (the env already built) has run for ``seconds``."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        for _ref, (tid, slot, started) in list(sched.state.in_flight.items()):
            right_kind = method is None or sched.specs[tid].method == method
            if sched.state.done and right_kind and time.monotonic() - started > seconds:
                return slot
        time.sleep(0.05)
    raise AssertionError("no trial reached the fault point")


@pytest.fixture(scope="module")
def baseline(ray_local, tmp_path_factory):
    results, events = run(tmp_path_factory.mktemp("base") / "s.sqlite")
    assert "retry" not in events
    return results


def test_killing_a_simulator_worker_mid_episode(ray_local, baseline, tmp_path):
    def chaos(sched, policies, masker):
        ray.kill(when_second_trial_is_running(sched).actor, no_restart=True)

    results, events = run(tmp_path / "s.sqlite", chaos)
    assert "retry" in events and results == baseline


def test_a_masker_dying_in_the_simulator_worker_is_a_worker_death(ray_local, baseline, tmp_path):
    """With the masker in the worker's process (the default for GT + Telea) there is no masker actor: a
    masker that dies takes the worker with it, and the trial re-runs on a new worker."""
    def chaos(sched, policies, masker):
        assert masker is None
        ray.kill(when_second_trial_is_running(sched, method="pcd").actor, no_restart=True)

    results, events = run(tmp_path / "s.sqlite", chaos)
    assert "retry" in events and results == baseline


def test_killing_the_policy_replica(ray_local, baseline, tmp_path):
    def chaos(sched, policies, masker):
        when_second_trial_is_running(sched)
        ray.kill(policies["ar"], no_restart=False)  # Ray restarts it; in-flight calls are retried

    results, _ = run(tmp_path / "s.sqlite", chaos, policy_placement="replica")
    assert results == baseline


def test_killing_the_masker(ray_local, baseline, tmp_path):
    def chaos(sched, policies, masker):
        when_second_trial_is_running(sched, method="pcd")
        ray.kill(masker, no_restart=False)  # its per-episode session is lost: that trial re-runs

    results, events = run(tmp_path / "s.sqlite", chaos, masker_placement="actor")
    assert "retry" in events and results == baseline


def sweep_command(tmp_path):
    """A 4-trial sweep config for the driver test; returns (store, the pcd command)."""
    store, cfg = tmp_path / "s.sqlite", tmp_path / "faults.yaml"
    cfg.write_text(textwrap.dedent(f"""
        name: faults
        store: {store}
        tasks: [pick_cube]
        policies: {{ar: {CHECKPOINT}}}
        grid: {{method: [base, pcd], alpha: [1.0]}}
        episodes: 2
        max_steps: {MAX_STEPS}
        resources: {{simulators: 1}}  # one trial at a time: each stop below leaves trials for the next run
        tracking: {{wandb: "off"}}
    """))
    return store, [sys.executable, "-m", "orchestrator.cli", "sweep", str(cfg)]


def finished(store):
    try:
        return sqlite3.connect(store).execute("SELECT COUNT(*) FROM trials WHERE status='ok'").fetchone()[0]
    except sqlite3.OperationalError:  # the driver has created the file but not yet its tables
        return 0


def wait_for_a_new_result(store, before=0, timeout=300):
    """Block until the store holds more than ``before`` finished trials."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if store.exists() and finished(store) > before:
            return
        time.sleep(0.2)
    raise AssertionError("no trial finished before the fault point")


@pytest.mark.e2e
def test_removing_a_node_mid_sweep(baseline, tmp_path):
    import json

    res = subprocess.run([sys.executable, str(ROOT / "tests" / "cluster_fault_driver.py"), str(tmp_path / "s.sqlite")],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["statuses"] == ["ok"] * 4 and "retry" in out["events"]
    assert out["results"] == baseline


@pytest.mark.e2e
def test_ctrl_c_sigterm_and_sigkill_of_the_driver_each_keep_the_finished_trials_and_the_same_command_resumes(
        baseline, tmp_path):
    """One 4-trial sweep, stopped three ways in turn, each time after one more trial has finished:
    - Ctrl-C (SIGINT): exit 130, "interrupted";
    - SIGTERM (`timeout`, `docker stop`, systemd and cluster schedulers stop a job so): ray.init installs its own
      handler (a stack dump, exit 1) and the sweep's own must win: exit 143, no traceback;
    - SIGKILL of the driver's process group (the driver and every Ray process it started): nothing runs on the
      way out.
    Each time the same command resumes from the trials finished so far, and the last run's results equal an
    uninterrupted run's. (One sweep for the three: each driver start costs a Ray start and the services.)"""
    store, cmd = sweep_command(tmp_path)
    done = 0
    for sig, status, said in [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated (SIGTERM)")]:
        before = done
        driver = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wait_for_a_new_result(store, before)
        driver.send_signal(sig)
        out, err = driver.communicate(timeout=120)
        assert driver.returncode == status, (sig, out[-2000:], err[-3000:])
        assert "Traceback" not in err and "SIGTERM received" not in err, err[-3000:]
        done = finished(store)
        assert before < done < 4, (sig, before, done)
        assert f"{before} already finished" in out and said in out, out[-2000:]
        assert f"ran {done - before} of {4 - before} trials" in out, out[-2000:]
    driver = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    wait_for_a_new_result(store, done)
    os.killpg(driver.pid, signal.SIGKILL)
    driver.wait()
    done = finished(store)
    resumed = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0 and f"{done} already finished" in resumed.stdout, resumed.stderr[-2000:]
    assert sqlite3.connect(store).execute("SELECT status FROM trials").fetchall() == [("ok",)] * 4
    got = {s.trial_id: {k: r[k] for k in KEYS} for s, r in ResultStore(store, readonly=True).results()}
    assert got == baseline


def test_a_repeatable_call_waits_out_a_restarting_service_then_gives_up():
    """orchestrator.actors.when_available: an ActorUnavailableError (Ray restarting the service) is waited out
    and the call resubmitted, with a growing pause, until RESTART_WAIT_S; any other error is raised at once."""
    from ray.exceptions import ActorUnavailableError, GetTimeoutError

    from orchestrator.actors import RESTART_WAIT_S, when_available

    now, pauses, calls = [0.0], [], []

    def sleep(s):
        pauses.append(s)
        now[0] += s

    def get_after(failures):
        def get(ref, timeout):
            calls.append(ref)
            if len(calls) <= failures:
                raise ActorUnavailableError("The actor is restarting.", None)
            return "done"
        return get

    assert when_available(lambda: "ref", get=get_after(3), sleep=sleep, clock=lambda: now[0]) == "done"
    assert len(calls) == 4 and pauses == [0.25, 0.5, 1.0]
    calls.clear()
    with pytest.raises(ActorUnavailableError):
        when_available(lambda: "ref", get=get_after(10**6), sleep=sleep, clock=lambda: now[0])
    assert RESTART_WAIT_S - 5 < sum(pauses[3:]) <= RESTART_WAIT_S  # it waited about the whole allowance

    def timeout(ref, timeout):
        raise GetTimeoutError("hung")
    with pytest.raises(GetTimeoutError):
        when_available(lambda: "ref", get=timeout, sleep=sleep, clock=lambda: now[0])
