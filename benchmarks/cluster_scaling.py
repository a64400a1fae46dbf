"""The scheduler on a simulated multi-node cluster: does throughput grow linearly with workers?

``ray.cluster_utils.Cluster`` starts a head and several worker nodes in this machine (each its own
raylet), the project's Scheduler and SQLite store run as in a sweep, and the simulator workers are
stubs whose episodes sleep a fixed time (no CPU: what is measured is the orchestration, not 2 cores).
Steady-state throughput at k workers is compared with k times one worker's rate (linear) and with k
episodes per episode length (ideal), measured between every worker's first result and the last one,
so actor start-up is left out.

    python benchmarks/cluster_scaling.py [--workers 1,2,4,8,16] [--episode-s 0.25] [--per-worker 12]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import ray
from ray.cluster_utils import Cluster

from orchestrator.scheduler import Scheduler
from orchestrator.spec import TrialSpec
from orchestrator.store import ResultStore


@ray.remote(num_cpus=0, resources={"simulator": 1}, max_restarts=0, max_task_retries=0)
class StubWorker:
    """The SimulatorWorker contract (run_trial(spec json) -> result dict) with a sleeping episode."""

    def __init__(self, episode_s: float):
        self.episode_s = episode_s

    def run_trial(self, spec_json: str) -> dict:
        spec = TrialSpec.from_json(spec_json)
        time.sleep(self.episode_s)
        return {"success_any": spec.episode % 2 == 0, "success_final": False, "first_success_step": None,
                "steps": 50, "mask_failures": 0, "timings_ms": {"env_ms": 1e3 * self.episode_s / 50}}


def trials(n: int) -> dict[str, TrialSpec]:
    specs = (TrialSpec(task="pick_cube", policy="stub", policy_sha="stub", method="base", alpha=0.0, annotator=None,
                       tracker=None, inpainter=None, beta=0.0, strategy=None, decoder_preset="default", family="ar",
                       cfg_weight=0.0, cfg_start=0, num_samples=0, shift="train", episode=i, seed=i) for i in range(n))
    return {s.trial_id: s for s in specs}


def steady_rate(workers: int, episode_s: float, per_worker: int, folder: Path) -> float:
    specs = trials(workers * per_worker)
    store = ResultStore(folder / f"k{workers}.sqlite")
    store.register("scaling", list(specs.values()))
    done: list[float] = []
    sched = Scheduler(store, specs, lambda name: StubWorker.remote(episode_s), num_workers=workers, max_attempts=1,
                      recycle_after=10**6, trial_timeout_s=60,
                      on_event=lambda kind, tid, info: done.append(time.monotonic()) if kind == "ok" else None)
    sched.run(list(specs))
    store.close()
    return (len(done) - workers) / (done[-1] - done[workers - 1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", default="1,2,4,8,16")
    ap.add_argument("--episode-s", type=float, default=0.25)
    ap.add_argument("--per-worker", type=int, default=12)
    ap.add_argument("--nodes", type=int, default=4, help="worker nodes besides the head")
    args = ap.parse_args()
    counts = [int(k) for k in args.workers.split(",")]
    per_node = -(-max(counts) // args.nodes)
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    for _ in range(args.nodes):
        cluster.add_node(num_cpus=per_node, resources={"simulator": per_node})
    ray.init(address=cluster.address, log_to_driver=False)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            one = steady_rate(1, args.episode_s, args.per_worker, Path(tmp))
            print(f"{args.nodes} worker nodes + head; stub episodes of {args.episode_s:g} s; {args.per_worker} "
                  f"episodes per worker; steady-state trials/s")
            print(f"{'workers':>8} {'trials/s':>10} {'linear':>10} {'of linear':>10} {'of ideal':>10}")
            for k in counts:
                rate = one if k == 1 else steady_rate(k, args.episode_s, args.per_worker, Path(tmp))
                ideal = k / args.episode_s
                print(f"{k:8d} {rate:10.2f} {k * one:10.2f} {rate / (k * one):9.1%} {rate / ideal:9.1%}")
    finally:
        ray.shutdown()
        cluster.shutdown()


if __name__ == "__main__":
    main()
