"""Ray actors: thin shells around the plain classes in workers/ (Ray is transport).

PolicyReplica hosts a policy + PCD decoder; MaskerService hosts one masker session per running
trial (tracker state is per episode); SimulatorWorker owns one ManiSkill env per task and runs
whole episodes, calling the other two. Every remote wait has a timeout.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import ray
from ray.exceptions import GetTimeoutError, RayActorError, RayTaskError

CALL_TIMEOUT_S = 60.0


class RetryableTrialError(RuntimeError):
    """The trial broke because a service did (a replica died or restarted, a call timed out), not
    because of the trial itself: the scheduler runs it again."""


class PolicyReplicaImpl:
    """A policy + PCD decoder behind a dynamic batcher: concurrent simulator workers' requests are
    decided together (one image-encoding pass, one batched sampler run). An async actor, so it
    accepts requests while a batch computes."""

    def __init__(self, family: str, checkpoint: str, threads: int = 1, batching: dict | None = None):
        from workers.batching import BatchingConfig, DynamicBatcher
        from workers.pcd.plugin import agent_for
        from workers.policies import load_policy
        from workers.runtime import set_threads

        set_threads(threads)
        policy = load_policy(family, checkpoint)
        self.agent = agent_for(policy)  # token vs sample contract
        self.batcher = DynamicBatcher(self.agent.act_many, BatchingConfig(**(batching or {})))

    async def act(self, obs, masked_obs, instruction, decoder):
        action, info = await self.batcher.submit((obs, masked_obs, instruction, decoder))
        info["policy_rss_mb"] = _rss_mb()  # the replica's resident memory, shared by the trials it serves
        return action, info

    def pid(self) -> int:
        return os.getpid()


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


class MaskerServiceImpl:
    def __init__(self, threads: int = 1):
        import cv2

        cv2.setNumThreads(threads)
        self.sessions: dict[str, object] = {}

    def reset(self, key: str, name: str, options: dict, first_obs, instruction: str, objects) -> None:
        from workers.maskers import MASKERS

        masker = MASKERS.get(name)(**options)
        masker.reset(first_obs, instruction, tuple(objects))
        self.sessions[key] = masker

    def mask(self, key: str, obs):
        if key not in self.sessions:
            raise RetryableTrialError(f"masker session {key} is gone (the service restarted)")
        return self.sessions[key].mask(obs)

    def close(self, key: str) -> None:
        self.sessions.pop(key, None)


class RemoteAgent:
    """The agent contract over a PolicyReplica handle."""

    def __init__(self, handle):
        self.handle = handle

    def act(self, obs, masked_obs, instruction, decoder):
        return ray.get(self.handle.act.remote(obs, masked_obs, instruction, decoder), timeout=CALL_TIMEOUT_S)


class RemoteMasker:
    """The masker contract over a MaskerService handle, for one trial's session."""

    def __init__(self, handle, key: str, name: str, options: dict):
        self.handle, self.key, self.name, self.options = handle, key, name, options

    def reset(self, first_obs, instruction, objects) -> None:
        ray.get(self.handle.reset.remote(self.key, self.name, self.options, first_obs, instruction, objects),
                timeout=CALL_TIMEOUT_S)

    def mask(self, obs):
        return ray.get(self.handle.mask.remote(self.key, obs), timeout=CALL_TIMEOUT_S)

    def close(self) -> None:
        self.handle.close.remote(self.key)


class SimulatorWorkerImpl:
    def __init__(self, policies: dict, masker, image_size: int = 128, artifacts: str | None = None,
                 masker_options: dict | None = None, frames: bool = False, traces: bool = False,
                 step_timeout_s: float = 120.0):
        from workers.runtime import ensure_render_env, set_threads

        ensure_render_env(reexec=False)
        set_threads(1)
        self.policies, self.masker, self.image_size = policies, masker, image_size
        self.artifacts = artifacts  # frames go to <artifacts>/<trial id>.npz, traces to traces/<trial id>.parquet
        self.masker_options = masker_options or {}
        self.frames, self.traces = frames and artifacts is not None, traces and artifacts is not None
        from workers.runtime import StepWatchdog

        self.watchdog = StepWatchdog(step_timeout_s)  # a step that hangs kills this worker: the trial re-runs
        self.sims: dict[str, object] = {}
        self.trials_run = 0

    def _sim(self, task: str, shift: str):
        if (task, shift) not in self.sims:
            from workers.simulators.maniskill import ManiSkillSimulator

            self.sims[task, shift] = ManiSkillSimulator(task, image_size=self.image_size, shift=shift)
        return self.sims[task, shift]

    def run_trial(self, spec_json: str) -> dict:
        from orchestrator.spec import TrialSpec
        from workers.rollout import EpisodeSpec, rollout

        spec = TrialSpec.from_json(spec_json)
        masker = None
        if spec.uses_masker:
            masker = RemoteMasker(self.masker, spec.trial_id, "track2mask", spec.masker_options(self.masker_options))
        try:
            result = rollout(self._sim(spec.task, spec.shift), RemoteAgent(self.policies[spec.policy]), masker,
                             EpisodeSpec(seed=spec.seed, decoder=spec.decoder(), use_masker=masker is not None,
                                         window=spec.window(),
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
        return out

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
    import pyarrow as pa
    import pyarrow.parquet as pq

    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pylist([{"trial_id": spec.trial_id, **r} for r in rows])
    tmp = path.with_suffix(".tmp.parquet")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


PolicyReplica = ray.remote(PolicyReplicaImpl)
MaskerService = ray.remote(MaskerServiceImpl)
SimulatorWorker = ray.remote(SimulatorWorkerImpl)
