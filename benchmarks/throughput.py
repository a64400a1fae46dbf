"""Throughput: the orchestrator against a plain sequential loop, on the same trials, side by side.

Each round runs the quickstart's trials (a copy of configs/quickstart.yaml, or --config) three ways, in
alternating order so that machine noise hits them alike, each in a fresh process launched the same way:
- ``loop``: one process, one env, the policy and the masker in-process (``workers/`` used directly);
- ``orch-1`` and ``orch-2``: ``pcd sweep`` in a subprocess (CLI, ``ray.init``, actors) with 1 and 2
  simulator workers, into a fresh store.
Every side's clock starts before its process is launched and stops when it has exited, so both pay
interpreter start-up, imports, env builds and policy loads. Printed per side: end-to-end wall time,
start-up (launch to the first episode running: env built, policy loaded), and steady-state episodes/s
(from the first finished episode per worker to the last). Ratios are to the loop in the same round; the
1-worker overhead is the share of the orchestrator's steady-state step time that the loop does not
spend. Outcomes (success per seed) must match on every side.

``--several``: two sweep configs (the config's trials at half the episodes, under two names) run as
two ``pcd sweep`` calls against one call naming both (one Ray session, workers handed over).

    python benchmarks/throughput.py [--rounds 2] [--config configs/quickstart.yaml] [--several]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from workers.runtime import PROJECT_ROOT, ensure_render_env, set_threads


def steady_rate(finishes: list[float], workers: int) -> float:
    """Episodes per second after every worker's first episode."""
    finishes = sorted(finishes)
    return (len(finishes) - workers) / (finishes[-1] - finishes[workers - 1])


def run_loop(cfg) -> dict:
    """The plain loop: what a user would write without the orchestrator."""
    from orchestrator.grid import expand
    from orchestrator.sweep import run_order
    from workers.maskers import Track2Mask, Track2MaskConfig
    from workers.pcd.build import agent_for, trial_decoder, trial_window
    from workers.policies import load_policy
    from workers.rollout import EpisodeSpec, rollout
    from workers.simulators.maniskill import ManiSkillSimulator

    specs = {s.trial_id: s for s in expand(cfg)}
    sims, agents, finishes, outcomes, steps, first = {}, {}, [], {}, 0, None
    for tid in run_order(specs):
        s = specs[tid]
        if (s.task, s.shift) not in sims:
            sims[s.task, s.shift] = ManiSkillSimulator(s.task, shift=s.shift)
        if s.policy not in agents:
            agents[s.policy] = agent_for(load_policy(s.family, cfg.policies[s.policy]))
        masker = Track2Mask(Track2MaskConfig(**s.masker_options(cfg.masker_options))) if s.uses_masker else None
        first = first or time.time()  # the first episode starts running
        res = rollout(sims[s.task, s.shift], agents[s.policy], masker,
                      EpisodeSpec(seed=s.seed, decoder=trial_decoder(s), use_masker=masker is not None,
                                  window=trial_window(s)))
        finishes.append(time.time())
        outcomes[tid], steps = res.success_any, steps + res.steps
    for sim in sims.values():
        sim.close()
    return {"first_ready": first, "finishes": finishes, "outcomes": outcomes, "steps": steps, "workers": 1}


def run_loop_process(config: Path) -> dict:
    """The loop in a fresh interpreter, timed from launch to exit like the orchestrated sides."""
    t0 = time.time()
    run = subprocess.run([sys.executable, __file__, "--loop-side", str(config)], cwd=PROJECT_ROOT,
                         capture_output=True, text=True, timeout=1800)
    wall = time.time() - t0
    if run.returncode != 0:
        raise RuntimeError(f"the loop failed: {run.stderr[-2000:]}")
    out = json.loads(run.stdout.strip().splitlines()[-1])
    return {**out, "wall": wall, "startup": out.pop("first_ready") - t0}


def run_orchestrated(config: Path, workers: int, store: Path) -> dict:
    t0 = time.time()
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(config), "--store", str(store),
                          "--simulators", str(workers), "--no-wandb"], cwd=PROJECT_ROOT, capture_output=True,
                         text=True, timeout=1800)
    wall = time.time() - t0
    if run.returncode != 0:
        raise RuntimeError(f"pcd sweep failed: {run.stderr[-2000:]}")
    from orchestrator.store import ResultStore

    db = ResultStore(store, readonly=True)
    rows = db.finish_times()
    db.close()
    results = {tid: r for tid, r, _ in rows}
    ready = [r["ready_at"] for r in results.values() if "ready_at" in r]
    return {"wall": wall, "startup": (min(ready) - t0) if ready else float("nan"),
            "finishes": [f for _, _, f in rows], "outcomes": {t: r["success_any"] for t, r in results.items()},
            "steps": sum(r["steps"] for r in results.values()), "workers": workers}


def sweep_call(configs: list[Path], workers: int) -> float:
    """Wall time of one `pcd sweep` call over ``configs`` (each names its own store)."""
    t0 = time.time()
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", *map(str, configs),
                          "--simulators", str(workers), "--no-wandb"], cwd=PROJECT_ROOT, capture_output=True,
                         text=True, timeout=1800)
    if run.returncode != 0:
        raise RuntimeError(f"pcd sweep failed: {run.stderr[-2000:]}")
    return time.time() - t0


def several(config: Path, rounds: int, tmp: Path) -> None:
    body = yaml.safe_load(config.read_text())
    half = max(1, body.get("episodes", 1) // 2)
    for r in range(rounds):
        walls = {}
        for side in (("apart", "together") if r % 2 == 0 else ("together", "apart")):
            paths = []
            for name in ("a", "b"):
                paths.append(tmp / f"{side}-{r}-{name}.yaml")
                paths[-1].write_text(yaml.safe_dump({**body, "name": f"bench-{name}", "episodes": half,
                                                     "store": str(tmp / f"{side}-{r}-{name}.sqlite")}))
            if side == "together":
                walls[side] = sweep_call(paths, 2)
            else:
                walls[side] = sum(sweep_call([p], 2) for p in paths)
        print(f"round {r + 1}: two configs of {half} episodes each, 2 workers: two calls {walls['apart']:.1f} s, "
              f"one call {walls['together']:.1f} s: {walls['apart'] / walls['together']:.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default=str(PROJECT_ROOT / "configs" / "quickstart.yaml"))
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--loop-side", metavar="CONFIG", help=argparse.SUPPRESS)
    ap.add_argument("--several", action="store_true", help="two configs: two calls vs one call naming both")
    args = ap.parse_args()
    ensure_render_env()
    set_threads(1)
    from orchestrator.config import load_config

    if args.loop_side:
        print(json.dumps(run_loop(load_config(args.loop_side))))
        return
    if args.several:
        with tempfile.TemporaryDirectory() as tmp:
            body = yaml.safe_load(Path(args.config).read_text())
            body.update(tracking={"wandb": "off"})
            (Path(tmp) / "bench.yaml").write_text(yaml.safe_dump(body))
            several(Path(tmp) / "bench.yaml", args.rounds, Path(tmp))
        return
    cfg = load_config(args.config)
    sides = ["loop", "orch-1", "orch-2"]
    table: dict[str, list[dict]] = {s: [] for s in sides}
    with tempfile.TemporaryDirectory() as tmp:
        config = Path(tmp) / "bench.yaml"
        body = yaml.safe_load(Path(args.config).read_text())
        body.update(tracking={"wandb": "off"})
        config.write_text(yaml.safe_dump(body))
        for r in range(args.rounds):
            order = sides if r % 2 == 0 else sides[::-1]
            for side in order:
                if side == "loop":
                    out = run_loop_process(config)
                else:
                    out = run_orchestrated(config, int(side[-1]), Path(tmp) / f"{side}-{r}.sqlite")
                table[side].append(out)
                print(f"round {r + 1} {side}: {out['wall']:.1f} s end to end", file=sys.stderr, flush=True)
    base = table["loop"]
    for side in sides:
        for a, b in zip(table[side], base, strict=True):
            if a["outcomes"] != b["outcomes"]:
                print(f"WARNING: {side} outcomes differ from the loop's", file=sys.stderr)
    print(f"{len(cfg.grids)} grid(s), {len(base[0]['outcomes'])} trials, {base[0]['steps']} steps per run; "
          f"{args.rounds} rounds; medians (per-round ratios to the loop)")
    print(f"{'side':8s} {'end to end s':>13s} {'x loop':>14s} {'start-up s':>11s} {'steady ep/s':>12s} "
          f"{'x loop':>14s} {'step ms':>8s}")
    for side in sides:
        runs = table[side]
        e2e = [b["wall"] / a["wall"] for a, b in zip(runs, base, strict=True)]
        steady = [steady_rate(a["finishes"], a["workers"]) for a in runs]
        steady_x = [s / steady_rate(b["finishes"], 1) for s, b in zip(steady, base, strict=True)]
        step_ms = [1e3 * a["workers"] / (s * a["steps"] / len(a["outcomes"]))
                   for a, s in zip(runs, steady, strict=True)]
        print(f"{side:8s} {statistics.median(a['wall'] for a in runs):13.1f} "
              f"{' / '.join(f'{x:.2f}' for x in e2e):>14s} {statistics.median(a['startup'] for a in runs):11.1f} "
              f"{statistics.median(steady):12.3f} {' / '.join(f'{x:.2f}' for x in steady_x):>14s} "
              f"{statistics.median(step_ms):8.1f}")
    loop_ms = [1e3 / (steady_rate(b["finishes"], 1) * b["steps"] / len(b["outcomes"])) for b in base]
    one_ms = [1e3 / (steady_rate(a["finishes"], 1) * a["steps"] / len(a["outcomes"])) for a in table["orch-1"]]
    overhead = [(o - p) / o for o, p in zip(one_ms, loop_ms, strict=True)]
    print("orchestration overhead at 1 worker (share of its steady-state step time): "
          + " / ".join(f"{100 * x:.1f}%" for x in overhead))


if __name__ == "__main__":
    main()
