"""The AR policy: checkpoint round trip (random weights, built by the test), errors, contract."""

import json

import numpy as np
import pytest
import torch

from workers.contract import action_to_tokens, tokens_to_values
from workers.pcd import TokenContrastConfig
from workers.pcd.token_agent import PCDTokenAgent
from workers.policies import load_policy
from workers.policies.ar.configuration import ARPolicyConfig
from workers.policies.ar.modeling import ARPolicyNet
from workers.policies.ar.policy import ARPolicy
from workers.policies.base import CheckpointError, write_checkpoint
from workers.policies.flow.configuration import FlowPolicyConfig
from workers.simulators.base import Observation

SMALL = ARPolicyConfig(image_size=32, channels=8, keypoints=8, width=32, num_bins=16)


def obs(seed=0):
    rng = np.random.default_rng(seed)
    return Observation(images={"base_camera": rng.integers(0, 255, (32, 32, 3), dtype=np.uint8)},
                       proprio=rng.normal(size=5).astype(np.float32), step=0)


@pytest.fixture
def random_checkpoint(tmp_path):
    """Random weights: exercises the loading code path, says nothing about task skill."""
    torch.manual_seed(0)
    net = ARPolicyNet(SMALL)
    write_checkpoint(tmp_path, "ar", SMALL.to_dict(), net.state_dict(), {"note": "random weights (test)"})
    return tmp_path, net


def test_checkpoint_round_trip_reproduces_outputs(random_checkpoint):
    path, net = random_checkpoint
    policy = load_policy("ar", str(path))
    probs = policy.action_distribution([obs(0), obs(1)], "pick up the red cube")
    assert probs.shape == (2, 7, 16)
    np.testing.assert_allclose(probs.sum(-1), 1.0, rtol=1e-6)
    again = ARPolicy(net).action_distribution([obs(0), obs(1)], "pick up the red cube")
    np.testing.assert_allclose(probs, again, rtol=1e-6)


def test_missing_wrong_family_and_incompatible_checkpoints_are_clear_errors(random_checkpoint, tmp_path_factory):
    path, _ = random_checkpoint
    with pytest.raises(CheckpointError, match="missing config.json"):
        load_policy("ar", str(tmp_path_factory.mktemp("empty")))
    meta = json.loads((path / "config.json").read_text())
    (path / "config.json").write_text(json.dumps({**meta, "family": "diffusion"}))
    with pytest.raises(CheckpointError, match="family 'diffusion'"):
        load_policy("ar", str(path))
    (path / "config.json").write_text(json.dumps({**meta, "config": {**meta["config"], "width": 64}}))
    with pytest.raises(CheckpointError, match="does not fit"):
        load_policy("ar", str(path))


def test_checkpoint_file_holds_tensors_only(random_checkpoint):
    path, _ = random_checkpoint
    head = (path / "model.safetensors").read_bytes()[:8]
    assert int.from_bytes(head, "little") > 0  # safetensors header length, not a pickle opcode
    assert not (path / "model.safetensors").read_bytes().startswith(b"\x80")


def test_token_bins_round_trip():
    a = np.array([-1.0, -0.5, 0.0, 0.37, 1.0])
    vals = tokens_to_values(action_to_tokens(a, 256), 256)
    assert np.all(np.abs(vals - a) <= 1 / 256 + 1e-9)


def test_agent_base_equals_greedy_distribution_argmax(random_checkpoint):
    path, _ = random_checkpoint
    policy = load_policy("ar", str(path))
    agent = PCDTokenAgent(policy)
    o = obs(3)
    base, _ = agent.act(o, None, "pick up the red cube", TokenContrastConfig(alpha=0.0))
    greedy = policy.tokens_to_action(policy.action_distribution([o], "pick up the red cube")[0].argmax(-1))
    np.testing.assert_array_equal(base, greedy)
    same, info = agent.act(o, o, "pick up the red cube", TokenContrastConfig(alpha=1.0))
    np.testing.assert_array_equal(same, base)  # masked == original: PCD changes nothing
    assert info["changed_dims"] == 0


# -- diffusion family (random weights the test builds: code paths, not skill) ---------------------
from workers.pcd import KDEConfig  # noqa: E402
from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding  # noqa: E402
from workers.policies.diffusion.configuration import DiffusionPolicyConfig  # noqa: E402
from workers.policies.diffusion.modeling import DiffusionPolicyNet  # noqa: E402

SMALL_DIFF = DiffusionPolicyConfig(image_size=32, channels=8, keypoints=8, width=32, train_steps=20, sample_steps=4)


@pytest.fixture
def diffusion_checkpoint(tmp_path):
    torch.manual_seed(0)
    net = DiffusionPolicyNet(SMALL_DIFF)
    write_checkpoint(tmp_path, "diffusion", SMALL_DIFF.to_dict(), net.state_dict(), {"note": "random weights (test)"})
    return tmp_path


def test_diffusion_samples_are_batched_paired_and_seeded(diffusion_checkpoint):
    policy = load_policy("diffusion", str(diffusion_checkpoint))
    o, m = obs(0), obs(1)
    x = policy.sample_actions([o, m, o], "pick up the red cube", n=6, seed=3)
    assert x.shape == (3, 6, 4, 7) and np.all(np.isfinite(x))
    np.testing.assert_allclose(x[0], x[2], atol=1e-5)  # same image, same noise -> same samples
    np.testing.assert_allclose(x, policy.sample_actions([o, m, o], "pick up the red cube", n=6, seed=3), atol=1e-6)
    assert not np.allclose(x, policy.sample_actions([o, m, o], "pick up the red cube", n=6, seed=4))
    # guidance weight 1 is no guidance at all
    g1 = policy.sample_guided(o, m, "pick up the red cube", n=6, seed=3, guidance=1.0, start=0)
    np.testing.assert_allclose(g1, x[0], atol=1e-5)
    g2 = policy.sample_guided(o, m, "pick up the red cube", n=6, seed=3, guidance=2.0, start=0)
    assert not np.allclose(g2, x[0])


def test_sample_agent_alpha_zero_is_the_base_and_pcd_uses_both_images(diffusion_checkpoint):
    agent = PCDSampleAgent(load_policy("diffusion", str(diffusion_checkpoint)))
    o, m = obs(0), obs(1)
    base, _ = agent.act(o, None, "pick up the red cube", SampleDecoding(kde=KDEConfig(alpha=0.0), num_samples=8))
    same, _ = agent.act(o, m, "pick up the red cube", SampleDecoding(kde=KDEConfig(alpha=0.0), num_samples=8))
    np.testing.assert_array_equal(base, same)
    pcd, info = agent.act(o, m, "pick up the red cube", SampleDecoding(kde=KDEConfig(alpha=2.0), num_samples=8))
    assert pcd.shape == (7,) and np.all(np.abs(pcd) <= 1) and info["policy_ms"] > 0
    assert 0 <= info["changed_dims"] <= 7  # which dims PCD moved (tests/test_pcd_kde.py checks the count)
    cfg, _ = agent.act(o, m, "pick up the red cube", SampleDecoding(num_samples=8, cfg_weight=3.0))
    assert cfg.shape == (7,)
    with pytest.raises(ValueError, match="num_samples"):
        SampleDecoding(num_samples=1)
    with pytest.raises(CheckpointError, match="family 'diffusion'"):
        load_policy("ar", str(diffusion_checkpoint))


def synthetic_demos(folder, size: int = 32, seed: int = 0):
    """Two 6-frame episodes of random pixels and actions (for code paths, not learning)."""
    rng = np.random.default_rng(seed)
    folder.mkdir()
    for i in range(2):
        np.savez(folder / f"episode_{i:06d}.npz", images=rng.integers(0, 255, (6, size, size, 3), dtype=np.uint8),
                 proprio=rng.normal(size=(6, 5)).astype(np.float32), actions=rng.uniform(-1, 1, (6, 7)),
                 instruction=np.str_("pick up the red cube"))
    return folder


SMALL_FLOW = FlowPolicyConfig(image_size=32, hidden=32, heads=2, head_dim=16, layers=1, vision_layers=1, sample_steps=3)


@pytest.mark.parametrize("family", ["ar", "diffusion", "flow"])
def test_training_is_reproducible_from_its_seed(tmp_path, family):
    """Synthetic demos (random pixels: this checks determinism, not learning)."""
    from safetensors.torch import load_file

    from workers.policies.train import TrainConfig, train

    demos = synthetic_demos(tmp_path / "demos")
    small = {"ar": SMALL, "diffusion": SMALL_DIFF, "flow": SMALL_FLOW}[family]
    for run in ("a", "b"):
        train(family, TrainConfig(demos=str(demos), out=str(tmp_path / run), steps=3, batch_size=4, threads=1,
                            log_every=1), small)
    a, b = load_file(str(tmp_path / "a" / "model.safetensors")), load_file(str(tmp_path / "b" / "model.safetensors"))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert load_policy(family, str(tmp_path / "a")) is not None


@pytest.mark.parametrize("family", ["diffusion", "flow"])
def test_sample_policies_learn_in_unit_range_and_act_in_the_controllers_units(tmp_path, family):
    """Demos whose actions are centimetres (SIMPLER's WidowX): `pcd train` records each dim's largest magnitude
    as the action scale, the network's targets fill [-1, 1], and its samples come back in the controller's
    units (a diffusion sample is clamped to 1.5 scales). A checkpoint without the field acts as it always did.
    Synthetic demos, random weights after 3 steps: this checks the units, not learning."""
    import json

    from workers.policies.data import load_demos
    from workers.policies.train import TrainConfig, train

    folder = synthetic_demos(tmp_path / "demos")
    for f in folder.glob("*.npz"):  # shrink the demos' actions to SIMPLER's scale: 3 cm, 0.3 rad, gripper +-1
        d = dict(np.load(f))
        d["actions"] = d["actions"] * np.array([0.03, 0.03, 0.03, 0.0, 0.0, 0.3, 1.0])
        np.savez(f, **d)
    small = {"diffusion": SMALL_DIFF, "flow": SMALL_FLOW}[family]
    assert small.action_scale is None
    train(family, TrainConfig(demos=str(folder), out=str(tmp_path / "p"), steps=3, batch_size=4, threads=1,
                              log_every=1), small)
    data = load_demos(str(folder), ("base_camera",))
    scale = json.loads((tmp_path / "p" / "config.json").read_text())["config"]["action_scale"]
    assert scale == pytest.approx([*np.abs(data["actions"]).max(0)[:3], 1.0, 1.0, np.abs(data["actions"][:, 5]).max(),
                                   np.abs(data["actions"][:, 6]).max()])
    policy = load_policy(family, str(tmp_path / "p"))
    targets = policy.net.training_targets(data)
    assert float(targets.abs().amax(dim=(0, 1)).max()) == pytest.approx(1.0)
    x = policy.sample_actions([obs(0)], "pick up the red cube", n=16, seed=0)
    if family == "diffusion":
        assert np.all(np.abs(x) <= 1.5 * np.asarray(scale) + 1e-6)
    assert np.abs(x[..., 3:5]).max() > 0  # never-moving dims keep scale 1, not a divide by zero
    old = type(small)(**{**small.to_dict(), "action_scale": None})
    assert torch.equal(type(policy.net)(old).action_scale, torch.ones(7))


@pytest.mark.parametrize("family", ["ar", "diffusion"])
def test_training_can_start_from_a_checkpoint(tmp_path, family):
    """`pcd train --init`: the run starts from the checkpoint's weights (one step at a tiny learning
    rate stays next to them, far from a fresh start), keeps its config, and refuses a checkpoint of
    another family or demos of another image size. Synthetic demos, random weights."""
    from safetensors.torch import load_file

    from workers.policies.base import CheckpointError
    from workers.policies.train import TrainConfig, train

    def demos(name, size):
        return str(synthetic_demos(tmp_path / name, size, seed=size))

    small = {"ar": SMALL, "diffusion": SMALL_DIFF}[family]
    other = {"ar": "diffusion", "diffusion": "ar"}[family]
    base = dict(demos=demos("d32", 32), steps=3, batch_size=4, threads=1, log_every=1)
    train(family, TrainConfig(out=str(tmp_path / "start"), seed=0, **base), small)
    train(family, TrainConfig(out=str(tmp_path / "tuned"), seed=1, lr=1e-7, init=str(tmp_path / "start"), **base))
    train(family, TrainConfig(out=str(tmp_path / "fresh"), seed=1, lr=1e-7, **base), small)
    start, tuned, fresh = (load_file(str(tmp_path / r / "model.safetensors")) for r in ("start", "tuned", "fresh"))
    assert start.keys() == tuned.keys()
    near = max(float((start[k].float() - tuned[k].float()).abs().max()) for k in start)
    far = max(float((start[k].float() - fresh[k].float()).abs().max()) for k in start)
    assert near < 1e-4 < far
    assert load_policy(family, str(tmp_path / "tuned")) is not None

    with pytest.raises(CheckpointError, match=f"family '{family}'"):
        train(other, TrainConfig(out=str(tmp_path / "x"), init=str(tmp_path / "start"), **base))
    with pytest.raises(ValueError, match="image_size 32 .checkpoint. vs 16 .demos."):
        train(family, TrainConfig(out=str(tmp_path / "y"), init=str(tmp_path / "start"),
                            **{**base, "demos": demos("d16", 16)}))


def test_a_fresh_policy_may_take_another_familys_image_encoder_frozen(tmp_path):
    """`pcd train --vision-from` (#29): a diffusion policy starts with a token policy's CNN, copied
    tensor for tensor, and training leaves it as it was (frozen) while the rest of the network moves; an
    encoder of another shape, a checkpoint without one or a fine-tune is refused by name. Synthetic demos,
    random weights: this checks the code path, not learning."""
    from dataclasses import replace

    from safetensors.torch import load_file

    from workers.policies.train import TrainConfig, train

    base = dict(demos=str(synthetic_demos(tmp_path / "demos")), steps=3, batch_size=4, threads=1, log_every=1)
    train("ar", TrainConfig(out=str(tmp_path / "ar"), **base), SMALL)
    train("diffusion", TrainConfig(out=str(tmp_path / "fresh"), **base), SMALL_DIFF)
    train("diffusion", TrainConfig(out=str(tmp_path / "d"), vision_from=str(tmp_path / "ar"), **base), SMALL_DIFF)
    ar, fresh, d = (load_file(str(tmp_path / r / "model.safetensors")) for r in ("ar", "fresh", "d"))
    cnn = [k for k in d if k.startswith("encoder.")]
    assert cnn and all(torch.equal(d[k], ar[k]) for k in cnn)
    assert not all(torch.equal(d[k], fresh[k]) for k in cnn)  # not the fresh run's own CNN
    moved = [k for k in d if k.startswith("denoiser.") and not torch.equal(d[k], fresh[k])]
    assert moved  # the rest trained (seeded like the fresh run, so only training can part them)
    assert load_policy("diffusion", str(tmp_path / "d")) is not None

    train("ar", TrainConfig(out=str(tmp_path / "wide"), **base), replace(SMALL, channels=16))
    with pytest.raises(ValueError, match="encoder shapes differ"):
        train("diffusion", TrainConfig(out=str(tmp_path / "x"), vision_from=str(tmp_path / "wide"), **base), SMALL_DIFF)
    train("diffusion", TrainConfig(out=str(tmp_path / "vit"), encoder="vit", **base))
    for source, error in (("vit", "is not this network.s"), ("nothing", "no checkpoint at")):
        with pytest.raises(ValueError, match=error):
            train("diffusion", TrainConfig(out=str(tmp_path / "x"), vision_from=str(tmp_path / source), **base),
                  SMALL_DIFF)
    with pytest.raises(ValueError, match="vision_from is for fresh weights"):
        train("diffusion", TrainConfig(out=str(tmp_path / "x"), vision_from=str(tmp_path / "ar"),
                                       init=str(tmp_path / "d"), **base))


def test_a_flow_policy_distils_another_policys_cnn_into_its_siglip_tower_then_freezes_it(tmp_path):
    """`pcd train --family flow --vision-from` (#29): π0's SigLIP tower cannot take a CNN's weights, so it first
    learns to give the CNN's keypoints (distill_steps batches), then stays frozen while the rest trains: runs of
    3 and 6 training steps after the same distillation keep the same tower and differ elsewhere, the tower is not
    a fresh run's, and the summary reports the distillation. A checkpoint without a CNN is refused by name.
    Synthetic demos, random weights: this checks the code path, not learning."""
    from safetensors.torch import load_file

    from workers.policies.train import TrainConfig, train

    base = dict(demos=str(synthetic_demos(tmp_path / "demos")), batch_size=4, threads=1, log_every=1)
    train("ar", TrainConfig(out=str(tmp_path / "ar"), steps=3, **base), SMALL)
    train("flow", TrainConfig(out=str(tmp_path / "fresh"), steps=3, **base), SMALL_FLOW)
    runs = {}
    for steps in (3, 6):
        summary = train("flow", TrainConfig(out=str(tmp_path / f"f{steps}"), steps=steps, distill_steps=4,
                                            vision_from=str(tmp_path / "ar"), **base), SMALL_FLOW)
        assert summary["vision_distill"]["from"] == str(tmp_path / "ar")
        assert np.isfinite(summary["vision_distill"]["explained_held_out"])
        runs[steps] = load_file(str(tmp_path / f"f{steps}" / "model.safetensors"))
    fresh = load_file(str(tmp_path / "fresh" / "model.safetensors"))
    tower = [k for k in fresh if ".vision_tower." in k and ".head." not in k]
    assert tower and all(torch.equal(runs[3][k], runs[6][k]) for k in tower)  # frozen after the distillation
    assert not all(torch.equal(runs[3][k], fresh[k]) for k in tower)  # and distilled: not the fresh tower
    rest = [k for k in fresh if ".vision_tower." not in k]
    assert any(not torch.equal(runs[3][k], runs[6][k]) for k in rest)  # the rest trained on
    assert load_policy("flow", str(tmp_path / "f3")) is not None
    with pytest.raises(ValueError, match="is distilled from a CNN image encoder"):
        train("flow", TrainConfig(out=str(tmp_path / "x"), steps=3, vision_from=str(tmp_path / "fresh"), **base),
              SMALL_FLOW)


def test_the_diffusion_family_takes_a_vit_encoder(tmp_path):
    """`pcd train --family diffusion --encoder vit` (#9, attempt 15): the checkpoint records the
    encoder, holds a SigLIP tower and no CNN, loads and samples, and its samples depend on the image;
    training is reproducible from its seed. The other families and fine-tunes refuse the choice.
    Synthetic demos and a few steps: this checks the code path, not learning."""
    from dataclasses import replace

    from safetensors.torch import load_file

    from workers.policies.train import TrainConfig, train

    demos = synthetic_demos(tmp_path / "demos")
    base = dict(demos=str(demos), steps=3, batch_size=4, threads=1, log_every=1, encoder="vit")
    for run in ("a", "b"):
        train("diffusion", TrainConfig(out=str(tmp_path / run), **base))
    a, b = load_file(str(tmp_path / "a" / "model.safetensors")), load_file(str(tmp_path / "b" / "model.safetensors"))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert any(k.startswith("vision.") for k in a) and not any(k.startswith("encoder.") for k in a)
    assert json.loads((tmp_path / "a" / "config.json").read_text())["config"]["encoder"] == "vit"
    policy = load_policy("diffusion", str(tmp_path / "a"))
    x = policy.sample_actions([obs(0), obs(1)], "pick up the red cube", n=4, seed=0)
    assert x.shape == (2, 4, 4, 7) and np.all(np.isfinite(x)) and not np.allclose(x[0], x[1])

    with pytest.raises(ValueError, match="ar family has one image encoder"):
        train("ar", TrainConfig(out=str(tmp_path / "x"), **base))
    with pytest.raises(ValueError, match="keeps its checkpoint's encoder"):
        train("diffusion", TrainConfig(out=str(tmp_path / "y"), init=str(tmp_path / "a"), **base))
    with pytest.raises(ValueError, match="encoder must be cnn or vit"):
        replace(SMALL_DIFF, encoder="resnet")
    with pytest.raises(ValueError, match="multiple of patch_size"):
        replace(SMALL_DIFF, encoder="vit", image_size=40)


def test_the_diffusion_denoiser_may_predict_the_clean_chunk(tmp_path):
    """`pcd train --family diffusion --prediction sample` (#9, attempt 20): the loss compares the
    denoiser's output with the clean chunk, eps is derived from it (so DDIM, CFG and PCD sample as
    before), the checkpoint records the choice, and a fine-tune may retarget an epsilon checkpoint.
    Random weights and a few steps: code paths, not learning."""
    from dataclasses import replace

    from workers.policies.train import TrainConfig, train

    net = DiffusionPolicyNet(replace(SMALL_DIFF, prediction="sample"))
    ctx, x = torch.randn(3, SMALL_DIFF.width), torch.randn(3, SMALL_DIFF.horizon, 7)
    t = torch.tensor([0, SMALL_DIFF.train_steps // 2, SMALL_DIFF.train_steps - 1])
    a = net.alphas_cumprod[t].view(-1, 1, 1)
    x0 = net._out(x, t, ctx)
    torch.testing.assert_close((x - (1 - a).sqrt() * net.eps(x, t, ctx)) / a.sqrt(), x0, atol=1e-4, rtol=1e-4)
    actions = torch.rand(3, SMALL_DIFF.horizon, 7)
    net._out = lambda noisy, t, ctx: actions  # a denoiser that knows the clean chunk has zero loss
    assert float(net.loss(ctx, actions, torch.Generator().manual_seed(0))) == 0.0
    with pytest.raises(ValueError, match="prediction must be epsilon or sample"):
        replace(SMALL_DIFF, prediction="v")

    demos = synthetic_demos(tmp_path / "demos")
    base = dict(demos=str(demos), steps=2, batch_size=4, threads=1, log_every=1)
    train("diffusion", TrainConfig(out=str(tmp_path / "eps"), **base))
    train("diffusion", TrainConfig(out=str(tmp_path / "x0"), init=str(tmp_path / "eps"), prediction="sample", **base))
    config = json.loads((tmp_path / "x0" / "config.json").read_text())["config"]
    assert config["prediction"] == "sample"
    assert json.loads((tmp_path / "eps" / "config.json").read_text())["config"]["prediction"] == "epsilon"
    x = load_policy("diffusion", str(tmp_path / "x0")).sample_actions([obs(0), obs(1)], "pick up the red cube",
                                                                      n=4, seed=0)
    assert x.shape == (2, 4, 4, 7) and np.all(np.isfinite(x)) and not np.allclose(x[0], x[1])
    with pytest.raises(ValueError, match="diffusion family choice"):
        train("ar", TrainConfig(out=str(tmp_path / "ar"), prediction="sample", **base))
    with pytest.raises(ValueError, match="either a model config or the choices"):  # not silently dropped
        train("diffusion", TrainConfig(out=str(tmp_path / "both"), prediction="sample", **base), SMALL_DIFF)


@pytest.mark.parametrize("steps", [1, 2, 3, 12])
def test_fit_runs_any_number_of_steps(steps):
    """Very short runs (OneCycleLR divides by zero on 2 steps) train at a constant rate; the loss of a
    one-parameter least-squares problem moves towards its solution either way."""
    from types import SimpleNamespace

    from workers.policies.train import fit

    w = torch.nn.Linear(1, 1, bias=False)
    torch.nn.init.zeros_(w.weight)
    cfg = SimpleNamespace(lr=0.1, weight_decay=0.0, steps=steps, batch_size=4, log_every=1)
    x = torch.ones(8, 1)
    out = fit(w, cfg, 8, lambda idx, gen: ((w(x[idx]) - 1.0) ** 2).mean(), torch.Generator().manual_seed(0), "t")
    assert out["final_loss"] <= 1.0 and float(w.weight) > 0.0
