"""The decoder's knobs as grid axes, each family's reference preset, the PCD window, and the placebo mask."""

import json
import textwrap
from dataclasses import replace

import numpy as np
import pytest

from orchestrator.config import ConfigError, load_config
from orchestrator.grid import expand
from orchestrator.spec import TrialSpec
from tests.conftest import ROOT
from tests.test_masker import run, toy_obs
from tests.test_store_and_grid import spec
from workers.maskers import Track2MaskConfig
from workers.pcd import KDEConfig, TokenContrastConfig
from workers.pcd.build import trial_decoder, trial_window
from workers.pcd.config import PCDWindow, contrast_dims_of

POLICIES = {"ar": ROOT / "checkpoints" / "ar_pick_cube", "diff": ROOT / "checkpoints" / "diffusion_pick_cube"}


def config(tmp_path, grid: str):
    p = tmp_path / "sweep.yaml"
    p.write_text(textwrap.dedent(f"""
        name: t
        store: {tmp_path}/t.sqlite
        tasks: [pick_cube]
        policies: {{ar: {POLICIES['ar']}, diff: {POLICIES['diff']}}}
        grid: {grid}
        episodes: 2
    """))
    return load_config(p)


def test_new_axes_stay_out_of_old_trial_ids():
    """Trials stored before the axes existed keep their ids: unset knobs are not in the JSON."""
    data = json.loads(spec().to_json())
    assert not {"plausibility", "contrast_dims", "pcd_steps", "gripper_phase", "preset_version"} & set(data)
    s = spec(pcd_steps=(0, 20), contrast_dims="xy")
    assert TrialSpec.from_json(s.to_json()) == s and s.trial_id != spec().trial_id
    with pytest.raises(ValueError, match="unknown fields"):
        TrialSpec.from_json(json.dumps({**data, "plausability": 0.1}))


def test_each_axis_expands_only_for_the_families_it_means_something_for(tmp_path):
    cfg = config(tmp_path, "{method: [base, pcd], plausibility: [null, 0.1], keep_threshold: [null, 0.3],"
                           " contrast_dims: [arm, xy, [0, 1]], pcd_steps: [null, [0, 10]],"
                           " gripper_phase: [always, open]}")
    specs = expand(cfg)
    ar = [s for s in specs if s.policy == "ar" and s.method == "pcd"]
    diff = [s for s in specs if s.policy == "diff" and s.method == "pcd"]
    # 2 plausibility x 2 dims (arm; xy = [0, 1]) x 2 windows x 2 phases (always = unset), 2 episodes
    assert len(ar) == 2 * 2 * 2 * 2 * 2 and all(s.keep_threshold is None for s in ar)
    assert len(diff) == 2 * 2 * 2 * 2 * 2 and all(s.plausibility is None for s in diff)
    assert {s.contrast_dims for s in ar} == {None, "xy"} and {s.gripper_phase for s in ar} == {None, "open"}
    assert all(s.plausibility is None and s.pcd_steps is None for s in specs if s.method == "base")


@pytest.mark.parametrize("grid, field, words", [
    ("{plausibility: [1.0]}", "grid.plausibility", ["[0, 1)", "1.0"]),
    ("{keep_threshold: [1.5]}", "grid.keep_threshold", ["[0, 1]"]),
    ("{bandwidth_factor: [-1]}", "grid.bandwidth_factor", ["> 0"]),
    ("{contrast_dims: [transl]}", "grid.contrast_dims", ["did you mean 'translation'"]),
    ("{contrast_dims: [[0, 7]]}", "grid.contrast_dims", ["0..6"]),
    ("{pcd_steps: [[10, 10]]}", "grid.pcd_steps", ["start < stop"]),
    ("{gripper_phase: [closd]}", "grid.gripper_phase", ["did you mean 'closed'"]),
    ("{annotator: [placeb]}", "grid.annotator", ["did you mean 'placebo'"]),
    ("{alpha: [.inf]}", "grid.alpha", ["finite"]),
])
def test_bad_axis_values_name_the_field(tmp_path, grid, field, words):
    with pytest.raises(ConfigError) as err:
        config(tmp_path, grid)
    assert f"'{field}'" in str(err.value)
    for w in words:
        assert w in str(err.value)


def test_each_family_gets_its_own_reference_preset():
    ar = trial_decoder(spec(decoder_preset="reference", family="ar", alpha=0.8))
    assert ar == TokenContrastConfig.reference(0.8) and ar.prefix == "independent"
    octo = trial_decoder(spec(decoder_preset="reference", family="diffusion", alpha=1.0, num_samples=24)).kde
    assert octo == KDEConfig.reference_octo(1.0) and octo.std_ddof == 0 and octo.bandwidth_factor == 2.0
    pi0 = trial_decoder(spec(decoder_preset="reference", family="flow", alpha=0.2, num_samples=24)).kde
    assert pi0 == KDEConfig.reference_pi0(0.2) and pi0.std_ddof == 1 and pi0.bandwidth_factor == 1.0


def test_knobs_override_the_preset():
    tok = trial_decoder(spec(plausibility=0.1, contrast_dims="translation"))
    assert tok.plausibility == 0.1 and tok.contrast_dims == (0, 1, 2) and tok.safe
    kde = trial_decoder(spec(family="flow", num_samples=24, keep_threshold=0.3, bandwidth_factor=1.5,
                             decoder_preset="reference", contrast_dims="0,2")).kde
    assert (kde.keep_threshold, kde.bandwidth_factor, kde.contrast_dims, kde.std_ddof) == (0.3, 1.5, (0, 2), 1)
    assert trial_window(spec()) is None
    assert trial_window(spec(pcd_steps=(5, 9), gripper_phase="closed")) == PCDWindow((5, 9), "closed")


def test_only_pcd_contrasts_and_guidance_is_cfgs_the_axes_own_those_rules(tmp_path):
    """The rule "only PCD contrasts, only CFG guides" is the alpha and cfg axes' declaration, applied once when
    the grid expands; the decoder takes alpha and the guidance weight as the trial gives them."""
    from orchestrator.axes import axis
    from orchestrator.methods import METHODS
    from workers.pcd.build import build_decoder

    alpha, weight = axis("alpha"), axis("cfg_weight")
    assert [alpha.applies(METHODS.get(m)) for m in ("base", "pcd", "cfg")] == [False, True, False]
    assert [weight.applies(METHODS.get(m)) for m in ("base", "pcd", "cfg")] == [False, False, True]
    p = tmp_path / "sweep.yaml"
    p.write_text(f"name: t\nstore: {tmp_path}/t.sqlite\ntasks: [pick_cube]\npolicies: {{diff: {POLICIES['diff']}}}\n"
                 "grid: {method: [base, pcd, cfg], alpha: [0.7], cfg_weight: [1.5]}\nepisodes: 1\n")
    got = {s.method: (s.alpha, s.cfg_weight) for s in expand(load_config(p))}
    assert got == {"base": (0.0, 0.0), "pcd": (0.7, 0.0), "cfg": (0.0, 1.5)}
    dec = build_decoder("diffusion", alpha=0.0, cfg_weight=1.5, cfg_start=2)
    assert dec.kde.alpha == 0.0 and (dec.cfg_weight, dec.cfg_start) == (1.5, 2)
    with pytest.raises(ValueError, match="unknown decoder preset 'exactt'"):
        build_decoder("ar", 0.2, "exactt")


def test_named_contrast_dim_sets():
    assert contrast_dims_of("arm") == (0, 1, 2, 3, 4, 5) and contrast_dims_of("xy") == (0, 1)
    assert contrast_dims_of([2, 0, 2]) == (0, 2)
    with pytest.raises(ValueError, match="indices"):
        contrast_dims_of([7])


def test_the_window_gates_pcd_by_step_and_gripper_phase():
    w = PCDWindow((2, 5), "open")
    assert [w.active(t, False) for t in range(7)] == [False, False, True, True, True, False, False]
    assert not w.active(3, True)
    assert PCDWindow(gripper_phase="closed").active(100, True)
    with pytest.raises(ValueError, match="gripper_phase"):
        PCDWindow(gripper_phase="half")


class _Sim:
    instruction, task_objects, max_steps = "pick up the red cube", ("red cube",), 6

    def reset(self, seed):
        self.t = 0
        return toy_obs()

    def step(self, action):
        self.t += 1
        return replace(toy_obs(gripper=0.08 if self.t < 3 else 0.02), step=self.t), False, False


class _Agent:
    def __init__(self):
        self.masked = []

    def act(self, obs, masked, instruction, decoder):
        self.masked.append(masked is not None)
        return np.zeros(4), {"pcd_fallback": int(masked is not None and obs.step == 1)}


def test_rollout_passes_the_masked_image_only_inside_the_window():
    from workers.maskers import Track2Mask
    from workers.rollout import EpisodeSpec, rollout

    agent = _Agent()
    res = rollout(_Sim(), agent, Track2Mask(Track2MaskConfig()), EpisodeSpec(
        seed=0, decoder=None, window=PCDWindow((1, 5), "open")))
    # steps 0..5; the gripper closes from step 3 on: PCD acts at steps 1 and 2 only
    assert agent.masked == [False, True, True, False, False, False]
    assert res.pcd_fallback == pytest.approx(1 / 6)
    assert rollout(_Sim(), _Agent(), None, EpisodeSpec(seed=0, decoder=None)).pcd_fallback is None


class _ProgressSim(_Sim):
    """Grasps the source at step 2, drops it at step 4; the gripper closes in on it, then the target nears."""

    def progress(self):
        return {"grasped": 2 <= self.t - 1 < 4, "gripper_to_source": abs(3 - self.t) * 0.01,
                "source_to_target": 0.3 - 0.05 * self.t}


class _DeviatingAgent:
    """PCD moves the translation by (0.03, 0.04, 0) at odd steps; the base action is reported beside it."""

    def act(self, obs, masked, instruction, decoder):
        base = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
        moved = masked is not None and obs.step % 2 == 1
        action = base + (np.array([0.03, 0.04, 0, 0, 0, 0, -2.0]) if moved else 0.0)
        return action, {"base_action": base, "pcd_fallback": int(obs.step == 4),
                        "fallback_reason": "eps_floor" if obs.step == 4 else None}


def test_rollout_stores_the_mechanism_grasp_distances_and_pcd_deviation():
    """#43: every trial stores the first grasp, whether the object is held at the end, the closest approach,
    the final object-target distance, and for PCD trials |PCD - base| per step (mean, p90) and which
    safeguard decided; a base trial has no deviation and no safeguards."""
    from workers.maskers import Track2Mask
    from workers.rollout import EpisodeSpec, rollout

    res = rollout(_ProgressSim(), _DeviatingAgent(), Track2Mask(Track2MaskConfig()), EpisodeSpec(seed=0, decoder=None))
    stored = res.to_dict()
    assert stored["first_grasp_step"] == 2 and stored["held_at_end"] is False
    assert stored["closest_gripper_m"] == pytest.approx(0.0) and stored["final_target_m"] == pytest.approx(0.0)
    # steps 1, 3, 5 of 6 moved by 0.05 (translation) and 2.0 (gripper)
    assert stored["pcd_dev_translation_mean"] == pytest.approx(0.025)
    assert stored["pcd_dev_translation_p90"] == pytest.approx(0.05)
    assert stored["pcd_dev_gripper_mean"] == pytest.approx(1.0)
    assert stored["pcd_fallback_by"] == {"eps_floor": 1}
    base = rollout(_ProgressSim(), _DeviatingAgent(), None, EpisodeSpec(seed=0, decoder=None)).to_dict()
    assert base["first_grasp_step"] == 2 and base["pcd_dev_translation_mean"] is None
    assert base["pcd_fallback_by"] is None
    # a simulator that cannot say leaves the object fields empty, never made up
    assert rollout(_Sim(), _DeviatingAgent(), None, EpisodeSpec(seed=0, decoder=None)).closest_gripper_m is None


def test_placebo_mask_has_the_objects_shape_and_avoids_objects_and_robot():
    frames = [toy_obs(), toy_obs(shift=1)]
    gt = run(Track2MaskConfig(), frames)
    for seed in range(5):
        res = run(Track2MaskConfig(annotator="placebo", seed=seed), frames)
        again = run(Track2MaskConfig(annotator="placebo", seed=seed), frames)
        for t, (r, g, f, a) in enumerate(zip(res, gt, frames, again, strict=True)):
            m, seg = r.masks["cam"], f.segmentation["cam"]
            # the same area where it is placed; later frames lose what the moving objects cover
            assert r.ok and (m.sum() == g.masks["cam"].sum() if t == 0 else 0 < m.sum() <= g.masks["cam"].sum())
            assert not (m & np.isin(seg, (5, 6, 9))).any()  # neither task object nor robot
            assert not (m & g.masks["cam"]).any()
            np.testing.assert_array_equal(m, a.masks["cam"])  # fixed by the seed
            assert (r.masked.images["cam"][seg == 5] == f.images["cam"][seg == 5]).all()  # the object stays
    offsets = {tuple(np.argwhere(run(Track2MaskConfig(annotator="placebo", seed=s), frames)[0].masks["cam"])[0])
               for s in range(5)}
    assert len(offsets) > 1  # the place depends on the seed
