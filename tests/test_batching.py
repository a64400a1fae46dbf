"""Dynamic batching: the batcher's windows, bounds and errors, and batched decisions equal to
one-at-a-time decisions for every policy family (random-weight checkpoints built by the tests)."""

import asyncio
import time

import numpy as np
import pytest
import torch

from workers.batching import BatchingConfig, DynamicBatcher
from workers.pcd import KDEConfig, TokenContrastConfig
from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding
from workers.pcd.token_agent import PCDTokenAgent
from workers.policies import load_policy
from workers.policies.base import write_checkpoint


def _echo(calls):
    def fn(batch):
        calls.append(len(batch))
        time.sleep(0.01)
        return [(x * 10, {"policy_ms": 1.0}) for x in batch]

    return fn


def _run_concurrently(batcher, items):
    async def main():
        return await asyncio.gather(*(batcher.submit(i) for i in items))

    return asyncio.run(main())


def test_concurrent_requests_share_batches_and_keep_their_own_results():
    calls = []
    out = _run_concurrently(DynamicBatcher(_echo(calls), BatchingConfig(max_batch=4, max_wait_ms=50)), list(range(10)))
    assert [r for r, _ in out] == [10 * i for i in range(10)]
    assert calls == [4, 4, 2]
    assert [info["batch_size"] for _, info in out] == [4] * 8 + [2] * 2
    assert all(info["queue_ms"] >= 0 and info["batch_ms"] >= 10 for _, info in out)


def test_max_batch_one_is_batching_off():
    calls = []
    out = _run_concurrently(DynamicBatcher(_echo(calls), BatchingConfig(max_batch=1)), list(range(5)))
    assert calls == [1] * 5 and [r for r, _ in out] == [0, 10, 20, 30, 40]


def test_a_bounded_queue_applies_back_pressure_without_dropping():
    calls = []
    batcher = DynamicBatcher(_echo(calls), BatchingConfig(max_batch=2, max_wait_ms=1, max_queue=2))
    out = _run_concurrently(batcher, list(range(9)))
    assert sorted(r for r, _ in out) == [10 * i for i in range(9)] and sum(calls) == 9 and max(calls) <= 2


def test_an_error_reaches_every_caller_of_that_batch_and_the_loop_goes_on():
    def fn(batch):
        if 3 in batch:
            raise RuntimeError("policy blew up")
        return [(x, {}) for x in batch]

    batcher = DynamicBatcher(fn, BatchingConfig(max_batch=2, max_wait_ms=20))

    async def main():
        first = await asyncio.gather(*(batcher.submit(i) for i in (2, 3)), return_exceptions=True)
        second = await batcher.submit(5)
        return first, second

    first, second = asyncio.run(main())
    assert all(isinstance(e, RuntimeError) and "blew up" in str(e) for e in first)
    assert second[0] == 5
    with pytest.raises(ValueError, match="max_batch"):
        BatchingConfig(max_batch=0)


def _obs(seed, step=0):
    from workers.simulators.base import Observation

    rng = np.random.default_rng(seed)
    return Observation(images={"base_camera": rng.integers(0, 255, (32, 32, 3), dtype=np.uint8)},
                       proprio=rng.normal(size=5).astype(np.float32), step=step)


def _checkpoint(family, path, cameras=None):
    """A random-weight checkpoint of ``family``'s small test config (optionally seeing ``cameras``)."""
    from dataclasses import replace

    from tests.test_flow_policy import SMALL as FLOW
    from tests.test_policy import SMALL as AR
    from tests.test_policy import SMALL_DIFF as DIFF
    from workers.policies.ar.modeling import ARPolicyNet
    from workers.policies.diffusion.modeling import DiffusionPolicyNet
    from workers.policies.flow.modeling import FlowPolicyNet

    nets = {"ar": (AR, ARPolicyNet), "diffusion": (DIFF, DiffusionPolicyNet), "flow": (FLOW, FlowPolicyNet)}
    cfg, net_cls = nets[family]
    if cameras is not None:
        cfg = replace(cfg, cameras=tuple(cameras))
    torch.manual_seed(0)
    write_checkpoint(path, family, cfg.to_dict(), net_cls(cfg).state_dict(), {"note": "random weights (test)"})
    return str(path)


@pytest.mark.parametrize("family", ["ar", "diffusion", "flow"])
def test_batched_decisions_equal_one_at_a_time(tmp_path, family):
    policy = load_policy(family, _checkpoint(family, tmp_path))
    if family == "ar":
        agent = PCDTokenAgent(policy)
        decoders = [TokenContrastConfig(alpha=a) for a in (0.0, 0.5, 1.0, 1.0)]
    else:
        agent = PCDSampleAgent(policy)
        decoders = [SampleDecoding(kde=KDEConfig(alpha=0.0), num_samples=4, seed=1),
                    SampleDecoding(kde=KDEConfig(alpha=1.0), num_samples=6, seed=2),
                    SampleDecoding(num_samples=4, cfg_weight=2.0, seed=3),
                    SampleDecoding(kde=KDEConfig(alpha=0.5), num_samples=4, seed=4)]
    instructions = ["pick up the red cube", "move the red cube near the green cube"] * 2
    requests = [(_obs(i, step=i), None if i == 3 else _obs(10 + i), instructions[i], decoders[i]) for i in range(4)]
    batched = agent.act_many(requests)
    for req, (action, info) in zip(requests, batched, strict=True):
        alone, _ = agent.act(*req)
        np.testing.assert_allclose(action, alone, atol=1e-5)
        assert info["policy_ms"] > 0
