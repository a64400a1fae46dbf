"""The scheduler on a real local Ray cluster, with workers that crash and trials that raise.

The worker here is a scripted stand-in for SimulatorWorker (same run_trial contract, no simulator),
so the fault paths run in seconds; the real worker runs in tests/test_e2e.py.
"""

import os
from pathlib import Path

import pytest
import ray

from orchestrator.scheduler import Scheduler
from orchestrator.spec import TrialSpec
from orchestrator.store import ResultStore

pytestmark = pytest.mark.ray


@ray.remote(num_cpus=0.25, max_restarts=0, max_task_retries=0)
class ScriptedWorker:
    def __init__(self, crash_dir: str):
        self.crash_dir = Path(crash_dir)

    def run_trial(self, spec_json: str) -> dict:
        spec = TrialSpec.from_json(spec_json)
        marker = self.crash_dir / spec.trial_id
        if spec.episode == 1 and not marker.exists():  # this trial's first worker dies mid-trial
            marker.touch()
            os._exit(1)
        if spec.episode == 2:
            raise ValueError("masker found no object")
        return {"success_any": spec.episode % 2 == 0, "episode": spec.episode}


def specs(n):
    return {s.trial_id: s for s in (TrialSpec(task="pick_cube", policy="p", policy_sha="x", method="base",
                                              alpha=0.0, annotator=None, tracker=None, inpainter=None,
                                              beta=0.0, strategy=None, decoder_preset="default", family="ar",
                                              cfg_weight=0.0, cfg_start=0, num_samples=0,
                                              shift="train", episode=i, seed=i) for i in range(n))}


def test_crashes_retry_errors_fail_and_every_trial_lands_once(ray_local, tmp_path):
    trials = specs(6)
    store = ResultStore(tmp_path / "s.sqlite")
    store.register("t", list(trials.values()))
    events = []
    sched = Scheduler(store, trials, lambda name: ScriptedWorker.remote(str(tmp_path)), num_workers=2,
                      max_attempts=3, recycle_after=2, trial_timeout_s=60,
                      on_event=lambda kind, tid, info: events.append((kind, trials[tid].episode)))
    state = sched.run(list(trials))
    by_ep = {s.episode: tid for tid, s in trials.items()}
    assert state.done == {by_ep[i] for i in (0, 1, 3, 4, 5)}
    assert state.failed == {by_ep[2]}
    assert ("retry", 1) in events and ("failed", 2) in events
    rows = {r[0]: r for r in store.db.execute("SELECT trial_id, status, attempts, error FROM trials")}
    assert rows[by_ep[1]][1:3] == ("ok", 2)  # died once, then landed
    assert rows[by_ep[2]][1] == "failed" and "no object" in rows[by_ep[2]][3]
    assert len(store.results()) == 5 and sorted(e for k, e in events if k == "ok") == [0, 1, 3, 4, 5]
    # a second scheduler over the finished trials has nothing to do
    assert store.todo([by_ep[i] for i in (0, 1, 3, 4, 5)], max_attempts=3) == []


def test_a_sweep_needing_fewer_workers_hands_the_rest_on_unused_and_a_last_sweep_kills_them(ray_local, tmp_path):
    """Three sweeps of one call: two trials, one, then two. The one-trial sweep runs on one of the two
    workers it was handed and passes both on, so the third starts none (a new worker builds its envs again)."""
    trials = specs(6)
    ids = [t for t, s in trials.items() if s.episode in (0, 3, 4, 5)]  # episodes that neither crash nor raise
    store = ResultStore(tmp_path / "s.sqlite")
    store.register("t", [trials[t] for t in ids])
    spawned = []

    def make(name):
        spawned.append(name)
        return ScriptedWorker.remote(str(tmp_path))

    def sweep(run, workers, keep):
        sched = Scheduler(store, trials, make, num_workers=2, max_attempts=1, recycle_after=10,
                          trial_timeout_s=60, workers=workers)
        sched.run(run, keep_workers=keep)
        return sched.idle

    first = sweep(ids[:2], [], keep=True)
    assert spawned == ["sim-1", "sim-2"] and len(first) == 2
    second = sweep(ids[2:3], first, keep=True)
    assert {s.name for s in second} == {"sim-1", "sim-2"} and spawned == ["sim-1", "sim-2"]
    actors = [s.actor for s in second]
    assert sweep(ids[3:], second, keep=False) == [] and spawned == ["sim-1", "sim-2"]
    assert len(store.results()) == 4
    for actor in actors:  # the call's last sweep killed both
        with pytest.raises(ray.exceptions.RayActorError):
            ray.get(actor.run_trial.remote(trials[ids[0]].to_json()), timeout=30)


def test_a_sweep_starts_replicas_only_for_the_policies_its_trials_left_run(ray_local, tmp_path):
    from orchestrator.config import SweepConfig
    from orchestrator.grid import expand
    from orchestrator.sweep import start_services
    from tests.conftest import CHECKPOINT

    cfg = SweepConfig.model_validate(dict(
        name="two", store=str(tmp_path / "s.sqlite"), tasks=["pick_cube"], episodes=1,
        policies={"a": str(CHECKPOINT), "b": str(CHECKPOINT)}, grid={"method": ["base"]},
        resources={"policy_placement": "replica"}))
    left = [s for s in expand(cfg) if s.policy == "b"]
    policies, masker, _, _ = start_services(cfg, left)
    try:
        assert set(policies) == {"b"} and masker is None
    finally:
        for actor in policies.values():
            ray.kill(actor, no_restart=True)


def test_masker_service_actor_keeps_one_session_per_trial(ray_local):
    import numpy as np

    from orchestrator.actors import MaskerService
    from tests.test_masker import toy_obs

    service = MaskerService.options(num_cpus=0.25, resources={"masker": 1}).remote(1)
    opts = {"annotator": "box", "tracker": "opencv", "inpainter": "telea", "beta": 0.0, "strategy": "all", "seed": 0}
    ray.get(service.reset.remote("t1", "track2mask", opts, toy_obs(), "pick up the red cube", ("red cube",)),
            timeout=60)
    ray.get(service.reset.remote("t2", "track2mask", {**opts, "annotator": "gt"}, toy_obs(),
                                 "pick up the green cube", ("green cube",)), timeout=60)
    r1 = ray.get(service.mask.remote("t1", toy_obs(1)), timeout=60)
    r2 = ray.get(service.mask.remote("t2", toy_obs(1)), timeout=60)
    assert r1.ok and r1.masks["cam"][12, 12] and not r1.masks["cam"][33, 33]
    assert r2.ok and r2.masks["cam"][33, 33] and not r2.masks["cam"][12, 12]
    assert set(r1.timings) >= {"track_ms", "inpaint_ms"} and isinstance(r1.masked.images["cam"], np.ndarray)
    ray.get(service.close.remote("t1"), timeout=60)
    with pytest.raises(ray.exceptions.RayTaskError, match="session t1 is gone"):
        ray.get(service.mask.remote("t1", toy_obs(2)), timeout=60)
    ray.kill(service)


def test_step_watchdog_fires_only_when_the_beat_stops():
    import time

    from workers.runtime import StepWatchdog

    fired = []
    dog = StepWatchdog(0.3, on_expire=lambda: fired.append(time.monotonic()))
    for _ in range(5):
        dog.beat()
        time.sleep(0.1)
    assert not fired
    time.sleep(0.8)
    assert len(fired) == 1
    dog.beat()
    dog.disarm()
    time.sleep(0.6)
    assert len(fired) == 1


LOCAL_HEAD = """
import ray
from orchestrator.config import load_config
from orchestrator.sweep import init_ray
init_ray(load_config("configs/quickstart.yaml"))
print(sorted(ray._private.worker._global_node.all_processes))
ray.shutdown()
"""


def test_a_local_session_starts_neither_the_autoscaler_monitor_nor_the_api_server():
    """No autoscaler on one machine, no dashboard unless asked: ray.init leaves both processes out (the
    monitor alone held ray.shutdown 1.0 s), and asking for Ray's dashboard puts Ray's own methods back."""
    import subprocess
    import sys

    from ray._private import node

    from orchestrator.sweep import _head_processes
    from tests.conftest import ROOT

    run = subprocess.run([sys.executable, "-c", LOCAL_HEAD], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    started = run.stdout.strip().splitlines()[-1]
    assert "'gcs_server'" in started and "'raylet'" in started
    assert "'monitor'" not in started and "api_server" not in started and "'dashboard'" not in started
    originals = node.Node.start_monitor, node.Node.start_api_server
    try:
        _head_processes(dashboard=False)
        assert node.Node.start_monitor._pcd_original is originals[0]
        _head_processes(dashboard=True)
        assert (node.Node.start_monitor, node.Node.start_api_server) == originals
    finally:
        node.Node.start_monitor, node.Node.start_api_server = originals
