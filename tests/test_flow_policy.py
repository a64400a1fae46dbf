"""The flow-matching family (transformers' π0, small config). Random weights built and saved by the
test: these check the code paths (loading, pairing, seeding, batching, guidance), not task skill."""

import numpy as np
import pytest
import torch

from workers.pcd import KDEConfig
from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
from workers.policies import load_policy
from workers.policies.base import CheckpointError, SampleRequest, paired_noise, write_checkpoint
from workers.policies.flow.configuration import FlowPolicyConfig
from workers.policies.flow.modeling import FlowPolicyNet
from workers.policies.tokenizer import tokenize
from workers.simulators.base import Observation

SMALL = FlowPolicyConfig(image_size=32, hidden=32, heads=2, head_dim=16, layers=1, vision_layers=1, sample_steps=3)
INSTR = "pick up the red cube"


def obs(seed=0):
    rng = np.random.default_rng(seed)
    return Observation(images={"base_camera": rng.integers(0, 255, (32, 32, 3), dtype=np.uint8)},
                       proprio=rng.normal(size=5).astype(np.float32), step=0)


@pytest.fixture(scope="module")
def flow_checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    net = FlowPolicyNet(SMALL)
    path = tmp_path_factory.mktemp("flow")
    write_checkpoint(path, "flow", SMALL.to_dict(), net.state_dict(), {"note": "random weights (test)"})
    return path, net


def test_checkpoint_round_trip_is_a_pi0_with_the_same_outputs(flow_checkpoint):
    from transformers import PI0ForConditionalGeneration

    path, net = flow_checkpoint
    policy = load_policy("flow", str(path))
    assert isinstance(policy.net.pi0, PI0ForConditionalGeneration)
    o = obs(0)
    a = policy.sample_actions([o], INSTR, n=4, seed=1)
    original = FlowPolicyNet(SMALL)
    original.load_state_dict(net.state_dict())
    prefix = original.eval().prefix(torch.from_numpy(o.images["base_camera"])[None],
                                    torch.from_numpy(tokenize(INSTR))[None])
    b = original.sample(prefix, torch.from_numpy(o.proprio)[None], torch.zeros(4, dtype=torch.long),
                        paired_noise(1, 4, 1, SMALL.horizon, SMALL.action_dim))
    np.testing.assert_allclose(a[0], b.detach().numpy(), atol=1e-5)


def test_own_sampler_equals_transformers_sample_actions(flow_checkpoint):
    """Encoding each image once and repeating its KV cache gives what π0's own sampler gives."""
    _, net = flow_checkpoint
    net = net.eval()
    o = obs(2)
    images = torch.from_numpy(o.images["base_camera"])[None].repeat(3, 1, 1, 1)
    words = torch.from_numpy(tokenize(INSTR))[None].repeat(3, 1)
    noise = torch.randn(3, SMALL.horizon, SMALL.action_dim, generator=torch.Generator().manual_seed(0))
    state = torch.from_numpy(o.proprio)[None].repeat(3, 1)
    ref = net.pi0.sample_actions(state=state, noise=noise, num_steps=SMALL.sample_steps, **net.inputs(images, words))
    ours = net.sample(net.prefix(images[:1], words[:1]), state[:1], torch.zeros(3, dtype=torch.long), noise)
    np.testing.assert_allclose(ours.detach().numpy(), ref.numpy(), atol=1e-5)


def test_samples_are_paired_seeded_batched_and_guided(flow_checkpoint):
    policy = load_policy("flow", str(flow_checkpoint[0]))
    o, m = obs(0), obs(1)
    x = policy.sample_actions([o, m, o], INSTR, n=5, seed=3)
    assert x.shape == (3, 5, SMALL.horizon, 7) and np.all(np.isfinite(x))
    np.testing.assert_allclose(x[0], x[2], atol=1e-5)
    assert not np.allclose(x[0], x[1])  # the image matters
    assert not np.allclose(x, policy.sample_actions([o, m, o], INSTR, n=5, seed=4))
    many = policy.sample_many([SampleRequest([o, m], INSTR, 5, 3), SampleRequest([m], "lift it", 2, 9)])
    np.testing.assert_allclose(many[0], x[:2], atol=1e-5)
    np.testing.assert_allclose(many[1], policy.sample_actions([m], "lift it", 2, 9), atol=1e-5)
    g1 = policy.sample_guided(o, m, INSTR, n=5, seed=3, guidance=1.0, start=0)
    np.testing.assert_allclose(g1, x[0], atol=1e-5)
    g2 = policy.sample_guided(o, m, INSTR, n=5, seed=3, guidance=2.5, start=0)
    late = policy.sample_guided(o, m, INSTR, n=5, seed=3, guidance=2.5, start=2)
    assert not np.allclose(g2, x[0]) and not np.allclose(late, g2)


def test_sample_agent_drives_the_flow_policy(flow_checkpoint):
    agent = PCDSampleAgent(load_policy("flow", str(flow_checkpoint[0])))
    o, m = obs(0), obs(1)
    base, _ = agent.act(o, None, INSTR, SampleDecoding(kde=KDEConfig(alpha=0.0), num_samples=6))
    pcd, info = agent.act(o, m, INSTR, SampleDecoding(kde=KDEConfig(alpha=1.0), num_samples=6))
    cfg, _ = agent.act(o, m, INSTR, SampleDecoding(num_samples=6, cfg_weight=2.0, cfg_start=1))
    assert base.shape == pcd.shape == cfg.shape == (7,) and info["policy_ms"] > 0
    with pytest.raises(CheckpointError, match="family 'flow'"):
        load_policy("diffusion", str(flow_checkpoint[0]))
