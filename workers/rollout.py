"""The episode loop, written against the three small contracts (simulator, masker, agent).

    result = rollout(sim, agent, masker, EpisodeSpec(seed=3, decoder=TokenContrastConfig(alpha=1.0)))

``agent.act(obs, masked_obs | None, instruction, decoder) -> (action, info)``; ``masker`` may be None
(the base method). A step whose mask failed gets the base action (the paper's rule) and is counted. An agent
that decides a chunk to run open loop (``info["planned"]``: the next steps' ``(action, info)``) is not asked
again until those have run, so the rule then holds per decision: a chunk decided on a failed mask is the base
pick, and a mask that fails while a chunk runs is counted but changes nothing. The masker still sees every
frame (a tracker follows the objects through them). A policy that reads a window of observations
(``agent.observation_window`` > 1, a LeRobot Diffusion Policy's ``n_obs_steps``) gets its earlier views in
``obs.history``, the masked observation the masked ones: two histories, kept apart, as LeRobot's PCD port keeps
two observation queues.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np

from workers.maskers.post import gripper_closed
from workers.pcd.config import PCDWindow
from workers.simulators.base import policy_view


@dataclass(frozen=True)
class EpisodeSpec:
    seed: int
    decoder: object  # TokenContrastConfig | KDEConfig
    use_masker: bool = True
    stop_on_success: bool = False  # False: run the full horizon so final-step success means something
    keep_frames: bool = False  # keep original / mask / masked frames per step (for the episode viewer)
    keep_trace: bool = False  # keep one row per step (action, success, mask ok, timings)
    window: PCDWindow | None = None  # when PCD acts (env-step window, gripper phase); None = every step
    max_steps: int | None = None  # end the episode after this many steps (None: the task's horizon)


@dataclass
class EpisodeResult:
    success_any: bool
    success_final: bool
    first_success_step: int | None
    steps: int
    mask_failures: int
    timings_ms: dict[str, float] = field(default_factory=dict)  # mean per step, by stage
    changed_dims: int = 0  # summed over steps: action dims where PCD's pick differed from the base's (token or sample)
    pcd_fallback: float | None = None  # share of steps where a default-preset safeguard decided (None: no masker)
    policy_rss_mb: float = 0.0  # peak resident memory the policy reported (replica process), if it does
    # The mechanism (docs/configs.md, "What a trial stores"); None where the simulator or the agent cannot say:
    pcd_fallback_by: dict[str, int] | None = None  # steps whose pick a safeguard decided, by which safeguard
    first_grasp_step: int | None = None  # the first step after which the task's source object was grasped
    held_at_end: bool | None = None  # grasped after the last step
    closest_gripper_m: float | None = None  # the closest the gripper (TCP) came to the source object, metres
    final_target_m: float | None = None  # source object to its target after the last step, metres
    # |PCD action - the same step's base action| over every step of the episode (a step where PCD did not act
    # counts 0): the translation dims' Euclidean norm and the gripper's, in action units; PCD trials only
    pcd_dev_translation_mean: float | None = None
    pcd_dev_translation_p90: float | None = None
    pcd_dev_gripper_mean: float | None = None
    pcd_dev_gripper_p90: float | None = None
    frames: dict | None = None  # with keep_frames: camera -> {"original", "gt_mask", "mask", "masked"} [T, ...],
    #                             plus "proprio" [T, P] and "action" [T, D]
    trace: list[dict] | None = None  # with keep_trace: one dict per step

    def to_dict(self) -> dict:
        """The stored result (frames travel separately: they go to the artifact folder)."""
        out = asdict(self)
        out.pop("frames")
        out.pop("trace")
        return out


class _Timer:
    def __init__(self):
        self.totals: dict[str, float] = {}

    def add(self, key: str, ms: float) -> None:
        self.totals[key] = self.totals.get(key, 0.0) + ms

    def means(self, steps: int) -> dict[str, float]:
        return {k: round(v / max(steps, 1), 3) for k, v in self.totals.items()}


def rollout(sim, agent, masker, spec: EpisodeSpec, heartbeat=None) -> EpisodeResult:
    """``heartbeat()``, if given, is called before every step (a watchdog's pulse)."""
    timer = _Timer()
    t0 = time.perf_counter()
    obs = sim.reset(spec.seed)
    timer.add("reset_ms", 1e3 * (time.perf_counter() - t0))
    use_masker = spec.use_masker and masker is not None
    if use_masker:
        masker.reset(obs, sim.instruction, sim.task_objects)
    success_any, first, failures, changed, steps = False, None, 0, 0, 0
    success, rss, fallbacks = False, 0.0, 0
    frames = _FrameLog() if spec.keep_frames else None
    if frames is not None:
        frames.instruction = sim.instruction
    trace: list[dict] | None = [] if spec.keep_trace else None
    mechanism = _Mechanism(getattr(sim, "progress", None))
    planned: list[tuple] = []  # the rest of the last decided chunk, run open loop
    history = _History(int(getattr(agent, "observation_window", 1) or 1))
    for t in range(min(sim.max_steps, spec.max_steps or sim.max_steps)):
        if heartbeat is not None:
            heartbeat()
        res, masked = _mask(masker, obs, spec.window, timer) if use_masker else (None, None)
        failures += res is not None and not res.ok
        if frames is not None:
            frames.add(obs, res)
        if planned:
            action, info = planned.pop(0)
            if history.size > 1:  # the frames a chunk runs through are the next decision's history
                history.push(*_policy_inputs(sim, obs, masked, timer))
        else:
            obs_in, masked = _policy_inputs(sim, obs, masked, timer)
            action, info = agent.act(*history.attach(obs_in, masked), sim.instruction, spec.decoder)
            planned = list(info.pop("planned", ()))
            history.push(obs_in, masked)
        if frames is not None:
            frames.actions.append(np.asarray(action, dtype=np.float32))
        timer.add("policy_ms", info.get("policy_ms", 0.0))
        if "queue_ms" in info:  # behind a batching replica: time spent waiting for the batch to start
            timer.add("queue_ms", info["queue_ms"])
        changed += info.get("changed_dims", 0)
        fallbacks += bool(info.get("pcd_fallback", 0))
        mechanism.decided(action, info, use_masker)
        rss = max(rss, info.get("policy_rss_mb", 0.0))
        t2 = time.perf_counter()
        obs, success, done = sim.step(np.asarray(action))
        env_ms = 1e3 * (time.perf_counter() - t2)
        timer.add("env_ms", env_ms)
        for key, ms in getattr(sim, "last_timings", {}).items():  # physics_ms, render_ms where the sim splits them
            timer.add(key, ms)
        if "transport_ms" in info:  # behind a policy replica: the round trip less the replica's own time
            timer.add("transport_ms", info["transport_ms"])
        mechanism.stepped(t)
        if trace is not None:
            trace.append(_trace_row(t, action, success, res, info, env_ms, masked is not None))
        steps = t + 1
        if success and not success_any:
            success_any, first = True, t
        if done or (success and spec.stop_on_success):
            break
    return EpisodeResult(success_any=success_any, success_final=bool(success), first_success_step=first,
                         steps=steps, mask_failures=failures, timings_ms=timer.means(steps),
                         changed_dims=changed, policy_rss_mb=rss, trace=trace,
                         pcd_fallback=fallbacks / max(steps, 1) if use_masker else None,
                         frames=frames.arrays() if frames is not None else None, **mechanism.fields())


class _Mechanism:
    """What an episode did with the task's objects (the simulator's ``progress()``: grasped, gripper to source,
    source to target, after each step) and how far PCD moved each step's action from that step's base action
    (``info["base_action"]``), plus which safeguard decided a PCD pick (``info["fallback_reason"]``)."""

    def __init__(self, progress):
        self.progress = progress
        self.first_grasp: int | None = None
        self.held: bool | None = None
        self.closest: float | None = None
        self.final_target: float | None = None
        self.translation: list[float] = []
        self.gripper: list[float] = []
        self.with_base = True
        self.by_reason: dict[str, int] | None = None

    def decided(self, action, info: dict, use_masker: bool) -> None:
        if use_masker:
            self.by_reason = self.by_reason if self.by_reason is not None else {}
            why = info.get("fallback_reason")
            if why is not None:
                self.by_reason[why] = self.by_reason.get(why, 0) + 1
        if not use_masker:
            return
        base = info.get("base_action")
        if base is None:  # an agent that does not report its base action (CFG, an old remote agent)
            self.with_base = False
            return
        d = np.asarray(action, dtype=np.float64) - np.asarray(base, dtype=np.float64)
        self.translation.append(float(np.linalg.norm(d[:3])))
        self.gripper.append(float(abs(d[-1])))

    def stepped(self, t: int) -> None:
        if self.progress is None:
            return
        p = self.progress()
        if p["grasped"] and self.first_grasp is None:
            self.first_grasp = t
        self.held = bool(p["grasped"])
        gap = float(p["gripper_to_source"])
        self.closest = gap if self.closest is None else min(self.closest, gap)
        self.final_target = None if p.get("source_to_target") is None else float(p["source_to_target"])

    def fields(self) -> dict:
        out = {"pcd_fallback_by": self.by_reason, "first_grasp_step": self.first_grasp, "held_at_end": self.held,
               "closest_gripper_m": self.closest, "final_target_m": self.final_target}
        if self.by_reason is not None and self.with_base and self.translation:  # a masked arm with paired bases
            tr, gr = np.asarray(self.translation), np.asarray(self.gripper)
            out.update(pcd_dev_translation_mean=float(tr.mean()), pcd_dev_translation_p90=float(np.quantile(tr, 0.9)),
                       pcd_dev_gripper_mean=float(gr.mean()), pcd_dev_gripper_p90=float(np.quantile(gr, 0.9)))
        return out


def _mask(masker, obs, window: PCDWindow | None, timer: _Timer):
    """The masker's result on this frame, and the masked frame PCD contrasts (None where it sits out)."""
    t1 = time.perf_counter()
    res = masker.mask(obs)
    timer.add("mask_ms", 1e3 * (time.perf_counter() - t1))
    if "transport_ms" in res.timings:  # a masker in another process
        timer.add("mask_transport_ms", res.timings["transport_ms"])
    return res, (res.masked if res.ok and _pcd_acts(window, obs) else None)


class _History:
    """The policy's earlier views for a policy that reads ``size`` observations (``agent.observation_window``): the
    original frames and the masked frames in two histories kept apart. A frame whose mask failed, or where PCD
    sits out, enters the masked history as its original (the nearest thing to a masked view there is)."""

    def __init__(self, size: int):
        self.size = size
        self.past: list[tuple] = []

    def attach(self, obs, masked):
        if self.size <= 1:
            return obs, masked
        originals = tuple(o for o, _ in self.past)
        return (obs.with_history(originals),
                None if masked is None else masked.with_history(tuple(m for _, m in self.past)))

    def push(self, obs, masked) -> None:
        if self.size > 1:
            self.past = [*self.past, (obs, obs if masked is None else masked)][-(self.size - 1):]


def _policy_inputs(sim, obs, masked, timer: _Timer):
    """The frames at the policy's input size, where the simulator renders them larger (SIMPLER)."""
    size = getattr(sim, "policy_size", None)
    if size is None:
        return obs, masked
    t2 = time.perf_counter()
    view = policy_view(obs, size), None if masked is None else policy_view(masked, size)
    timer.add("resize_ms", 1e3 * (time.perf_counter() - t2))
    return view


def _trace_row(t: int, action, success, res, info: dict, env_ms: float, pcd_acts: bool) -> dict:
    return {"step": t, "action": np.asarray(action, dtype=np.float32).tolist(), "success": bool(success),
            "mask_ok": None if res is None else bool(res.ok), "policy_ms": info.get("policy_ms", 0.0),
            "env_ms": env_ms, "changed_dims": info.get("changed_dims", 0),
            "batch_size": info.get("batch_size", 1), "pcd_fallback": int(info.get("pcd_fallback", 0)),
            "pcd_acts": pcd_acts}


def _pcd_acts(window: PCDWindow | None, obs) -> bool:
    return window is None or window.active(obs.step, gripper_closed(obs.proprio))


class _FrameLog:
    """Per step: every camera's original frame, the ground-truth task-object mask (for saliency and
    mask-quality views) and, with a masker, its mask and masked frame; plus proprio and action."""

    def __init__(self):
        self.steps: list[tuple] = []
        self.instruction = ""
        self.proprio: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []

    def add(self, obs, res) -> None:
        ids = [i for group in obs.object_ids.values() for i in group]
        gt = {cam: np.isin(seg, ids) for cam, seg in obs.segmentation.items()}
        self.steps.append((obs.images, None if res is None else res.masks,
                           None if res is None else res.masked.images, gt))
        self.proprio.append(np.asarray(obs.proprio, dtype=np.float32))

    def arrays(self) -> dict:
        out: dict = {"proprio": np.stack(self.proprio), "action": np.stack(self.actions),
                     "instruction": np.str_(self.instruction)}
        for cam in self.steps[0][0]:
            original = np.stack([s[0][cam] for s in self.steps])
            entry = {"original": original}
            if cam in self.steps[0][3]:
                entry["gt_mask"] = np.stack([s[3][cam] for s in self.steps])
            if self.steps[0][1] is not None:
                entry["mask"] = np.stack([s[1][cam] for s in self.steps])
                entry["masked"] = np.stack([s[2][cam] for s in self.steps])
            out[cam] = entry
        return out
