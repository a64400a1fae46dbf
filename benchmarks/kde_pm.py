"""KDE-PM per call: the default preset against a plain torch implementation of the authors' algorithm.

Both sides get the same random inputs (N = 24 samples, D = 7 dims, one thread for torch and for BLAS) on
two chunk shapes: T = 4 (this project's policies) and T = 32 (a LeRobot Diffusion Policy's horizon).
Per shape, three sides, rounds interleaved so that machine noise hits them alike:
- the torch baseline decodes the whole chunk, as the authors' function does;
- the project's whole chunk: ``decide`` on all T steps (what per-chunk PCD executes);
- the project's executed step: ``decide`` on the first step only (what per-step PCD executes).
The whole chunk's actions must be identical to the baseline's on every input where no default-preset
safeguard acted (both counts printed), and the ratio of per-call times is printed.

    python benchmarks/kde_pm.py [--inputs 2000] [--rounds 7] [--chunks 4 32]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from threadpoolctl import threadpool_limits

from workers.pcd import KDEConfig
from workers.pcd.kde import decide

N, D = 24, 7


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


def inputs(count: int, chunk: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Policy-like sample sets: per element a random centre and spread; the masked set shifted and rescaled."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        mu, sd = rng.uniform(-0.5, 0.5, (1, chunk, D)), rng.uniform(0.05, 0.3, (1, chunk, D))
        x = mu + sd * rng.normal(size=(N, chunk, D))
        shift, spread = rng.normal(0, 0.1, (1, chunk, D)), sd * rng.uniform(0.7, 1.5, (1, chunk, D))
        xm = mu + shift + spread * rng.normal(size=(N, chunk, D))
        out.append((x, xm))
    return out


def time_per_call(fn, data) -> float:
    t0 = time.perf_counter()
    for x, xm in data:
        fn(x, xm)
    return (time.perf_counter() - t0) / len(data) * 1e3


def compare(chunk: int, count: int, rounds: int, cfg: KDEConfig) -> None:
    data = inputs(count, chunk)
    tdata = [(torch.from_numpy(x), torch.from_numpy(xm)) for x, xm in data]
    same, fallbacks = 0, 0
    for (x, xm), (tx, txm) in zip(data, tdata, strict=True):
        ours = decide(x, xm, cfg)
        theirs = torch_kde_pm(tx, txm, cfg.alpha, cfg.bandwidth_factor, cfg.keep_threshold).numpy()
        fallbacks += ours.fallback
        same += bool(not ours.fallback and np.array_equal(ours.action, theirs))
    print(f"T = {chunk}: whole chunks identical to the baseline on {same} of the {count - fallbacks} inputs where no "
          f"safeguard acted (safeguards acted on {fallbacks})")
    sides = {
        "torch baseline (authors' algorithm, whole chunk)":
            lambda x, xm: torch_kde_pm(x, xm, cfg.alpha, cfg.bandwidth_factor, cfg.keep_threshold),
        "project default, whole chunk": lambda x, xm: decide(x, xm, cfg),
        "project default, executed step": lambda x, xm: decide(x[:, :1], xm[:, :1], cfg),
    }
    times: dict[str, list[float]] = {k: [] for k in sides}
    for _ in range(rounds):
        for name, fn in sides.items():
            times[name].append(time_per_call(fn, tdata if name.startswith("torch") else data))
    base = statistics.median(times["torch baseline (authors' algorithm, whole chunk)"])
    print(f"{'side (T = ' + str(chunk) + ')':48s} {'ms / call (median of rounds)':>30s} {'speed-up vs torch':>18s}")
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"{name:48s} {med:30.3f} {base / med:17.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--inputs", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--chunks", type=int, nargs="+", default=[4, 32])
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = KDEConfig()  # the default preset: alpha 1, factor 2.0, keep 0.5, ddof 1
    with threadpool_limits(1):  # numpy's BLAS too: two BLAS threads on a busy 2-core box cost 10x here
        for chunk in args.chunks:
            compare(chunk, args.inputs, args.rounds, cfg)


if __name__ == "__main__":
    main()
