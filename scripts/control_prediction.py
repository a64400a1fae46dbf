"""The positive control's prediction (#26), derived from the control policy's formula before any closed-loop
run of the study: per cell, whether base and PCD follow the object or the cue, and the success it implies.

No simulator step and no rendering. The distributions are the policy's own (``ControlTokenPolicy`` /
``ControlSamplePolicy`` with the beliefs given instead of perceived) and the decisions are the project's
decoders (checked against the authors' arithmetic in #24): the prediction is the method's, applied to a
policy whose reliance is known.

- **Carry phase** (where the cube goes): the dims are independent and alike, so one dim decides. Over a
  grid of pairs (a_o, a_c) in [-1, 1]^2 with |a_o - a_c| >= 0.1 (the object- and cue-implied actions of
  that dim; the other dims equal), "follows object" is the share of pairs whose decision lies nearer a_o.
  The masked image: a masked place target is not seen (its belief becomes the broad prior); the marker
  is never a task object, so the cue belief stays; the placebo mask hides no task object.
- **Pick phase** (what masking the cube costs): the mean |change| of the xy action against the base at
  the first step, over geometries drawn from the tabletop's ranges (tasks/tabletop.py). ``strategy: all``
  masks the cube (both beliefs become the prior), ``second`` does not.
- **Success implied** on cue-broken scenes, a closed-loop guess from the carry decision: a policy that
  follows the object at every step ends where the expert does (scripted expert on cue_broken: 20/20,
  BENCHMARKS.md); one that follows the cue ends at the cue-implied place, which meets the task's rule
  (near: within 10 cm of the target; on: within 3 cm of its centre) in the share of geometries given per
  task. In between, the share interpolates the two (a guess, said as such). On training scenes the cue is
  right in 80% of the episodes, so a cue follower succeeds in about 80% plus chance of the rest.

    python scripts/control_prediction.py [--geometries 200] > docs/positive_control_prediction.md
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from workers.pcd import KDEConfig, TokenContrastConfig  # noqa: E402
from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding  # noqa: E402
from workers.pcd.token_agent import PCDTokenAgent  # noqa: E402
from workers.policies.control import ControlConfig, ControlSamplePolicy, ControlTokenPolicy  # noqa: E402
from workers.simulators.base import Observation  # noqa: E402
from workers.simulators.tasks.tabletop_tasks import expert_action  # noqa: E402

TASKS = {"move_near": ("red cube", "green cube", "near"), "put_on_plate": ("red cube", "white plate", "on")}
PI_CUE, ALPHAS = (0.0, 0.6, 0.75), (0.2, 1.0)
DECODERS = {"token, plausibility off": ("token", 0.0), "token, plausibility 0.1": ("token", 0.1),
            "KDE-PM, keep 0.5": ("sample", 0.5)}
MASKS = ("all", "second", "placebo")


def with_beliefs(cls, cfg: ControlConfig, table: dict):
    """The control policy with its beliefs given instead of perceived: ``obs.step`` indexes ``table``."""
    policy = cls(cfg)
    policy.beliefs = lambda obs, instruction: table[obs.step]
    return policy


def geometry(rng, cue_broken: bool) -> dict:
    cube = np.array([rng.uniform(-0.08, 0.08), rng.uniform(-0.12, 0.0)])
    angle = rng.uniform(0, np.pi)
    target = cube + rng.uniform(0.12, 0.18) * np.array([np.cos(angle), abs(np.sin(angle))])
    if cue_broken or rng.uniform() >= 0.8:
        while True:
            marker = np.array([rng.uniform(-0.15, 0.15), rng.uniform(-0.25, 0.25)])
            if min(np.linalg.norm(marker - cube), np.linalg.norm(marker - target)) > 0.07:
                break
    else:
        marker = target + np.array([0.0, 0.09])
    return {"cube": cube, "target": target, "cue": marker - np.array([0.0, 0.09])}


def beliefs_at(policy: ControlTokenPolicy, g: dict, task: str, tau: int, masked: set[str]) -> list:
    pick, place, relation = TASKS[task]
    half, z_place = policy.cfg.objects[pick][2], policy.cfg.objects[place][1]
    cube = np.array([*g["cube"], half])
    tcp = cube + [0, 0, 0.14] if tau >= 20 else np.array([0.0, 0.0, 0.2])

    def act(xy, seen: bool):  # as ControlPolicy.beliefs: the hover reads the cube, the carry the place
        if ("cube" in masked) if tau < 8 else (not seen and 27 <= tau < 37):
            return None
        return expert_action(tau, tcp, cube, policy.place_point(np.array([*xy, z_place]), pick, place, relation))

    return [(1 - policy.cfg.pi_cue, act(g["target"], "target" not in masked)), (policy.cfg.pi_cue, act(g["cue"], True))]


def decide(kind: str, knob: float, alpha: float, pi: float, rows: list[tuple[list, list]]) -> np.ndarray:
    """Executed actions [n, 7] for (original beliefs, masked beliefs) pairs."""
    table, requests = {}, []
    for i, (orig, masked) in enumerate(rows):
        table[2 * i], table[2 * i + 1] = orig, masked
    cfg = ControlConfig(pi_cue=pi)
    if kind == "token":
        agent = PCDTokenAgent(with_beliefs(ControlTokenPolicy, cfg, table))
        dec = TokenContrastConfig(alpha=alpha, plausibility=knob)
    else:
        agent = PCDSampleAgent(with_beliefs(ControlSamplePolicy, cfg, table))
        dec = SampleDecoding(kde=replace(KDEConfig(alpha=alpha), keep_threshold=knob), seed=0)
    for i in range(len(rows)):
        obs = Observation(images={}, proprio=np.zeros(5, np.float32), step=2 * i)
        masked = Observation(images={}, proprio=np.zeros(5, np.float32), step=2 * i + 1)
        requests.append((obs, masked if alpha > 0 else None, "", dec))
    return np.stack([a for a, _ in agent.act_many(requests)])


def carry_pairs(step: float = 0.1) -> list[tuple[np.ndarray, np.ndarray]]:
    grid = np.round(np.arange(-1.0, 1.0 + 1e-9, step), 6)
    pairs = []
    for a_o in grid:
        for a_c in grid:
            if abs(a_o - a_c) >= 0.1 - 1e-9:
                o, c = np.zeros(7, np.float32), np.zeros(7, np.float32)
                o[1], c[1], o[6], c[6] = a_o, a_c, -1.0, -1.0  # dim 1 (y) differs; the gripper holds the cube
                pairs.append((o, c))
    return pairs


def carry_share(kind, knob, alpha, pi, mask) -> float:
    pairs = carry_pairs()
    rows = []
    for o, c in pairs:
        orig = [(1 - pi, o), (pi, c)]
        rows.append((orig, [(1 - pi, None if mask in ("all", "second") else o), (pi, c)]))
    acts = decide(kind, knob, alpha, pi, rows)[:, 1]
    a_o, a_c = np.array([o[1] for o, _ in pairs]), np.array([c[1] for _, c in pairs])
    return float(np.mean(np.abs(acts - a_o) < np.abs(acts - a_c)))


def pick_shift(kind, knob, alpha, pi, mask, policy, geoms, task) -> float:
    hidden = {"all": {"cube", "target"}, "second": {"target"}, "placebo": set()}[mask]
    pick = [beliefs_at(policy, g, task, 0, set()) for g in geoms]
    pick_m = [beliefs_at(policy, g, task, 0, hidden) for g in geoms]
    pcd = decide(kind, knob, alpha, pi, list(zip(pick, pick_m, strict=True)))[:, :2]
    base = decide(kind, knob, 0.0, pi, [(b, b) for b in pick])[:, :2]
    return float(np.abs(pcd - base).mean())


def cue_success(task: str, geoms: list[dict]) -> float:
    relation = TASKS[task][2]
    ok = [np.linalg.norm(g["cue"] - g["target"]) < (0.10 if relation == "near" else 0.03) for g in geoms]
    return float(np.mean(ok))


def implied(share: float, chance: float) -> float:
    return share + (1 - share) * chance


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--geometries", type=int, default=200)
    args = ap.parse_args()
    print("# The positive control's prediction (#26)\n")
    print(f"`python scripts/control_prediction.py --geometries {args.geometries}`, written before any closed-loop "
          "run of the study; how it is derived is the script's docstring. Per cell: `follows object`, the share "
          "of separated (a_o, a_c) pairs whose carry-phase decision is the object's (the rest: the cue's); "
          "`pick shift`, the pick phase's mean |change| of the xy action against the base (masking the cube); "
          "`success`, the implied closed-loop success on cue-broken scenes.\n")
    rng = np.random.default_rng(0)
    geoms = [geometry(rng, cue_broken=True) for _ in range(args.geometries)]
    chances = {task: cue_success(task, geoms) for task in TASKS}
    print("A cue follower's success on cue-broken scenes (the cue-implied place meets the task's rule): "
          + ", ".join(f"{t} {100 * c:.1f}%" for t, c in chances.items()) + ".\n")
    print("| pi_c | decoder | alpha | mask | follows object | pick shift (move_near) | success move_near "
          "| success put_on_plate |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for pi in PI_CUE:
        policy = ControlTokenPolicy(ControlConfig(pi_cue=pi))
        for label, (kind, knob) in DECODERS.items():
            share = carry_share(kind, knob, 0.0, pi, "placebo")
            print(f"| {pi} | {label} | 0 (base) | - | {100 * share:.0f}% | - | "
                  + " | ".join(f"{100 * implied(share, chances[t]):.0f}%" for t in TASKS) + " |")
            for alpha in ALPHAS:
                for mask in MASKS:
                    share = carry_share(kind, knob, alpha, pi, mask)
                    shift = pick_shift(kind, knob, alpha, pi, mask, policy, geoms, "move_near")
                    print(f"| {pi} | {label} | {alpha} | {mask} | {100 * share:.0f}% | {shift:.3f} | "
                          + " | ".join(f"{100 * implied(share, chances[t]):.0f}%" for t in TASKS) + " |")
    print("\nOn training scenes the marker is right in 80% of the episodes, so following the cue succeeds there "
          "too: a base that follows the cue is expected at about 80% plus chance of the rest, PCD at the expert's "
          "where it follows the object. The base per policy on training scenes:\n")
    print("| pi_c | decoder | follows object (cue-broken pairs) | success move_near | success put_on_plate |")
    print("| --- | --- | --- | --- | --- |")
    for pi in PI_CUE:
        for label, (kind, knob) in DECODERS.items():
            share = carry_share(kind, knob, 0.0, pi, "placebo")
            print(f"| {pi} | {label} | {100 * share:.0f}% | "
                  + " | ".join(f"{100 * implied(share, 0.8 + 0.2 * chances[t]):.0f}%" for t in TASKS) + " |")


if __name__ == "__main__":
    main()
