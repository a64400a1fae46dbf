"""The synthetic control policy and the positive control on rendered frames.

The frames (tests/data/control_frames.npz, from scripts/render_control_frames.py) are move_near on
cue-broken scenes at the first carry step, where the control's object- and cue-implied actions differ.
With pi_c = 0.6 the base follows the cue; PCD (alpha 1, GT masks, Telea) must follow the object, the
placebo mask must leave the base's choice, and a broken pipeline (no inpainting, swapped images) must
fail the same criterion.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import ROOT
from workers.maskers import Track2Mask, Track2MaskConfig
from workers.pcd import KDEConfig, TokenContrastConfig
from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
from workers.pcd.token_agent import PCDTokenAgent
from workers.policies import load_policy
from workers.policies.base import CheckpointError
from workers.policies.control import (
    Camera,
    ControlConfig,
    ControlSamplePolicy,
    ControlTokenPolicy,
    bin_probs,
    parse_instruction,
    write_control_checkpoint,
)
from workers.simulators.base import Observation

FRAMES = ROOT / "tests" / "data" / "control_frames.npz"


def test_token_distribution_is_the_mixture_at_the_bin_centres():
    w, mu, sd = np.array([0.4, 0.6]), np.zeros((2, 7)), np.full((2, 7), 0.05)
    mu[0, 1], mu[1, 1] = 0.5, -0.3
    mu[0, 0], mu[1, 0] = 1.0, -0.3  # a belief at the box's edge keeps only its inside half
    p = bin_probs(w, mu, sd)
    assert p.shape == (7, 256) and np.allclose(p.sum(-1), 1.0)
    centres = -1 + (np.arange(256) + 0.5) * 2 / 256
    assert abs(centres[p[1].argmax()] + 0.3) < 0.01  # the heavier belief's mode wins the base argmax
    assert abs(p[1][centres > 0.1].sum() - 0.4) < 1e-3
    assert abs(centres[p[0].argmax()] + 0.3) < 0.01 and abs(p[0][centres > 0.1].sum() - 0.2 / 0.8) < 1e-2


def test_samples_are_the_mixture_and_paired_across_images():
    policy = ControlSamplePolicy(ControlConfig(pi_cue=0.6))
    o = np.zeros(7)
    o[1] = 0.5
    c = np.zeros(7)
    c[1] = -0.3
    policy.components = lambda obs, instr: (np.array([0.4, 0.6]), np.stack([o, c]), np.full((2, 7), 0.05))
    x = policy.sample_actions([None, None], "", 4000, seed=3)
    assert x.shape == (2, 4000, 1, 7)
    assert np.array_equal(x[0], x[1])  # the same draws for the original and the masked image
    assert abs((x[0, :, 0, 1] > 0.1).mean() - 0.4) < 0.03
    assert abs(x[0, :, 0, 1][x[0, :, 0, 1] < 0.1].std() - 0.05) < 0.005


def test_camera_maps_a_projected_table_point_back():
    cam = Camera((0.3, 0.0, 0.6), (-0.05, 0.0, 0.0), 0.95, 128)
    point = np.array([0.04, -0.07, 0.02])
    d = point - cam.eye
    depth = d @ cam.forward
    u = cam.centre - cam.focal * (d @ cam.left) / depth
    v = cam.centre - cam.focal * (d @ cam.up) / depth
    assert np.allclose(cam.to_plane(u, v, 0.02), point, atol=1e-9)


def test_instructions_and_checkpoints(tmp_path):
    nouns = ControlConfig().objects
    assert parse_instruction("move the red cube near the green cube", nouns) == ("red cube", "green cube", "near")
    assert parse_instruction("put the red cube on the white plate", nouns) == ("red cube", "white plate", "on")
    with pytest.raises(ValueError, match="X near/on/in the Y"):
        parse_instruction("pick up the red cube", nouns)
    write_control_checkpoint(tmp_path / "c", "control_token", ControlConfig(pi_cue=0.75))
    assert load_policy("control_token", str(tmp_path / "c")).cfg.pi_cue == 0.75
    with pytest.raises(CheckpointError, match="not 'control_sample'"):
        load_policy("control_sample", str(tmp_path / "c"))
    with pytest.raises(CheckpointError, match="missing config.json"):
        load_policy("control_token", str(tmp_path / "nothing"))
    body = json.loads((tmp_path / "c" / "config.json").read_text())
    body["config"]["pi_cue"] = 1.5
    (tmp_path / "c" / "config.json").write_text(json.dumps(body))
    with pytest.raises(CheckpointError, match="pi_cue must lie in"):
        load_policy("control_token", str(tmp_path / "c"))


def frames() -> list[tuple[Observation, Observation, str, tuple]]:
    data = np.load(FRAMES)
    ids = {kv.split(":")[0]: tuple(int(i) for i in kv.split(":")[1].split(",")) for kv in data["object_ids"]}
    robot = tuple(int(i) for i in data["robot_ids"])
    out, k = [], 0
    while f"{k}/seed" in data:
        pair = [Observation(images={"base_camera": data[f"{k}/{t}/image"]}, proprio=data[f"{k}/{t}/proprio"],
                            step=int(data[f"{k}/{t}/step"]),
                            segmentation={"base_camera": data[f"{k}/{t}/segmentation"].astype(np.int32)},
                            object_ids=ids, robot_ids=robot) for t in ("first", "carry")]
        out.append((*pair, str(data["instruction"]), tuple(str(n) for n in data["task_objects"])))
        k += 1
    return out


def follows_object(masker_cfg: Track2MaskConfig | None, decoder, swap: bool = False, sample: bool = False,
                   pi_cue: float = 0.6) -> tuple[int, int]:
    """(frames where the decision's xy is nearer the object-implied action's, frames nearer the cue's)."""
    policy = (ControlSamplePolicy if sample else ControlTokenPolicy)(ControlConfig(pi_cue=pi_cue))
    agent = (PCDSampleAgent if sample else PCDTokenAgent)(policy)
    near_object = near_cue = 0
    for k, (first, carry, instruction, objects) in enumerate(frames()):
        (_, a_o), (_, a_c) = policy.beliefs(carry, instruction)
        masked = None
        if masker_cfg is not None:
            masker = Track2Mask(masker_cfg)
            masker.reset(first, instruction, objects)
            result = masker.mask(carry)
            assert result.ok
            masked = result.masked
        obs, contrast = (masked, carry) if swap else (carry, masked)
        # sample policies: a seed per frame (every frame is step 27, so one seed would draw the same samples)
        action, _ = agent.act(obs, contrast, instruction, replace(decoder, seed=k) if sample else decoder)
        d_o, d_c = np.abs(action[:2] - a_o[:2]).sum(), np.abs(action[:2] - a_c[:2]).sum()
        near_object += d_o < d_c
        near_cue += d_c < d_o
    return near_object, near_cue


GT_TELEA = Track2MaskConfig(annotator="gt", tracker="gt", inpainter="telea", strategy="all")


@pytest.mark.skipif(not FRAMES.exists(), reason="run scripts/render_control_frames.py")
def test_the_base_follows_the_cue_and_pcd_the_object():
    assert len(frames()) == 10
    assert follows_object(None, TokenContrastConfig(alpha=0.0))[1] >= 9  # the base: the cue
    assert follows_object(GT_TELEA, TokenContrastConfig(alpha=1.0))[0] >= 9  # PCD: the object
    assert follows_object(replace(GT_TELEA, strategy="second"), TokenContrastConfig(alpha=1.0))[0] >= 9


@pytest.mark.skipif(not FRAMES.exists(), reason="run scripts/render_control_frames.py")
def test_the_placebo_mask_keeps_the_base_choice():
    assert follows_object(replace(GT_TELEA, annotator="placebo"), TokenContrastConfig(alpha=1.0))[1] >= 9


@pytest.mark.skipif(not FRAMES.exists(), reason="run scripts/render_control_frames.py")
def test_a_broken_pipeline_fails_the_same_criterion(monkeypatch):
    """Sensitivity: the criterion above is met only by a working pipeline."""
    from workers.maskers import inpainters

    monkeypatch.setitem(inpainters.INPAINTERS._items, "telea", lambda **_: (lambda image, mask: image.copy()))
    assert follows_object(GT_TELEA, TokenContrastConfig(alpha=1.0))[0] <= 1  # no inpainting: nothing contrasts
    monkeypatch.undo()
    assert follows_object(GT_TELEA, TokenContrastConfig(alpha=1.0), swap=True)[0] < 9  # images swapped


@pytest.mark.skipif(not FRAMES.exists(), reason="run scripts/render_control_frames.py")
def test_kde_pm_keeps_or_drops_the_object_samples_as_predicted():
    """pi_c 0.6: the object samples pass the 0.5 keep threshold and PCD follows them far more often than
    the base; pi_c 0.75: they are below it and PCD mostly cannot (docs/positive_control_prediction.md:
    16% -> 53% and 0% -> 18% of separated action pairs)."""
    def kde(alpha):
        return SampleDecoding(kde=KDEConfig(alpha=alpha, keep_threshold=0.5), seed=0)

    base, pcd = follows_object(None, kde(0.0), sample=True)[0], follows_object(GT_TELEA, kde(1.0), sample=True)[0]
    assert base <= 2 and pcd >= base + 5
    assert follows_object(GT_TELEA, kde(1.0), sample=True, pi_cue=0.75)[0] <= 3


def test_the_report_reads_the_committed_prediction_cell_by_cell():
    """`pcd report`'s "predicted" column is the committed table (docs/positive_control_prediction.md), keyed
    by the checkpoint's pi_c, the decoder, alpha and the mask."""
    from types import SimpleNamespace

    from orchestrator.prediction import control_predicted, read_control_prediction

    table = read_control_prediction()
    assert len(table) == 3 * 3 * 7  # pi_c x decoder x (base + 2 alphas x 3 masks)
    assert table[0.6, "token, plausibility off", 0.0, "-"] == {"move_near": 0.12, "put_on_plate": 0.03}
    assert table[0.75, "KDE-PM, keep 0.5", 1.0, "all"] == {"move_near": 0.29, "put_on_plate": 0.21}
    config = {"policies": {"tok": str(ROOT / "checkpoints" / "control_token_pc060"),
                           "kde": str(ROOT / "checkpoints" / "control_sample_pc075")}}

    def spec(policy, family, method="pcd", alpha=1.0, strategy="all", annotator="gt", task="move_near", **kw):
        return SimpleNamespace(policy=policy, family=family, method=method, alpha=alpha, strategy=strategy,
                               annotator=annotator, task=task, shift="cue_broken", plausibility=kw.get("plaus"),
                               keep_threshold=None)

    assert control_predicted(spec("tok", "control_token", "base", 0.0, None, None), config) == 0.12
    assert control_predicted(spec("tok", "control_token", alpha=0.2, task="put_on_plate"), config) == 0.91
    assert control_predicted(spec("tok", "control_token", annotator="placebo"), config) == 0.12
    assert control_predicted(spec("tok", "control_token", strategy="second", plaus=0.1), config) == 1.0
    assert control_predicted(spec("kde", "control_sample", alpha=0.2, strategy="second"), config) == 0.15
    assert control_predicted(spec("gone", "control_token"), config) is None  # no checkpoint: no prediction
