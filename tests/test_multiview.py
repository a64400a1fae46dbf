"""Multi-view PCD: the base + wrist camera task, Track2Mask masking each view on its own (on frames
recorded from the simulator), and policies of every family that take both views (random weights
built by the test: the code paths, not task skill)."""

import numpy as np
import pytest
import torch

from tests.test_batching import _checkpoint
from workers.maskers import Track2Mask, Track2MaskConfig
from workers.policies import load_policy
from workers.simulators.base import Observation

INSTR = "move the red cube near the green cube"
OBJECTS = ("red cube", "green cube")


@pytest.fixture(scope="module")
def wrist_frames():
    """Observations of one expert episode of move_near_wrist (base camera + hand camera)."""
    torch.set_num_threads(1)
    from workers.simulators.maniskill import ManiSkillSimulator

    sim = ManiSkillSimulator("move_near_wrist")
    try:
        obs = sim.reset(0)
        act, frames = sim.expert(), [obs]
        for t in range(24):
            obs, _, _ = sim.step(act(obs, t))
            frames.append(obs)
        return frames
    finally:
        sim.close()


def gt(obs, cam):
    return np.isin(obs.segmentation[cam], [i for g in obs.object_ids.values() for i in g])


@pytest.mark.sim
@pytest.mark.parametrize("annotator,tracker", [("gt", "gt"), ("box", "opencv")])
def test_each_view_is_annotated_tracked_and_inpainted_on_its_own(wrist_frames, annotator, tracker):
    assert set(wrist_frames[0].images) == {"base_camera", "hand_camera"}
    masker = Track2Mask(Track2MaskConfig(annotator=annotator, tracker=tracker, dilation=0))
    masker.reset(wrist_frames[0], INSTR, OBJECTS)
    ious = {"base_camera": [], "hand_camera": []}
    for obs in wrist_frames:
        res = masker.mask(obs)
        assert res.ok and set(res.masks) == set(ious)
        for cam in ious:
            truth = gt(obs, cam) & ~np.isin(obs.segmentation[cam], obs.robot_ids)
            if truth.sum() > 30:
                ious[cam].append((res.masks[cam] & truth).sum() / (res.masks[cam] | truth).sum())
                assert not np.array_equal(res.masked.images[cam], obs.images[cam])  # this view was inpainted
    for cam, values in ious.items():
        assert values and np.mean(values) > (0.95 if annotator == "gt" else 0.6), (cam, np.mean(values))


@pytest.mark.sim
def test_a_view_without_the_objects_is_not_a_failure(wrist_frames):
    first = wrist_frames[0]
    blank = {**first.images, "hand_camera": np.full_like(first.images["hand_camera"], 90)}
    seg = {**first.segmentation, "hand_camera": np.zeros_like(first.segmentation["hand_camera"])}
    obs = Observation(images=blank, proprio=first.proprio, step=0, segmentation=seg, object_ids=first.object_ids,
                      robot_ids=first.robot_ids)
    masker = Track2Mask(Track2MaskConfig())
    masker.reset(obs, INSTR, OBJECTS)
    res = masker.mask(obs)
    assert res.ok and not res.masks["hand_camera"].any() and res.masks["base_camera"].any()
    np.testing.assert_array_equal(res.masked.images["hand_camera"], obs.images["hand_camera"])
    assert masker.missing == ()


def _two_view_checkpoint(family, path):
    return _checkpoint(family, path, cameras=("base_camera", "hand_camera"))


def _obs(seed, views=("base_camera", "hand_camera")):
    rng = np.random.default_rng(seed)
    return Observation(images={v: rng.integers(0, 255, (32, 32, 3), dtype=np.uint8) for v in views},
                       proprio=rng.normal(size=5).astype(np.float32), step=0)


@pytest.mark.parametrize("family", ["ar", "diffusion", "flow"])
def test_two_view_policies_use_both_views(tmp_path, family):
    from workers.pcd import KDEConfig, TokenContrastConfig
    from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
    from workers.pcd.token_agent import PCDTokenAgent

    policy = load_policy(family, _two_view_checkpoint(family, tmp_path))
    assert policy.cfg.cameras == ("base_camera", "hand_camera")
    o = _obs(0)
    other_wrist = Observation(images={**o.images, "hand_camera": _obs(1).images["hand_camera"]}, proprio=o.proprio,
                              step=0)
    if family == "ar":
        p1, p2 = policy.action_distribution([o], INSTR), policy.action_distribution([other_wrist], INSTR)
        action, _ = PCDTokenAgent(policy).act(o, other_wrist, INSTR, TokenContrastConfig(alpha=1.0))
    else:
        p1, p2 = policy.sample_actions([o], INSTR, 4, 0), policy.sample_actions([other_wrist], INSTR, 4, 0)
        action, _ = PCDSampleAgent(policy).act(o, other_wrist, INSTR, SampleDecoding(kde=KDEConfig(alpha=1.0),
                                                                                    num_samples=4))
    assert not np.allclose(p1, p2)  # the wrist view changes the output
    assert action.shape == (7,)
    with pytest.raises(KeyError, match="hand_camera"):
        (policy.action_distribution if family == "ar" else lambda b, i: policy.sample_actions(b, i, 2, 0))(
            [_obs(0, views=("base_camera",))], INSTR)
