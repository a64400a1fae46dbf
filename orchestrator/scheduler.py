"""A small event loop on Ray core: bounded in-flight trials, retries, worker recycling, exactly-once.

Phases of one ``step()``: submit (idle workers take pending trials), wait (``ray.wait`` with a
timeout), collect (store results, retry or fail trials of dead workers), recycle (retire workers
that ran ``recycle_after`` trials or died). Trial-state sets: pending, in_flight, done, failed;
their invariants are asserted every step.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field

import ray
from ray.exceptions import GetTimeoutError, RayActorError, RayTaskError

from orchestrator.spec import TrialSpec
from orchestrator.store import ResultStore


@dataclass
class WorkerSlot:
    actor: object
    name: str
    trials_run: int = 0


@dataclass
class TrialState:
    pending: deque = field(default_factory=deque)
    in_flight: dict = field(default_factory=dict)  # ObjectRef -> (trial_id, WorkerSlot, started)
    done: set = field(default_factory=set)
    failed: set = field(default_factory=set)
    retry_at: dict = field(default_factory=dict)  # trial_id -> monotonic time before which it waits


class Scheduler:
    def __init__(self, store: ResultStore, specs: dict[str, TrialSpec], make_worker, *, num_workers: int,
                 max_attempts: int, recycle_after: int, trial_timeout_s: float, on_event=None,
                 workers: list[WorkerSlot] | None = None, code: dict | None = None):
        """``workers``: live slots handed over by an earlier sweep of the same call (see ``run``). ``code``:
        the driver's code version (workers.provenance), stored with every trial it finishes, beside the
        package set and assets the worker reports in its result's ``provenance``."""
        self.store, self.specs, self.make_worker = store, specs, make_worker
        self.code = code
        self.num_workers, self.max_attempts = num_workers, max_attempts
        self.recycle_after, self.trial_timeout_s = recycle_after, trial_timeout_s
        self.on_event = on_event or (lambda kind, trial_id, info: None)
        self.idle: list[WorkerSlot] = list(workers or [])
        self.spare: list[WorkerSlot] = []  # handed-over workers this sweep has no use for, kept for the next
        self.state = TrialState()
        self._spawned = max((int(w.name.rsplit("-", 1)[-1]) for w in self.idle), default=0)

    # -- lifecycle -------------------------------------------------------------------------
    def run(self, trial_ids: list[str], keep_workers: bool = False) -> TrialState:
        """Run ``trial_ids`` to the end. With ``keep_workers`` the live idle workers of a sweep that
        ended normally stay in ``self.idle`` for the caller to hand to the next one, those this sweep
        had no use for among them (a one-trial sweep between two larger ones would otherwise make the
        next one start a worker and build its envs again); otherwise (and always after an error or
        Ctrl-C) every worker is killed."""
        self.state.pending.extend(trial_ids)
        wanted = min(self.num_workers, len(trial_ids))
        self.idle, self.spare = self.idle[:wanted], self.idle[wanted:]
        if not keep_workers:
            self._kill(self.spare)
            self.spare = []
        while len(self.idle) < wanted:
            self.idle.append(self._spawn())
        finished = False
        try:
            while self.state.pending or self.state.in_flight:
                self.step()
            finished = True
        finally:
            if finished and keep_workers:
                self.idle.extend(self.spare)
                self.spare = []
            else:
                self.shutdown()
        return self.state

    def shutdown(self) -> None:
        """Kill every worker; in-flight trials stay 'running' in the store and are re-run on resume."""
        self._kill([slot for _, slot, _ in self.state.in_flight.values()] + self.idle + self.spare)
        self.idle, self.spare = [], []

    @staticmethod
    def _kill(slots: list[WorkerSlot]) -> None:
        for slot in slots:
            ray.kill(slot.actor, no_restart=True)

    def _spawn(self) -> WorkerSlot:
        self._spawned += 1
        name = f"sim-{self._spawned}"
        return WorkerSlot(self.make_worker(name), name)

    # -- one turn of the loop --------------------------------------------------------------
    def step(self) -> None:
        self._submit()
        ready = self._wait()
        for ref in ready:
            self._collect(ref)
        self._check_invariants()

    def _submit(self) -> None:
        now = time.monotonic()
        deferred = []
        while self.idle and self.state.pending:
            trial_id = self.state.pending.popleft()
            if self.state.retry_at.get(trial_id, 0) > now:
                deferred.append(trial_id)
                continue
            slot = self.idle.pop()
            self.store.start(trial_id, slot.name)
            ref = slot.actor.run_trial.remote(self.specs[trial_id].to_json())
            self.state.in_flight[ref] = (trial_id, slot, now)
            self.on_event("started", trial_id, {"worker": slot.name})
        self.state.pending.extendleft(reversed(deferred))

    def _wait(self) -> list:
        if not self.state.in_flight:
            time.sleep(0.05)  # only retries waiting out their backoff
            return []
        ready, _ = ray.wait(list(self.state.in_flight), num_returns=1, timeout=1.0)
        now = time.monotonic()
        for ref, (_, slot, started) in list(self.state.in_flight.items()):
            if ref not in ready and now - started > self.trial_timeout_s:
                ray.kill(slot.actor, no_restart=True)  # a hung worker is a dead worker
        return ready

    def _collect(self, ref) -> None:
        trial_id, slot, _ = self.state.in_flight.pop(ref)
        try:
            result = ray.get(ref, timeout=30)
        except RayTaskError as err:  # the trial raised: deterministic unless a service broke under it
            retry = type(err.cause).__name__ == "RetryableTrialError"
            self._give_up_or_retry(trial_id, f"{type(err.cause).__name__}: {err.cause}", retry=retry)
            self._release(slot, dead=False)
            return
        except (RayActorError, GetTimeoutError) as err:  # the worker died or hung: retry elsewhere
            self._give_up_or_retry(trial_id, f"worker {slot.name} lost: {type(err).__name__}", retry=True)
            self._release(slot, dead=True)
            return
        provenance = {"code": self.code, **result.pop("provenance", {})}
        if self.store.finish(trial_id, result, provenance):
            self.on_event("ok", trial_id, result)
        self.state.done.add(trial_id)
        slot.trials_run += 1
        self._release(slot, dead=False)

    def _give_up_or_retry(self, trial_id: str, error: str, retry: bool) -> None:
        attempts = self.store.attempts(trial_id)
        final = not retry or attempts >= self.max_attempts
        self.store.fail(trial_id, error, final=final)
        if final:
            self.state.failed.add(trial_id)
            self.on_event("failed", trial_id, {"error": error})
        else:
            self.state.retry_at[trial_id] = time.monotonic() + min(30.0, 2.0 ** attempts)
            self.state.pending.append(trial_id)
            self.on_event("retry", trial_id, {"error": error, "attempts": attempts})

    def _release(self, slot: WorkerSlot, dead: bool) -> None:
        if dead or slot.trials_run >= self.recycle_after:
            if not dead:
                ray.kill(slot.actor, no_restart=True)
            if self.state.pending:  # a dead actor never goes back into the pool
                self.idle.append(self._spawn())
            return
        self.idle.append(slot)

    def _check_invariants(self) -> None:
        flying = {t for t, _, _ in self.state.in_flight.values()}
        pending = set(self.state.pending)
        assert not (flying & pending), "a trial is both pending and in flight"
        assert not (self.state.done & (flying | pending)), "a finished trial was scheduled again"
        assert not (self.state.failed & (flying | pending)), "a failed trial was scheduled again"
