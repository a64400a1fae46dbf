"""Run as a script by tests/test_faults.py: a 3-node ray.cluster_utils.Cluster, a sweep with two
simulator workers, and one simulator node removed mid-sweep. Prints a JSON line of results."""

import json
import sys
import threading
import time
from pathlib import Path

import ray
from ray.cluster_utils import Cluster

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from orchestrator.grid import expand  # noqa: E402
from orchestrator.scheduler import Scheduler  # noqa: E402
from orchestrator.store import ResultStore  # noqa: E402
from orchestrator.sweep import start_services  # noqa: E402
from tests.test_faults import KEYS, config  # noqa: E402


def main(store_path: str) -> None:
    fast = {"health_check_period_ms": 500, "health_check_timeout_ms": 500, "health_check_failure_threshold": 3}
    cluster = Cluster(initialize_head=True, head_node_args=dict(
        num_cpus=1, resources={"policy": 1, "masker": 1}, _system_config=fast))
    doomed = cluster.add_node(num_cpus=1, resources={"simulator": 1})
    cluster.add_node(num_cpus=2, resources={"simulator": 2})  # room for the replacement worker
    ray.init(address=cluster.address, log_to_driver=False)
    cfg = config(store_path).model_copy(update={"resources": config(store_path).resources.model_copy(
        update={"simulators": 2, "policy_cpus": 0.5, "masker_cpus": 0.5})})
    specs = {s.trial_id: s for s in expand(cfg)}
    store = ResultStore(store_path)
    store.register(cfg.name, list(specs.values()))
    _, _, make_worker, _ = start_services(cfg)
    events = []
    sched = Scheduler(store, specs, make_worker, num_workers=2, max_attempts=3, recycle_after=100,
                      trial_timeout_s=300, on_event=lambda kind, tid, info: events.append(kind))

    def chaos():
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and not (sched.state.done and len(sched.state.in_flight) == 2):
            time.sleep(0.05)
        time.sleep(0.5)
        cluster.remove_node(doomed)

    threading.Thread(target=chaos, daemon=True).start()
    sched.run(list(specs))
    rows = store.db.execute("SELECT status FROM trials").fetchall()
    results = {s.trial_id: {k: r[k] for k in KEYS} for s, r in store.results()}
    print(json.dumps({"statuses": [r[0] for r in rows], "events": events, "results": results}))
    ray.shutdown()
    cluster.shutdown()


if __name__ == "__main__":
    main(sys.argv[1])
