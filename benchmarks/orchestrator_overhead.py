"""Orchestrator cost. Two measurements, printed side by side:

1. ``--stub``: a 10,000-trial grid with a stub episode (returns at once): expand + register +
   schedule on Ray core + store + aggregate, wall time per phase on this machine.
2. ``--real N``: N real episodes (pick_cube, base and PCD alternating) through the orchestrator
   (local Ray, actors) vs a plain sequential loop over the same trials in one process; ratio and
   orchestration overhead as a share of episode time.

Usage: python benchmarks/orchestrator_overhead.py [--stub 10000] [--real 8]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import ray

from orchestrator.aggregate import summarise
from orchestrator.config import SweepConfig
from orchestrator.grid import expand
from orchestrator.scheduler import Scheduler
from orchestrator.store import ResultStore
from workers.runtime import PROJECT_ROOT, ensure_render_env, set_threads

CKPT = str(PROJECT_ROOT / "checkpoints" / "ar_pick_cube")
STUB_RESULT = {"success_any": True, "success_final": True, "first_success_step": 20, "steps": 50,
               "mask_failures": 0, "timings_ms": {"policy_ms": 0.0}, "changed_dims": 0}


@ray.remote(num_cpus=0.5)
class StubWorker:
    def run_trial(self, spec_json: str) -> dict:
        return STUB_RESULT


def sweep_config(episodes: int, store: str, methods=("base", "pcd")) -> SweepConfig:
    return SweepConfig.model_validate(dict(name="bench", store=store, tasks=["pick_cube"],
                                           policies={"ar": CKPT}, grid={"method": list(methods), "alpha": [1.0]},
                                           episodes=episodes))


def bench_stub(n: int, tmp: Path) -> None:
    t0 = time.perf_counter()
    cfg = sweep_config(n // 2, str(tmp / "stub.sqlite"))
    specs = {s.trial_id: s for s in expand(cfg)}
    t1 = time.perf_counter()
    store = ResultStore(cfg.store)
    store.register(cfg.name, list(specs.values()))
    t2 = time.perf_counter()
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False,
             _node_ip_address="127.0.0.1")
    t3 = time.perf_counter()
    Scheduler(store, specs, lambda name: StubWorker.remote(), num_workers=2, max_attempts=3,
              recycle_after=10**9, trial_timeout_s=60).run(list(specs))
    t4 = time.perf_counter()
    cells = summarise(store.results())
    t5 = time.perf_counter()
    ray.shutdown()
    assert sum(c.any_step.n for c in cells) == len(specs)
    print(f"stub grid, {len(specs)} trials, 2 stub workers:")
    for name, dt in [("expand", t1 - t0), ("register in store", t2 - t1), ("ray.init", t3 - t2),
                     ("schedule + store", t4 - t3), ("aggregate", t5 - t4)]:
        print(f"  {name:18s} {dt:7.2f} s")
    print(f"  per trial (schedule + store): {1e3 * (t4 - t3) / len(specs):.2f} ms")


def bench_real(n: int, tmp: Path) -> None:
    from orchestrator.sweep import init_ray, start_services
    from workers.maskers import Track2Mask
    from workers.pcd.plugin import PCDTokenAgent
    from workers.policies import load_policy
    from workers.rollout import EpisodeSpec, rollout
    from workers.simulators.maniskill import ManiSkillSimulator

    cfg = sweep_config(n // 2, str(tmp / "real.sqlite"))
    specs = {s.trial_id: s for s in expand(cfg)}

    set_threads(1)
    t0 = time.perf_counter()
    sim, agent = ManiSkillSimulator("pick_cube"), PCDTokenAgent(load_policy("ar", CKPT))
    t1 = time.perf_counter()
    for s in specs.values():
        rollout(sim, agent, Track2Mask() if s.method == "pcd" else None,
                EpisodeSpec(seed=s.seed, decoder=s.decoder(), use_masker=s.method == "pcd"))
    t2 = time.perf_counter()
    sim.close()

    store = ResultStore(cfg.store)
    store.register(cfg.name, list(specs.values()))
    t3 = time.perf_counter()
    init_ray(cfg)
    _, _, make_worker = start_services(cfg)
    t4 = time.perf_counter()
    Scheduler(store, specs, make_worker, num_workers=1, max_attempts=1, recycle_after=10**9,
              trial_timeout_s=600).run(list(specs))
    t5 = time.perf_counter()
    ray.shutdown()
    steps = sum(r["steps"] for _, r in store.results())
    plain, orch = t2 - t1, t5 - t4
    print(f"real episodes: {len(specs)} trials ({steps} steps), 1 simulator worker")
    print(f"  plain loop in one process  {plain:7.2f} s  (+ {t1 - t0:.1f} s env + policy start)")
    print(f"  orchestrator (Ray actors)  {orch:7.2f} s  (+ {t4 - t3:.1f} s ray.init + actor start; env start inside)")
    print(f"  ratio orchestrator / plain {orch / plain:7.2f}x; overhead share of episode time "
          f"{100 * (orch - plain) / orch:.0f}% (includes the worker's env start)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--stub", type=int, default=10_000)
    ap.add_argument("--real", type=int, default=8)
    args = ap.parse_args()
    ensure_render_env()
    with tempfile.TemporaryDirectory() as tmp:
        if args.stub:
            bench_stub(args.stub, Path(tmp))
        if args.real:
            bench_real(args.real, Path(tmp))


if __name__ == "__main__":
    main()
