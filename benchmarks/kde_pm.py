"""KDE-PM per call: the default preset against a plain torch implementation of the authors' algorithm.

Both sides get the same random inputs (N = 24 samples, T = 4 chunk steps, D = 7 dims, single thread).
The torch baseline decodes the whole chunk, as the authors' function does; the project decodes the
step the rollout executes, from one KDE of the original samples. Their executed actions must be
identical on every input (printed), and the ratio of per-call times is printed, rounds interleaved so
that machine noise hits both sides alike. The middle row is the project's kernels in the old call
pattern (base pick and contrast called apart, over the whole chunk), to show what each change buys.

    python benchmarks/kde_pm.py [--inputs 2000] [--rounds 7]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from workers.pcd import KDEConfig, base_action, decode_samples
from workers.pcd.kde import decide

N, T, D = 24, 4, 7


def torch_kde_pm(x: torch.Tensor, xm: torch.Tensor, alpha: float, factor: float, keep: float) -> torch.Tensor:
    """The authors' KDE-PM as REFERENCE.md states it, written plainly in torch for this benchmark:
    per element a Gaussian KDE (Silverman bandwidth, torch.std) of each sample set, evaluated at the
    original samples; p* = p (p / p_m)^alpha; drop p < keep * max p; argmax per element; the gripper
    takes the argmax of p. Returns the action chunk [T, D]."""
    n = x.shape[0]
    h = factor * 1.06 * x.std(dim=0) * n ** -0.2
    hm = factor * 1.06 * xm.std(dim=0) * n ** -0.2
    norm = 1.0 / (2 * torch.pi) ** 0.5
    p = (norm * torch.exp(-0.5 * ((x[:, None] - x[None]) / h) ** 2)).sum(1) / (n * h)
    pm = (norm * torch.exp(-0.5 * ((x[:, None] - xm[None]) / hm) ** 2)).sum(1) / (n * hm)
    star = p * (p / pm) ** alpha
    star = torch.where(p >= keep * p.max(dim=0, keepdim=True).values, star, torch.zeros_like(star))
    pick = star.argmax(dim=0)
    pick[:, 6] = p.argmax(dim=0)[:, 6]
    return torch.gather(x, 0, pick[None]).squeeze(0)


def inputs(count: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Policy-like sample sets: per element a random centre and spread; the masked set shifted and rescaled."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        mu, sd = rng.uniform(-0.5, 0.5, (1, T, D)), rng.uniform(0.05, 0.3, (1, T, D))
        x = mu + sd * rng.normal(size=(N, T, D))
        xm = mu + rng.normal(0, 0.1, (1, T, D)) + sd * rng.uniform(0.7, 1.5, (1, T, D)) * rng.normal(size=(N, T, D))
        out.append((x, xm))
    return out


def time_per_call(fn, data) -> float:
    t0 = time.perf_counter()
    for x, xm in data:
        fn(x, xm)
    return (time.perf_counter() - t0) / len(data) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--inputs", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = KDEConfig()  # the default preset: alpha 1, factor 2.0, keep 0.5, ddof 1
    data = inputs(args.inputs)
    tdata = [(torch.from_numpy(x), torch.from_numpy(xm)) for x, xm in data]

    same, fallbacks = 0, 0
    for (x, xm), (tx, txm) in zip(data, tdata, strict=True):
        ours = decide(x[:, :1], xm[:, :1], cfg)
        theirs = torch_kde_pm(tx, txm, cfg.alpha, cfg.bandwidth_factor, cfg.keep_threshold)[0].numpy()
        same += bool(np.array_equal(ours.action[0], theirs))
        fallbacks += ours.fallback
    print(f"identical executed actions: {same} / {len(data)} (default-preset safeguards acted on {fallbacks})")

    sides = {
        "torch baseline (authors' algorithm, whole chunk)":
            lambda x, xm: torch_kde_pm(x, xm, cfg.alpha, cfg.bandwidth_factor, cfg.keep_threshold),
        "project default, whole chunk, base and contrast called apart":
            lambda x, xm: (base_action(x, cfg), decode_samples(x, xm, cfg)),
        "project default (executed step, one original KDE)":
            lambda x, xm: decide(x[:, :1], xm[:, :1], cfg),
    }
    times: dict[str, list[float]] = {k: [] for k in sides}
    for _ in range(args.rounds):
        for name, fn in sides.items():
            times[name].append(time_per_call(fn, tdata if name.startswith("torch") else data))
    base = statistics.median(times["torch baseline (authors' algorithm, whole chunk)"])
    print(f"{'side':58s} {'ms / call (median of rounds)':>30s} {'speed-up vs torch':>18s}")
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"{name:58s} {med:30.3f} {base / med:17.2f}x")


if __name__ == "__main__":
    main()
