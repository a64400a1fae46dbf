"""The orchestrator's own cost per trial, with no simulation: a 10,000-trial grid of stub episodes
(they return at once) expanded, registered, scheduled on Ray core (2 stub workers), stored one SQLite
transaction each and aggregated; wall time per phase.

Real episodes against a plain loop (same phases timed on both sides, env builds included on both, 1
and 2 workers) are benchmarks/throughput.py.

Usage: python benchmarks/orchestrator_overhead.py [--stub 10000]
"""

from __future__ import annotations

import argparse
import hashlib
import json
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


def bench_ids(n: int, repeats: int = 3) -> None:
    """Trial ids of an n-trial grid, TrialSpec.to_json's shallow field read against the dataclasses.asdict
    serialisation it replaced (session 25), alternating, best of ``repeats``; the two must give the same ids."""
    from dataclasses import asdict

    from orchestrator.spec import OPTIONAL

    def via_asdict(s) -> str:
        out = {k: v for k, v in asdict(s).items() if not (k in OPTIONAL and v is None)}
        return hashlib.sha256(json.dumps(out, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:16]

    specs = expand(sweep_config(n // 2, "unused.sqlite"))
    assert [s.trial_id for s in specs] == [via_asdict(s) for s in specs]
    best = {"shallow (now)": float("inf"), "asdict (before)": float("inf")}
    for _ in range(repeats):
        for name, ids in (("shallow (now)", lambda: [s.trial_id for s in specs]),
                          ("asdict (before)", lambda: [via_asdict(s) for s in specs])):
            t = time.perf_counter()
            ids()
            best[name] = min(best[name], time.perf_counter() - t)
    print(f"trial ids of {len(specs)} specs, best of {repeats}:")
    for name, dt in best.items():
        print(f"  {name:18s} {dt:7.3f} s")
    print(f"  ratio asdict / shallow: {best['asdict (before)'] / best['shallow (now)']:.1f}x")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--stub", type=int, default=10_000)
    ap.add_argument("--ids-only", action="store_true", help="only the trial-id serialisation, no Ray")
    args = ap.parse_args()
    bench_ids(args.stub)
    if not args.ids_only:
        with tempfile.TemporaryDirectory() as tmp:
            bench_stub(args.stub, Path(tmp))


if __name__ == "__main__":
    main()
