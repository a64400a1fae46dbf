"""Does one heavy client stall the rest of a `pcd serve`? The latency of a light client (one image per
request, a base decision of the diffusion policy, every 50 ms) alone and beside two heavy clients that send
requests back to back, each as big as the server allows, measured side by side in one run for two servers:

- **before** (the server before work quanta): each request one job, first come, first served by request, and up to
  4096 samples per image: a light client waits for whole heavy requests;
- **after**: at most ``max_samples`` (256) samples per image, and each request cut into jobs of at most
  ``work_quantum`` (64) sampled actions that the connections take turns at (workers/remote/server.py).

    python benchmarks/policy_server_fairness.py [--requests 30]

Policy: checkpoints/diffusion_multitask (the shipped weights; only the cost matters here), 128 px random
images, torch on one thread as `pcd serve --threads 1` runs it. The heavy clients send max_batch (8) images.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
INSTR = "move the red cube near the green cube"


def request(rng, batch: int, samples: int = 1) -> dict:
    images = rng.integers(0, 255, (batch, 128, 128, 3), dtype=np.uint8)
    return {"observation/image": images, "observation/state": np.zeros((batch, 5), np.float32), "prompt": INSTR,
            "pcd/batch": True, "pcd/num_samples": samples, "pcd/seed": 0}


def light_latencies(uri: str, n: int) -> list[float]:
    from workers.remote.client import RemotePolicy

    client, rng, out = RemotePolicy(uri, timeout_s=600), np.random.default_rng(0), []
    for _ in range(n):
        t0 = time.perf_counter()
        client.infer(request(rng, 1))
        out.append(1e3 * (time.perf_counter() - t0))
        time.sleep(0.05)
    client.close()
    return out


def heavy(uri: str, batch: int, samples: int, stop: threading.Event, sent: list) -> None:
    from workers.remote.client import RemotePolicy

    client, rng = RemotePolicy(uri, timeout_s=600), np.random.default_rng(1)
    body = request(rng, batch, samples)
    while not stop.is_set():
        client.infer(body)
        sent.append(batch)
    client.close()


def percentile(xs: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(xs), q))


SERVERS = (("before: by request, 4096 samples/image", None, 4096), ("after: by work, 256 samples/image", 64, 256))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--requests", type=int, default=30)
    args = ap.parse_args()
    import torch

    from workers.policies import load_policy
    from workers.remote.server import DEFAULT_MAX_BATCH, PolicyServer, serve_in_thread

    torch.set_num_threads(1)
    policy = load_policy("diffusion", str(ROOT / "checkpoints" / "diffusion_multitask"))
    print("| server | heavy request (images x samples) | heavy requests served | light alone p50 / p99 ms | "
          "light beside p50 / p99 ms | p99 beside / alone |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, quantum, max_samples in SERVERS:
        server = PolicyServer(policy, port=0, max_samples=max_samples, work_quantum=quantum,
                              max_message_bytes=256 << 20)
        stop_server = serve_in_thread(server)
        uri = f"ws://127.0.0.1:{server.port}"
        try:
            light_latencies(uri, 5)  # warm-up
            alone = light_latencies(uri, args.requests)
            stop, sent = threading.Event(), []
            threads = [threading.Thread(target=heavy, args=(uri, DEFAULT_MAX_BATCH, max_samples, stop, sent))
                       for _ in range(2)]
            for t in threads:
                t.start()
            time.sleep(0.5)
            beside = light_latencies(uri, args.requests)
            stop.set()
            for t in threads:
                t.join()
        finally:
            stop_server()
        print(f"| {name} | {DEFAULT_MAX_BATCH} x {max_samples} | {len(sent) // DEFAULT_MAX_BATCH} | "
              f"{percentile(alone, 50):.0f} / {percentile(alone, 99):.0f} | {percentile(beside, 50):.0f} / "
              f"{percentile(beside, 99):.0f} | {percentile(beside, 99) / percentile(alone, 99):.1f}x |", flush=True)


if __name__ == "__main__":
    main()
