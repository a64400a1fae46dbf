"""The orchestrator's own cost per trial, with no simulation: a 10,000-trial grid of stub episodes
(they return at once) expanded, registered, scheduled on Ray core (2 stub workers), stored one SQLite
transaction each and aggregated; wall time per phase.

Real episodes against a plain loop (same phases timed on both sides, env builds included on both, 1
and 2 workers) are benchmarks/throughput.py.

Usage: python benchmarks/orchestrator_overhead.py [--stub 10000]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import ray

from orchestrator.config import SweepConfig
from orchestrator.grid import expand
from orchestrator.report.cells import summarise
from orchestrator.scheduler import Scheduler
from orchestrator.store import ResultStore
from workers.runtime import PROJECT_ROOT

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
    assert sum(c["any_step"]["n"] for c in cells) == len(specs)
    print(f"stub grid, {len(specs)} trials, 2 stub workers:")
    for name, dt in [("expand", t1 - t0), ("register in store", t2 - t1), ("ray.init", t3 - t2),
                     ("schedule + store", t4 - t3), ("aggregate", t5 - t4)]:
        print(f"  {name:18s} {dt:7.2f} s")
    print(f"  per trial (schedule + store): {1e3 * (t4 - t3) / len(specs):.2f} ms")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--stub", type=int, default=10_000)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        bench_stub(args.stub, Path(tmp))


if __name__ == "__main__":
    main()
