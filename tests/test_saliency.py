"""Saliency: a hand-built toy model whose answer is known, and each in-house family's code path on
random weights (maps exist, are non-negative and sum to 1; they say nothing about a trained policy)."""

import numpy as np
import pytest
import torch

from tests.test_batching import _checkpoint, _obs
from workers.diagnostics.saliency import mass_inside, saliency
from workers.policies import load_policy


class QuadrantToy:
    """Action dim d = mean of colour channel d % 3 over the top-left 8x8 pixels: nothing else matters."""

    def action_scores(self, images, obs_batch, instruction, action=None, seed=0):
        patch = images[:, :8, :8, :]
        return torch.stack([patch[..., d % 3].mean(dim=(1, 2)) for d in range(7)], dim=1)


def test_toy_model_saliency_lies_exactly_where_the_answer_is():
    obs = _obs(0)
    sal = saliency(QuadrantToy(), obs, "anything", blur_sigma=0)
    quadrant = np.zeros((32, 32), bool)
    quadrant[:8, :8] = True
    assert sal.shape == (32, 32) and sal.sum() == pytest.approx(1.0)
    assert mass_inside(sal, quadrant) == pytest.approx(1.0)
    assert np.allclose(sal[quadrant], 1 / 64)  # uniform inside: every pixel of the patch counts the same
    assert np.isnan(mass_inside(np.zeros((4, 4)), np.ones((4, 4))))  # no saliency at all: undefined, not 0


@pytest.mark.parametrize("family", ["ar", "diffusion", "flow"])
def test_every_family_gives_a_normalised_map(tmp_path, family):
    policy = load_policy(family, _checkpoint(family, tmp_path))
    obs = _obs(1)
    sal = saliency(policy, obs, "pick up the red cube", action=np.zeros(7, np.float32), seed=3)
    assert sal.shape == (32, 32) and np.all(sal >= 0) and sal.sum() == pytest.approx(1.0)
    again = saliency(policy, obs, "pick up the red cube", action=np.zeros(7, np.float32), seed=3)
    np.testing.assert_allclose(sal, again, atol=1e-8)


def test_episode_saliency_feeds_every_saved_view_to_a_multi_view_policy(tmp_path):
    from workers.diagnostics.saliency import episode_saliency

    policy = load_policy("ar", _checkpoint("ar", tmp_path, cameras=("base_camera", "hand_camera")))
    rng = np.random.default_rng(0)
    frames = {f"{v}/{k}": rng.integers(0, 255, (2, 32, 32, 3), dtype=np.uint8)
              for v in ("base_camera", "hand_camera") for k in ("original", "masked")}
    gt = np.zeros((2, 32, 32), bool)
    gt[:, :16] = True
    frames.update({"base_camera/gt_mask": gt, "proprio": rng.normal(size=(2, 5)).astype(np.float32),
                   "action": np.zeros((2, 7), np.float32)})
    out = episode_saliency(policy, frames, "move the red cube near the green cube", seed=0)
    assert out["maps"]["original"].shape == (2, 32, 32) and set(out["mass_in_objects"]) == {"original", "masked"}
    assert all(0 < m < 1 for m in out["mass_in_objects"]["original"])
