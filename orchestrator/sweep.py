"""`pcd sweep`: config -> grid -> store -> Ray actors -> scheduler -> table.

Re-running the same command resumes: finished trials are skipped (the store is the ledger), trials a
killed driver left 'running' go back to pending, and a finished sweep prints its table at once.
"""

from __future__ import annotations

import importlib
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

import psutil

from orchestrator.config import SweepConfig, is_remote
from orchestrator.grid import axis_sizes, expand
from orchestrator.methods import METHODS
from orchestrator.progress import Progress
from orchestrator.report.cells import reading, summarise
from orchestrator.report.provenance import mixed_cells, warning_lines
from orchestrator.report.tables import format_table
from orchestrator.spec import TrialSpec
from orchestrator.store import ResultStore, store_lock
from orchestrator.tracking import Tracker
from workers.maskers import STAGES, weights_option
from workers.provenance import code_version


def dry_run(cfg: SweepConfig, sample: int = 5) -> str:
    specs = expand(cfg)
    lines = [f"sweep '{cfg.name}': {len(specs)} trials -> {cfg.store}",
             "axes: " + ", ".join(f"{k}={v}" for k, v in axis_sizes(cfg).items())]
    lines += [f"  {s.trial_id}  {s.to_json()}" for s in specs[:sample]]
    return "\n".join(lines)


SIMULATOR_GB = 1.0  # one simulator worker's resident memory (BENCHMARKS.md: 0.86-1.19 GB at SIMPLER's camera)
RESERVED_GB = 2.0  # the driver, Ray's own processes and the policy replicas


def machine_capacity() -> tuple[int, float]:
    """This machine's cores and available memory in GB."""
    return os.cpu_count() or 1, psutil.virtual_memory().available / 1e9


def simulator_cap(cfg: SweepConfig, oversubscribe: bool = False) -> tuple[SweepConfig, str | None]:
    """``resources.simulators`` checked against what runs them. A local run (no RAY_ADDRESS) is capped at the
    workers this machine's cores (``simulator_cpus`` each) and available memory (SIMULATOR_GB each, less
    RESERVED_GB) hold, unless ``oversubscribe``; a cluster's count is checked when Ray is up (init_ray).
    Returns the config to run and the one line that says what was done (None: nothing to say)."""
    asked = cfg.resources.simulators
    if os.environ.get("RAY_ADDRESS"):
        return cfg, None
    cores, mem = machine_capacity()
    fits = max(1, min(int(cores // cfg.resources.simulator_cpus), int((mem - RESERVED_GB) // SIMULATOR_GB)))
    if asked <= fits:
        return cfg, None
    why = f"{cores} cores, {mem:.1f} GB available: room for {fits} simulator worker(s) at " \
          f"{cfg.resources.simulator_cpus:g} CPU and ~{SIMULATOR_GB:g} GB each"
    if oversubscribe:
        return cfg, f"resources.simulators: {asked} kept (--oversubscribe), on {why}"
    capped = cfg.model_copy(update={"resources": cfg.resources.model_copy(update={"simulators": fits})})
    return capped, f"resources.simulators: {asked} capped at {fits} ({why}; --oversubscribe runs {asked})"


def policy_in_replica(cfg: SweepConfig, checkpoint: str) -> bool:
    """See ``resources.policy_placement``: a remote (ws://) policy is already a server, so it never needs a
    replica; "auto" keeps local checkpoints in the simulator workers on a local run."""
    placement = cfg.resources.policy_placement
    if placement == "auto":
        return bool(os.environ.get("RAY_ADDRESS")) and not is_remote(checkpoint)
    return placement == "replica"


def needs_masker_actor(cfg: SweepConfig) -> bool:
    """Whether any trial's masker runs in the masker actor (see resources.masker_placement); read off the
    grids' masking axes, without expanding them."""
    placement = cfg.resources.masker_placement
    masked = [g for g in cfg.grids if any(METHODS.get(m).masks for m in g.method)]
    if placement != "auto":
        return placement == "actor" and bool(masked)
    return any(unit and weights_option(stage, unit) for g in masked for stage in STAGES for unit in getattr(g, stage))


def cpus_needed(cfg: SweepConfig) -> float:
    r = cfg.resources
    replicas = sum(policy_in_replica(cfg, ckpt) for ckpt in cfg.policies.values())
    return r.simulators * r.simulator_cpus + replicas * r.policy_cpus + \
        (r.masker_cpus if needs_masker_actor(cfg) else 0.0)


def init_ray(*cfgs: SweepConfig) -> None:
    """Start Ray (or join a cluster) for the sweeps ``cfgs`` of one call, sized for the largest."""
    import ray  # lazy: Ray takes a second to import, and a dry run never starts it

    needed = max(cpus_needed(c) for c in cfgs)
    if os.environ.get("RAY_ADDRESS"):  # inside `ray job submit` or pointed at a cluster
        ray.init(address=os.environ["RAY_ADDRESS"], log_to_driver=False)
        resources = ray.cluster_resources()
        total, mem = resources.get("CPU", 0), resources.get("memory", 0) / 1e9
        sims = max(c.resources.simulators for c in cfgs)
        if total < needed or (mem and mem < sims * SIMULATOR_GB):
            print(f"warning: the sweep's actors ask for {needed:g} CPUs and {sims} simulator worker(s) need "
                  f"~{sims * SIMULATOR_GB:g} GB; the cluster has {total:g} CPUs and {mem:.1f} GB now: simulator "
                  "workers wait until an autoscaler adds nodes", file=sys.stderr)
        return
    # Ray's CPUs are logical. Locally, give it at least what the actors ask for (each runs one thread):
    # several policy replicas on a 2-core machine then share the cores instead of leaving a simulator
    # worker unplaceable for ever. Replicas of one sweep may still be going while the next one's start:
    # the policy slots add up over the sweeps.
    num_cpus = max(os.cpu_count() or 2, math.ceil(needed))
    dashboard = any(c.resources.ray_dashboard for c in cfgs)
    _head_processes(dashboard)
    ray.init(address="local", num_cpus=num_cpus, include_dashboard=dashboard, log_to_driver=False,
             resources={"simulator": max(c.resources.simulators for c in cfgs),
                        "policy": sum(len(c.policies) for c in cfgs), "masker": len(cfgs)},
             _node_ip_address="127.0.0.1")


class RaySession:
    """Ray for the sweeps of one ``pcd sweep`` call: started at the first sweep with trials to run, sized
    for all of them, shut down once at the end. Simulator workers pass from one sweep to the next with
    their envs and loaded policies (``SimulatorWorker.configure`` gives them the next sweep's services),
    so each later sweep skips ray.init, worker start-up and the env builds it shares."""

    def __init__(self, cfgs: list[SweepConfig]):
        self.cfgs, self.started, self.workers = cfgs, False, []

    def start(self) -> None:
        if not self.started:
            init_ray(*self.cfgs)
            self.started = True

    def close(self) -> None:
        import ray  # lazy: Ray (a second to import), only where a cluster is used

        self.workers = []
        if self.started:
            ray.shutdown()
            self.started = False


def _head_processes(dashboard: bool) -> None:
    """Two of the processes Ray (2.x) starts on a local head are of no use to a local sweep unless
    ``resources.ray_dashboard`` asks for Ray's dashboard, so this driver's ``ray.init`` leaves them out:
    - the dashboard's API server, started even with ``include_dashboard=False``, which ``ray.init`` waits for
      (1-1.8 s measured here);
    - the autoscaler's monitor (there is no autoscaler on one machine): its start-up is a Python process
      importing Ray beside the simulator workers', and ``ray.shutdown`` waits 1.0 s for it to exit (shutdown
      1.1-1.4 s -> 0.15-0.35 s, three runs each way). A cluster's head (`ray start`) keeps its own.
    Ray's internals are not an API: where they differ, nothing is changed."""
    from ray._private import node  # lazy: Ray (a second to import), only where a cluster is used

    for method in ("start_api_server", "start_monitor"):
        current = getattr(node.Node, method, None)
        if current is None:
            continue
        original = getattr(current, "_pcd_original", current)
        if dashboard:
            setattr(node.Node, method, original)
        elif current is original:
            def skipped(self, **kwargs) -> None:
                return None

            skipped._pcd_original = original
            setattr(node.Node, method, skipped)


def start_services(cfg: SweepConfig, trials: list[TrialSpec] | None = None):
    """The sweep's policy replicas, masker service and worker factory, for ``trials`` (default: all of them):
    a replica is started only for a policy some of them run (a resumed sweep whose trials left are one
    policy's loads no other checkpoint)."""
    from orchestrator.actors import MaskerService, PolicyReplica, SimulatorWorker  # lazy: the actors import Ray

    r = cfg.resources
    needed = set(cfg.policies) if trials is None else {t.policy for t in trials}
    # A batch never needs more rows than there are simulator workers to send them: capping max_batch there
    # closes a batch as soon as every worker is in (one worker: no batching, no waiting at all).
    batching = {**r.batching.model_dump(), "max_batch": min(r.batching.max_batch, r.simulators)}
    # Replicas restart when they die; a stateless policy call is simply retried against the new one.
    policies = {name: PolicyReplica.options(num_cpus=r.policy_cpus, resources={"policy": 1},
                                            max_restarts=-1, max_task_retries=-1).remote(
                                                cfg.family(name), ckpt, r.policy_threads, batching)
                if policy_in_replica(cfg, ckpt) else (cfg.family(name), ckpt)
                for name, ckpt in cfg.policies.items() if name in needed}
    # The masker actor (only where a trial needs it, see masker_placement) restarts too, but its
    # per-episode sessions are lost: those trials are re-run.
    masker = MaskerService.options(num_cpus=r.masker_cpus, resources={"masker": 1},
                                   max_restarts=-1, max_task_retries=0).remote(1) if needs_masker_actor(cfg) else None

    options = dict(artifacts=str(cfg.artifacts_dir), masker_options=cfg.masker_options, frames=cfg.save_frames,
                   traces=cfg.save_traces, step_timeout_s=r.step_timeout_s, masker_placement=r.masker_placement,
                   shift_files=list(cfg.shift_files))

    def make_worker(name: str):
        return SimulatorWorker.options(num_cpus=r.simulator_cpus, resources={"simulator": 1},
                                       max_restarts=0, max_task_retries=0).remote(policies, masker, **options)

    def configure(actor) -> None:  # a worker handed over from the call's previous sweep
        actor.configure.remote(policies, masker, **options)  # runs before any trial sent after it

    return policies, masker, make_worker, configure


INTERRUPTED = {2: 130, 15: 143}  # the exit status of a sweep stopped by SIGINT (Ctrl-C) or SIGTERM: 128 + signal


_LAST_SIGNAL: dict[str, int] = {}  # the stop signal the handlers saw (ray.get re-raises a plain KeyboardInterrupt)


class Stopped(KeyboardInterrupt):
    """SIGTERM, the signal `timeout`, `docker stop`, systemd and cluster schedulers stop a job with: handled
    like Ctrl-C (stop taking trials, keep the finished ones), and the sweep exits 143."""


def _stop_on_signals() -> None:
    """Ctrl-C and SIGTERM both stop the sweep cleanly (KeyboardInterrupt), also when a shell started
    the driver in the background with SIGINT ignored. Called again after ray.init, which installs its own
    SIGTERM handler (a stack dump and exit 1). Which signal it was is kept in ``_LAST_SIGNAL``: an
    exception raised inside ``ray.get`` reaches the caller as a plain KeyboardInterrupt."""
    def terminate(signum, frame):
        _LAST_SIGNAL["signum"] = signum
        raise Stopped

    def interrupt(signum, frame):
        _LAST_SIGNAL["signum"] = signum
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, interrupt)
    signal.signal(signal.SIGTERM, terminate)


def _import_in_background(module: str) -> None:
    threading.Thread(target=importlib.import_module, args=(module,), daemon=True, name=f"import {module}").start()


def run_order(specs: dict[str, TrialSpec]) -> list[str]:
    """Episode-major: every cell grows together, so a sweep stopped at any point leaves balanced, paired
    cells (episode k of every method done before episode k+1 of any) rather than some cells full and
    others empty. Within an episode, the config's order."""
    return sorted(specs, key=lambda tid: specs[tid].episode)


def members(run_ids: list[str], declared: SweepConfig | None) -> list[str]:
    """The trials a sweep is recorded as: the run's (``run_ids``), plus, when it runs at a scale, the
    whole study as declared. Two scales of one study can then share a store (diffusion first, the other
    families later) and the study keeps both; a cell removed from the config itself still leaves the study."""
    ids = list(run_ids)
    if declared is not None:
        seen = set(ids)
        ids += [s.trial_id for s in expand(declared) if s.trial_id not in seen]
    return ids


def run_sweep(cfg: SweepConfig, out=sys.stdout, declared: SweepConfig | None = None,
              session: RaySession | None = None, wait: bool = False) -> int:
    """Run every unfinished trial of ``cfg``; ``declared`` is the config before ``--scale`` (see members).
    ``session``: the call's Ray session when it runs several sweeps (else one of its own). One driver per
    store (``store_lock``): a second gets StoreBusyError, or with ``wait`` waits its turn."""
    with store_lock(cfg.store, wait=wait, out=out):
        return _run_sweep(cfg, out, declared, session)


def _register(cfg: SweepConfig, declared: SweepConfig | None, out) -> tuple[dict, ResultStore, list[str]]:
    """The sweep's trials registered and its membership recorded; returns them, the open store and what is left
    to run (one line says how many)."""
    specs = {s.trial_id: s for s in expand(cfg)}
    store = ResultStore(cfg.store)
    new = store.register(cfg.name, list(specs.values()))
    store.record_sweep(cfg.name, cfg.study, cfg.model_dump_json(), members(list(specs), declared))
    store.release_running()
    todo = store.todo(run_order(specs), cfg.resources.max_attempts)
    print(f"sweep '{cfg.name}': {len(specs)} trials ({new} new, {len(specs) - len(todo)} already finished, "
          f"{len(todo)} to run) -> {cfg.store}", file=out, flush=True)
    return specs, store, todo


def _run_sweep(cfg: SweepConfig, out, declared: SweepConfig | None, session: RaySession | None) -> int:
    from orchestrator.scheduler import Scheduler  # lazy: it imports Ray (a dry run and pcd status never start it)

    specs, store, todo = _register(cfg, declared, out)
    status = 0
    own = session is None
    session = session or RaySession([cfg])
    if todo:
        started = time.time()
        _LAST_SIGNAL.clear()
        _stop_on_signals()
        _import_in_background("scipy.stats")  # the table's intervals; overlaps ray.init's waits
        session.start()
        _stop_on_signals()  # ray.init replaced the SIGTERM handler
        progress = Progress(len(todo), out)
        tracker = Tracker(cfg.tracking.wandb, cfg.tracking.project, cfg.name, cfg.model_dump(),
                          Path(cfg.store).parent)

        def on_event(kind: str, trial_id: str, info: dict) -> None:
            progress.event(kind, trial_id, info)
            if kind == "ok":
                tracker.trial(specs[trial_id], info)

        handed, session.workers = session.workers, []  # a worker lost below is never handed on
        try:
            _, _, make_worker, configure = start_services(cfg, [specs[t] for t in todo])
            for slot in handed:
                configure(slot.actor)
            sched = Scheduler(store, specs, make_worker, num_workers=cfg.resources.simulators,
                              max_attempts=cfg.resources.max_attempts,
                              recycle_after=cfg.resources.recycle_after,
                              trial_timeout_s=cfg.resources.trial_timeout_s, on_event=on_event, workers=handed,
                              code=code_version())
            sched.run(todo, keep_workers=not own)
            session.workers = [] if own else sched.idle
        except KeyboardInterrupt:
            signum = _LAST_SIGNAL.get("signum", 2)
            print(f"\n{'terminated (SIGTERM)' if signum == 15 else 'interrupted'}: finished trials are "
                  "stored; run the same command to resume", file=out)
            status = INTERRUPTED[signum]
        finally:
            progress.close()
            if own or status in INTERRUPTED.values():
                session.close()
        ran = progress.counts["ok"] + progress.counts["failed"]
        print(f"ran {ran} of {len(todo)} trials in {time.time() - started:.0f}s", file=out)
    status = exit_status(store, list(specs), interrupted=status in INTERRUPTED.values(), stop_status=status)
    cells = _print_outcome(store, cfg.name, specs, out)
    if todo:
        tracker.finish(cells)
    store.close()
    return status


def _print_outcome(store: ResultStore, name: str, specs: dict[str, TrialSpec], out) -> list[dict]:
    """The sweep's table, its reading against the base and its failed trials; returns the table's cells."""
    results = [(s, r) for s, r in store.results() if s.trial_id in specs]
    cells = summarise(results)
    print(format_table(cells), file=out)
    print(reading(results), file=out)
    for trial_id, attempts, error in store.failures(name):
        if trial_id in specs:
            print(f"  trial {trial_id} (attempts {attempts}): {error.splitlines()[-1] if error else ''}", file=out)
    return cells


def exit_status(store: ResultStore, trial_ids: list[str], interrupted: bool, stop_status: int = 130) -> int:
    """The README's exit-code table: 130 when interrupted (Ctrl-C) and 143 when terminated (SIGTERM):
    ``stop_status``; finished trials kept, the same command resumes. 1 when any of the sweep's trials failed,
    in this run or an earlier one (a resumed sweep does not rerun a trial whose retries are spent, but it has
    still failed), else 0. Bad input (2) never gets this far."""
    if interrupted:
        return stop_status
    return 1 if store.failed(trial_ids) else 0


def status_report(path: str | Path) -> str:
    """The store's progress and table, over the trials some sweep's config holds now; trials no config holds
    any more (a replaced checkpoint's, a dropped arm's) are counted on a line of their own, not tabled."""
    store = ResultStore(path, readonly=True)
    try:
        counts, outside = store.counts(current=True), store.outside()
        lines = [f"{path}: {sum(counts.values())} trials: " + _by_status(counts)]
        if outside:
            lines.append(f"  and {sum(outside.values())} that no sweep's config holds any more (an earlier version "
                         "of a config: a replaced checkpoint, a dropped arm), kept, not tabled: "
                         + _by_status(outside))
        lines.append(format_table(summarise(store.results(current=True))))
        lines += warning_lines(mixed_cells(store, current=True))
    finally:
        store.close()
    return "\n".join(lines)


def _by_status(counts) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
