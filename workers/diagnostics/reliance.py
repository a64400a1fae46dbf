"""Object-reliance diagnostic: does a policy act on the task object, on the spurious cue, or on both?

PCD contrasts the action distribution on the image with the one on the image whose task objects are
masked out. It can only amplify evidence the policy already uses: a policy that ignores the object
gives p == p_masked and the contrast has nothing to work on (a prototype that had learned a
spurious table-colour cue showed exactly that: object weight about 0, and PCD recovered nothing). Run this
check on a policy before spending a closed-loop study on it.

**Probe.** Over seeded scenes (``cue_broken`` by default: the marker lies anywhere, so the direction
to the object and the direction the marker implies are independent), drive the scripted expert to a
probe frame and ask the policy for an action on the original image, on the object-masked image, and
with PCD at each alpha. Two probes, chosen by the task:

| probe | task | frame | object direction | cue direction |
| --- | --- | --- | --- | --- |
| carry | tabletop (marker cue) | 27: object grasped, lifted | to the true place target | to where the marker puts it |
| reach | pick_cube (no cue) | step 0 | to the cube | none |

Each direction is written as the expert's xy action toward that goal (same gain and clipping), so a
policy that follows the object perfectly has object weight 1 and cue weight 0.

The carry probe's frame is a choice (``carry_step``, 27 to 36; `pcd reliance --carry-step`). The
default, 27, is the carry's first decision, and every stored result of RESULTS.md before its attempt
20 used it; but there the expert's action is often saturated (on attempt 11's scenes, 60 seeds,
`python experiments/cue_attempts/probe_clipping.py`: the y direction clipped to 1 in every seed, x in 55%), so the
fit sees the object mostly through x. Three steps into the carry (30) neither is clipped in more than
7% of the seeds, and the gripper is still about 4 cm from the place point on average. Later frames lie
so close to it that the object direction hardly varies (std 0.02-0.03 at 33), and its weight is not
identified. A range (``carry_step=(27, 28, 29, 30)``, `pcd reliance --carry-step 27-30`) probes every
frame of it on the same rollout and pools them in one fit, with an intercept per frame and axis; the
bootstrap resamples seeds (all frames of a seed together), so the interval does not count the frames of
one scene as independent evidence.

**Fit.** Ordinary least squares, pooled over x and y with one intercept per axis:
``a_d = w_object * o_d + w_cue * c_d + b_d``; with ``control="tcp"`` (`pcd reliance --control tcp`)
also ``+ g_d . tcp_xy``, a slope per axis on the gripper's position. Both directions are written from
the gripper's position, so they share its variation: a policy that acts only on where its gripper is
(proprioception plus the layout prior) gets weight on both without the control; with it, a weight
counts only what the policy does with where the object (or the cue) is. 95% intervals: percentile bootstrap over seeds
(both axes of a seed resampled together). A policy whose object weight interval on the original
image reaches 0 is flagged ``PCD cannot help: object unused``.

**Divergence** of p from p_masked: the 1-D Wasserstein distance per xy dim (action units), from the
token distributions (token policies) or from the N paired samples (sample policies), mean over dims
and seeds.

    probes = collect_probes(ManiSkillSimulator("move_near", shift="cue_broken"), seeds=range(60))
    result = diagnose(policy, probes, alphas=(0.5, 1.0))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workers.contract import is_token_policy, tokens_to_values
from workers.maskers import Track2Mask
from workers.pcd.build import agent_for, policy_decoder
from workers.registry import Registry
from workers.simulators.base import Observation

EXPERT_GAIN = 15.0  # the scripted experts' xy action per metre to the goal (clip to [-1, 1]): 1.5 / 10 cm
CARRY_STEP = 27  # tabletop expert: the object is grasped and lifted; the carry toward the target starts
CARRY_STEPS = range(27, 37)  # the expert's carry phase (tabletop_tasks.waypoint_expert): valid probe frames
FLAG = "PCD cannot help: object unused"


@dataclass(frozen=True)
class ProbeFrame:
    seed: int
    instruction: str
    obs: Observation
    masked: Observation
    object_dir: np.ndarray  # [2] the expert's xy action toward the true goal
    cue_dir: np.ndarray | None  # [2] toward the goal the spurious cue implies; None: the task has no cue
    mask_ok: bool
    step: int = 0  # the frame's step in the expert's rollout


def _toward(goal_xy, tcp_xy) -> np.ndarray:
    return np.clip((np.asarray(goal_xy) - np.asarray(tcp_xy)) * EXPERT_GAIN, -1.0, 1.0)


PROBES: Registry = Registry("reliance probe")


def check_carry_step(step) -> tuple[int, ...]:
    """One frame (an int) or several (a sequence) -> the sorted frames; each must lie in the carry."""
    steps = (step,) if np.ndim(step) == 0 else tuple(step)
    if not steps:
        raise ValueError("the carry probe needs at least one frame")
    for s in steps:
        if s not in CARRY_STEPS:
            raise ValueError(f"the carry probe's frame must lie in the expert's carry phase, "
                             f"{CARRY_STEPS.start}-{CARRY_STEPS.stop - 1}; got {s}")
    return tuple(sorted({int(s) for s in steps}))


def parse_carry_step(text: str) -> tuple[int, ...]:
    """``"30"`` -> (30,); ``"27-30"`` -> (27, 28, 29, 30): `pcd reliance --carry-step`."""
    try:
        lo, dash, hi = str(text).partition("-")
        steps = range(int(lo), int(hi if dash else lo) + 1)
    except ValueError:
        raise ValueError(f"--carry-step takes a frame (30) or a range (27-30), got {text!r}") from None
    if not steps:
        raise ValueError(f"--carry-step range {text!r} is empty (write the first frame first)")
    return check_carry_step(steps)


def carry_label(steps) -> str:
    """(30,) -> ``30``; (27, 28, 29, 30) -> ``27-30``; gaps listed: ``27,30``."""
    steps = check_carry_step(steps)
    if len(steps) > 1 and steps == tuple(range(steps[0], steps[-1] + 1)):
        return f"{steps[0]}-{steps[-1]}"
    return ",".join(map(str, steps))


@PROBES.register("carry")
def carry_probe(sim, seed: int, masker, carry_step=CARRY_STEP) -> list[ProbeFrame]:
    """One frame per step of ``carry_step`` (an int or several), all on the same expert rollout."""
    steps = check_carry_step(carry_step)
    obs = sim.reset(seed)
    masker.reset(obs, sim.instruction, sim.task_objects)
    expert = sim.expert()
    frames = []
    for t in range(steps[-1] + 1):
        res = masker.mask(obs)  # trackers other than ground truth need every frame
        if t in steps:
            frames.append(_carry_frame(sim, seed, obs, res, t))
        if t < steps[-1]:
            obs, _, _ = sim.step(expert(obs, t))
    return frames


def _carry_frame(sim, seed: int, obs, res, step: int) -> ProbeFrame:
    from workers.simulators.tasks.tabletop_tasks import place_point  # lazy: the tabletop tasks import ManiSkill

    env = sim.unwrapped
    stage = env.stages[0]
    tgt = env.actors[stage.place].pose.p[0].cpu().numpy()
    tcp = env.agent.tcp.pose.p[0].cpu().numpy()
    implied = tgt.copy()
    implied[:2] = env.cue_goal  # the marker's or the table tint's (workers/simulators/scenes.py)
    return ProbeFrame(seed, sim.instruction, obs, res.masked, _toward(place_point(env, stage, tgt)[:2], tcp[:2]),
                      _toward(place_point(env, stage, implied)[:2], tcp[:2]), bool(res.ok), step)


@PROBES.register("reach")
def reach_probe(sim, seed: int, masker, carry_step=CARRY_STEP) -> list[ProbeFrame]:  # step 0; no carry
    obs = sim.reset(seed)
    masker.reset(obs, sim.instruction, sim.task_objects)
    res = masker.mask(obs)
    env = sim.unwrapped
    cube = env.cube.pose.p[0].cpu().numpy()
    tcp = env.agent.tcp.pose.p[0].cpu().numpy()
    return [ProbeFrame(seed, sim.instruction, obs, res.masked, _toward(cube[:2], tcp[:2]), None, bool(res.ok))]


def probe_for(sim) -> str:
    """``carry`` where the scene has the marker cue (tabletop tasks), else ``reach``."""
    return "carry" if hasattr(sim.unwrapped, "marker") else "reach"


def collect_probes(sim, seeds, masker=None, probe: str | None = None, carry_step=CARRY_STEP) -> list[ProbeFrame]:
    """Probe frames, seed by seed; shared by every policy diagnosed on the same scenes (paired).
    ``carry_step``: the carry probe's frame or frames (see the module docstring), one ProbeFrame each;
    the reach probe (one frame, step 0) ignores it."""

    fn = PROBES.get(probe or probe_for(sim))
    masker = masker or Track2Mask()
    return [f for s in seeds for f in fn(sim, int(s), masker, carry_step)]


# -- decisions --------------------------------------------------------------------------------------
def probe_actions(policy, probes: list[ProbeFrame], alphas=(0.5, 1.0)) -> dict[str, np.ndarray]:
    """Condition -> [seeds, 2] xy actions: ``original``, ``masked`` and ``pcd_<alpha>``."""

    agent = agent_for(policy)
    out: dict[str, list] = {"original": [], "masked": [], **{f"pcd_{a:g}": [] for a in alphas}}
    for f in probes:
        base = policy_decoder(policy, 0.0, f.seed)
        requests = [(f.obs, None, f.instruction, base), (f.masked, None, f.instruction, base)]
        requests += [(f.obs, f.masked, f.instruction, policy_decoder(policy, a, f.seed)) for a in alphas]
        actions = [a[:2] for a, _ in agent.act_many(requests)]
        for key, a in zip(out, actions, strict=True):
            out[key].append(a)
    return {k: np.array(v, dtype=np.float64) for k, v in out.items()}


def divergence(policy, probes: list[ProbeFrame], num_samples: int = 24) -> np.ndarray:
    """Per seed: mean over the xy dims of W1(p, p_masked), in action units."""
    from scipy.stats import wasserstein_distance  # lazy: scipy.stats (seconds to import), only where the test runs

    out = []
    for f in probes:
        if is_token_policy(policy):
            probs = policy.action_distribution([f.obs, f.masked], f.instruction)  # [2, D, bins]
            values = tokens_to_values(np.arange(policy.num_bins), policy.num_bins)
            w = [wasserstein_distance(values, values, probs[0, d], probs[1, d]) for d in range(2)]
        else:
            # [2, n, H, D]: both images get the same n noises (paired samples)
            x = policy.sample_actions([f.obs, f.masked], f.instruction, num_samples, f.seed)
            w = [wasserstein_distance(x[0, :, 0, d], x[1, :, 0, d]) for d in range(2)]
        out.append(float(np.mean(w)))
    return np.array(out)


# -- the fit ----------------------------------------------------------------------------------------
def _design(obj: np.ndarray, cue: np.ndarray | None, nuisance: np.ndarray | None = None,
            groups: np.ndarray | None = None) -> np.ndarray:
    n = len(obj)
    cols = [obj.T.reshape(-1)]  # x of every row, then y of every row
    if cue is not None:
        cols.append(cue.T.reshape(-1))
    zeros = np.zeros(n)
    groups = np.zeros(n) if groups is None else np.asarray(groups)
    for g in np.unique(groups):  # an intercept per axis and group (probe frame)
        ind = (groups == g).astype(float)
        cols += [np.r_[ind, zeros], np.r_[zeros, ind]]
    if nuisance is not None:  # each axis its own slope on every nuisance column
        for k in range(nuisance.shape[1]):
            cols += [np.r_[nuisance[:, k], zeros], np.r_[zeros, nuisance[:, k]]]
    return np.stack(cols, axis=1)


def _ols(actions, obj, cue, nuisance=None, groups=None) -> np.ndarray:
    coef, *_ = np.linalg.lstsq(_design(obj, cue, nuisance, groups), actions.T.reshape(-1), rcond=None)
    return coef


def _cluster_rows(clusters, n: int) -> list[np.ndarray]:
    """Row indices of each cluster (seed), in order of first appearance; None: every row its own."""
    if clusters is None:
        return [np.array([i]) for i in range(n)]
    clusters = np.asarray(clusters)
    _, first, inverse = np.unique(clusters, return_index=True, return_inverse=True)
    order = np.argsort(first)
    return [np.flatnonzero(inverse == k) for k in order]


def _resample(rows: list[np.ndarray], rng) -> np.ndarray:
    return np.concatenate([rows[k] for k in rng.integers(0, len(rows), len(rows))])


def fit_reliance(actions: np.ndarray, obj: np.ndarray, cue: np.ndarray | None, n_boot: int = 2000,
                 seed: int = 0, nuisance: np.ndarray | None = None, groups=None, clusters=None) -> dict:
    """Weights on the object (and cue) directions with percentile-bootstrap 95% intervals.
    ``nuisance`` [rows, k]: covariates held fixed (each axis gets its own slope on each), e.g. the
    gripper's xy: both directions are written from the gripper's position, so a policy that acts on
    where its gripper is (proprioception and a layout prior) would otherwise get weight on both.
    ``groups`` [rows]: an intercept per axis and group (the probe frame of a pooled fit); ``clusters``
    [rows]: what the bootstrap resamples (the seed; default: every row alone)."""
    actions, obj = np.asarray(actions, float), np.asarray(obj, float)
    cue = None if cue is None else np.asarray(cue, float)
    nuisance = None if nuisance is None else np.asarray(nuisance, float)
    groups = None if groups is None else np.asarray(groups)
    rows = _cluster_rows(clusters, len(actions))
    if len(rows) < 3:
        raise ValueError(f"the reliance fit needs at least 3 seeds, got {len(rows)}")

    def pick(x, idx):
        return None if x is None else x[idx]

    coef = _ols(actions, obj, cue, nuisance, groups)
    pred = _design(obj, cue, nuisance, groups) @ coef
    y = actions.T.reshape(-1)
    ss = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float(((y - pred) ** 2).sum()) / ss if ss > 0 else float("nan")
    rng = np.random.default_rng(seed)
    boots = []
    for _ in range(n_boot):
        idx = _resample(rows, rng)
        boots.append(_ols(actions[idx], obj[idx], pick(cue, idx), pick(nuisance, idx), pick(groups, idx))[:2])
    lo, hi = np.percentile(np.array(boots), [2.5, 97.5], axis=0)
    names = ["object"] + (["cue"] if cue is not None else [])
    out = {k: {"w": float(coef[i]), "lo": float(lo[i]), "hi": float(hi[i])} for i, k in enumerate(names)}
    out.update(cue=out.get("cue"), r2=r2, n=len(rows))
    return out


def _mean_ci(values: np.ndarray, n_boot: int = 2000, seed: int = 0, clusters=None) -> dict:
    """Mean with a percentile-bootstrap interval; ``clusters``: each cluster's rows averaged first."""
    values = np.asarray(values, float)
    per = np.array([values[r].mean() for r in _cluster_rows(clusters, len(values))])
    rng = np.random.default_rng(seed)
    means = [per[rng.integers(0, len(per), len(per))].mean() for _ in range(n_boot)]
    lo, hi = np.percentile(means, [2.5, 97.5])
    return {"mean": float(values.mean()), "lo": float(lo), "hi": float(hi)}


CONTROLS = ("none", "tcp")  # tcp: hold the gripper's xy (proprio[:2]) fixed in the fit


def check_control(control: str) -> str:
    if control not in CONTROLS:
        raise ValueError(f"control must be one of {', '.join(CONTROLS)}, got {control!r}")
    return control


def diagnose(policy, probes: list[ProbeFrame], alphas=(0.5, 1.0), n_boot: int = 2000,
             control: str = "none") -> dict:
    """The diagnostic for one policy on one set of probe frames (see the module docstring)."""
    check_control(control)
    obj = np.array([f.object_dir for f in probes])
    cue = np.array([f.cue_dir for f in probes]) if probes[0].cue_dir is not None else None
    nuisance = np.array([f.obs.proprio[:2] for f in probes], dtype=float) if control == "tcp" else None
    return summarize(probe_actions(policy, probes, alphas), obj, cue, divergence(policy, probes), n_boot,
                     mask_ok=float(np.mean([f.mask_ok for f in probes])), nuisance=nuisance,
                     groups=[f.step for f in probes], clusters=[f.seed for f in probes])


def summarize(actions: dict[str, np.ndarray], obj: np.ndarray, cue: np.ndarray | None, div: np.ndarray,
              n_boot: int = 2000, mask_ok: float = 1.0, nuisance: np.ndarray | None = None, groups=None,
              clusters=None) -> dict:
    """Fits per condition, the divergence, the verdict. ``actions``: condition -> [rows, 2], with
    ``original`` and ``masked`` among them; rows are probe frames (``groups``: their frame, ``clusters``:
    their seed; see fit_reliance)."""
    fits = {k: fit_reliance(a, obj, cue, n_boot, nuisance=nuisance, groups=groups, clusters=clusters)
            for k, a in actions.items()}
    change = np.abs(actions["original"] - actions["masked"]).mean(axis=1)
    uses_object = fits["original"]["object"]["lo"] > 0
    uses_cue = bool(fits["original"]["cue"]["lo"] > 0) if cue is not None else None
    return {"seeds": fits["original"]["n"], "frames": len(obj), "mask_ok": mask_ok, "fits": fits,
            "divergence_w1": _mean_ci(div, n_boot, clusters=clusters),
            "action_change": _mean_ci(change, n_boot, clusters=clusters),
            "uses_object": bool(uses_object), "uses_cue": uses_cue, "flag": None if uses_object else FLAG}
