"""Ray actors: thin shells around the plain classes in workers/ (Ray is transport).

PolicyReplica hosts a policy + PCD decoder; MaskerService hosts one masker session per running
trial (tracker state is per episode); SimulatorWorker owns one ManiSkill env per task and runs
whole episodes, calling the other two. Every remote wait has a timeout.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import cv2
import numpy as np
import ray
from ray.exceptions import ActorUnavailableError, GetTimeoutError, RayActorError, RayTaskError

from orchestrator.spec import TrialSpec
from workers.batching import BatchingConfig, DynamicBatcher
from workers.maskers import MASKERS, STAGES, weights_option
from workers.pcd.build import agent_for, trial_decoder, trial_window
from workers.policies import load_policy
from workers.provenance import packages_hash
from workers.rollout import EpisodeSpec, rollout
from workers.runtime import StepWatchdog, ensure_render_env, set_threads
from workers.simulators.base import Observation
from workers.simulators.scenes import load_shift_file
from workers.simulators.tasks.simpler import assets_hash as task_assets_hash

CALL_TIMEOUT_S = 60.0
# how long a call that may be repeated waits for a service Ray is restarting: under the step watchdog's 120 s
# (resources.step_timeout_s), so a wait inside a step never reads as a hung worker
RESTART_WAIT_S = 60.0


def when_available(call, get=ray.get, sleep=time.sleep, clock=time.monotonic):
    """``get(call())``, for a call that may be submitted again: while the service is restarting (Ray's
    ActorUnavailableError), wait and resubmit, for up to RESTART_WAIT_S. A trial's retries start at once,
    while a killed service takes seconds to come back; without this, they spent every attempt on a service
    still restarting (tests/test_faults.py, on a loaded machine: a trial failed after 3 such attempts)."""
    deadline, delay = clock() + RESTART_WAIT_S, 0.25
    while True:
        try:
            return get(call(), timeout=CALL_TIMEOUT_S)
        except ActorUnavailableError:
            if clock() + delay > deadline:
                raise
            sleep(delay)
            delay = min(2 * delay, 5.0)


class RetryableTrialError(RuntimeError):
    """The trial broke because a service did (a replica died or restarted, a call timed out), not
    because of the trial itself: the scheduler runs it again."""


class PolicyReplicaImpl:
    """A policy + PCD decoder behind a dynamic batcher: concurrent simulator workers' requests are
    decided together (one image-encoding pass, one batched sampler run). An async actor, so it
    accepts requests while a batch computes."""

    def __init__(self, family: str, checkpoint: str, threads: int = 1, batching: dict | None = None):

        set_threads(threads)
        policy = load_policy(family, checkpoint)
        self.agent = agent_for(policy)  # token vs sample contract
        self.batcher = DynamicBatcher(self.agent.act_many, BatchingConfig(**(batching or {})))

    async def act(self, obs, masked_obs, instruction, decoder):
        action, info = await self.batcher.submit((obs, masked_obs, instruction, decoder))
        info["policy_rss_mb"] = _rss_mb()  # the replica's resident memory, shared by the trials it serves
        return action, info

    def observation_window(self) -> int:
        return int(getattr(self.agent, "observation_window", 1))

    def pid(self) -> int:
        return os.getpid()


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


class MaskerServiceImpl:
    def __init__(self, threads: int = 1):
        cv2.setNumThreads(threads)
        self.sessions: dict[str, object] = {}

    def reset(self, key: str, name: str, options: dict, first_obs, instruction: str, objects) -> None:
        masker = MASKERS.get(name)(**options)
        masker.reset(first_obs, instruction, tuple(objects))
        self.sessions[key] = masker

    def mask(self, key: str, obs):
        if key not in self.sessions:
            raise RetryableTrialError(f"masker session {key} is gone (the service restarted)")
        return self.sessions[key].mask(obs)

    def close(self, key: str) -> None:
        self.sessions.pop(key, None)


def policy_view(obs):
    """What a policy reads of an observation: images, proprio and the step, not the simulator's
    segmentation and ids (oracle data for maskers; tens of KB a step that a policy never needs)."""
    if obs is None:
        return None
    return Observation(images=obs.images, proprio=obs.proprio, step=obs.step,
                       history=tuple(policy_view(h) for h in obs.history))


class RemoteAgent:
    """The agent contract over a PolicyReplica handle: one round trip per step, carrying only what the
    policy reads. ``info["transport_ms"]``: the round trip less the replica's queue and compute time."""

    def __init__(self, handle):
        self.handle = handle
        self._window: int | None = None

    @property
    def observation_window(self) -> int:
        """How many observations the replica's policy reads a decision (asked once)."""
        if self._window is None:
            self._window = int(when_available(lambda: self.handle.observation_window.remote()))
        return self._window

    def act(self, obs, masked_obs, instruction, decoder):
        t0 = time.perf_counter()
        # a replica keeps no state between calls, so a restarting one is waited for at any step
        action, info = when_available(
            lambda: self.handle.act.remote(policy_view(obs), policy_view(masked_obs), instruction, decoder))
        wall = 1e3 * (time.perf_counter() - t0)
        compute = info.get("batch_ms", info.get("policy_ms", 0.0))
        info["transport_ms"] = max(0.0, wall - info.get("queue_ms", 0.0) - compute)
        return action, info


def masker_in_worker(placement: str, options: dict) -> bool:
    """Where a trial's masker runs: ``worker`` (in the simulator worker's process), ``actor`` (the masker
    service), or ``auto``: in the worker unless a stage needs model weights (workers.maskers.weights_option).
    Light stages cost ~1 ms a step in the worker, against 6-10 ms as an actor call carrying two frames."""
    if placement != "auto":
        return placement == "worker"
    return not any(options.get(stage) and weights_option(stage, options[stage]) for stage in STAGES)


class LocalMasker:
    """A masker in the simulator worker's own process (a crash in it is a worker death: the trial re-runs)."""

    def __init__(self, masker):
        self.masker = masker

    def reset(self, first_obs, instruction, objects) -> None:
        self.masker.reset(first_obs, instruction, tuple(objects))

    def mask(self, obs):
        return self.masker.mask(obs)

    def close(self) -> None:
        pass


class RemoteMasker:
    """The masker contract over a MaskerService handle, for one trial's session."""

    def __init__(self, handle, key: str, name: str, options: dict):
        self.handle, self.key, self.name, self.options = handle, key, name, options

    def reset(self, first_obs, instruction, objects) -> None:
        # nothing of the session exists yet, so a service Ray is restarting is waited for (a later call is not:
        # the restarted service lost the session, and the trial re-runs)
        when_available(lambda: self.handle.reset.remote(self.key, self.name, self.options, first_obs, instruction,
                                                        objects))

    def mask(self, obs):
        t0 = time.perf_counter()
        res = ray.get(self.handle.mask.remote(self.key, obs), timeout=CALL_TIMEOUT_S)
        wall = 1e3 * (time.perf_counter() - t0)
        res.timings["transport_ms"] = max(0.0, wall - sum(v for k, v in res.timings.items() if k != "annotate_ms"))
        return res

    def close(self) -> None:
        self.handle.close.remote(self.key)


class SimulatorWorkerImpl:
    """Runs whole trials. Its envs and the policies it loaded stay with it across the sweeps of one
    ``pcd sweep`` call (``configure`` gives it the next sweep's services and options)."""

    def __init__(self, policies: dict, masker, image_size: int = 128, **options):
        ensure_render_env(reexec=False)
        set_threads(1)
        self.image_size = image_size
        self.local_agents: dict[tuple[str, str], object] = {}  # (family, checkpoint) -> agent
        self.sims: dict[str, object] = {}
        self.trials_run = 0
        self.watchdog = StepWatchdog(120.0)  # a step that hangs kills this worker: the trial re-runs
        self.configure(policies, masker, **options)

    def configure(self, policies: dict, masker, artifacts: str | None = None, masker_options: dict | None = None,
                  frames: bool = False, traces: bool = False, step_timeout_s: float = 120.0,
                  masker_placement: str = "auto", shift_files: list[str] = ()) -> None:
        for f in shift_files:  # the config's extra scene shifts, by name, before any trial asks for one
            load_shift_file(f)
        # name -> a PolicyReplica handle, or (family, checkpoint) for a policy this worker loads itself
        self.policies, self.masker = policies, masker
        self.masker_placement = masker_placement  # auto | worker | actor (see masker_in_worker)
        self.artifacts = artifacts  # frames go to <artifacts>/<trial id>.npz, traces to traces/<trial id>.parquet
        self.masker_options = masker_options or {}
        self.frames, self.traces = frames and artifacts is not None, traces and artifacts is not None
        self.watchdog.timeout_s = step_timeout_s

    def _sim(self, task: str, shift: str):
        if (task, shift) not in self.sims:
            from workers.simulators.maniskill import ManiSkillSimulator  # lazy: ManiSkill, after the render env

            self.sims[task, shift] = ManiSkillSimulator(task, image_size=self.image_size, shift=shift)
        return self.sims[task, shift]

    def _agent(self, name: str):
        """The policy's agent: a round trip to its replica, or the policy loaded in this process."""
        where = self.policies[name]
        if not isinstance(where, tuple):
            return RemoteAgent(where)
        if where not in self.local_agents:
            self.local_agents[where] = agent_for(load_policy(*where))
        return self.local_agents[where]

    def run_trial(self, spec_json: str) -> dict:
        spec = TrialSpec.from_json(spec_json)
        started_at = time.time()
        masker = None
        if spec.uses_masker:
            options = spec.masker_options(self.masker_options)
            if self.masker is None or masker_in_worker(self.masker_placement, options):
                masker = LocalMasker(MASKERS.get("track2mask")(**options))
            else:
                masker = RemoteMasker(self.masker, spec.trial_id, "track2mask", options)
        try:
            sim, agent = self._sim(spec.task, spec.shift), self._agent(spec.policy)
            ready_at = time.time()  # env built and policy loaded: the episode starts running
            result = rollout(sim, agent, masker,
                             EpisodeSpec(seed=spec.seed, decoder=trial_decoder(spec), use_masker=masker is not None,
                                         window=trial_window(spec), max_steps=spec.max_steps,
                                         keep_frames=self.frames,
                                         keep_trace=self.traces), heartbeat=self.watchdog.beat)
        except (RayActorError, GetTimeoutError) as err:
            raise RetryableTrialError(f"a service failed mid-trial: {type(err).__name__}: {err}") from err
        except RayTaskError as err:
            if isinstance(err.cause, RetryableTrialError):
                raise RetryableTrialError(str(err.cause)) from err
            raise
        finally:
            self.watchdog.disarm()
            if masker is not None:
                masker.close()
        self.trials_run += 1
        if result.frames is not None:
            save_frames(Path(self.artifacts) / f"{spec.trial_id}.npz", result.frames)
        if result.trace is not None:
            save_trace(Path(self.artifacts) / "traces" / f"{spec.trial_id}.parquet", spec, result.trace)
        out = result.to_dict()
        out["worker_pid"] = os.getpid()
        out["started_at"] = started_at  # wall clock when the worker took the trial (start-up measurements)
        out["ready_at"] = ready_at  # ... and when its episode started running
        out["masker_in"] = None if masker is None else ("worker" if isinstance(masker, LocalMasker) else "actor")
        if getattr(sim, "stage", None) is not None:  # SIMPLER scenes: what stands in for missing assets
            out["stage"], out["gripper"] = sim.stage, sim.gripper
        out["provenance"] = {"packages": packages_hash(), "assets": task_assets_hash(sim.task)}  # the scheduler
        return out  # moves it beside the result (store.finish)

    def pid(self) -> int:
        return os.getpid()

    def exit(self) -> None:
        for sim in self.sims.values():
            sim.close()
        ray.actor.exit_actor()


def save_frames(path: Path, frames: dict) -> None:
    """``<camera>/<original|gt_mask|mask|masked>``, ``proprio`` and ``action`` arrays in one compressed
    npz, written atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    flat = {k: v for k, v in frames.items() if not isinstance(v, dict)}
    flat.update({f"{cam}/{kind}": arr for cam, kinds in frames.items() if isinstance(kinds, dict)
                 for kind, arr in kinds.items()})
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **flat)
    os.replace(tmp, path)


def save_trace(path: Path, spec, rows: list[dict]) -> None:
    """One row per step, with the trial id: `pyarrow.parquet.read_table(path)` or pandas reads it."""
    import pyarrow as pa  # lazy: only sweeps with save_traces write Parquet
    import pyarrow.parquet as pq  # lazy: pyarrow, only where traces are written

    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pylist([{"trial_id": spec.trial_id, **r} for r in rows])
    tmp = path.with_suffix(".tmp.parquet")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


PolicyReplica = ray.remote(PolicyReplicaImpl)
MaskerService = ray.remote(MaskerServiceImpl)
SimulatorWorker = ray.remote(SimulatorWorkerImpl)
