"""KDE-PM: the reference semantics against a plain re-derivation, plus the safe defaults."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from workers.pcd import KDEConfig, base_action, decode_samples
from workers.pcd.kde import bandwidth

N, T, D = 6, 2, 7
samples = arrays(np.float64, (N, T, D), elements=st.floats(-1, 1, width=32))
alphas = st.floats(0.0, 3.0)


def naive_reference(x, xm, alpha, factor, keep, ddof=0):
    """The authors' KDE-PM, element by element, with no vectorisation.

    Returns, per (t, d), the score of every sample; the decoded value must be a sample whose score ties
    the maximum (symmetric samples give exactly tied densities that differ only by rounding)."""
    n = x.shape[0]
    scores = np.zeros(x.shape)
    for t in range(x.shape[1]):
        for d in range(x.shape[2]):
            h = factor * 1.06 * np.std(x[:, t, d], ddof=ddof) * n ** (-0.2)
            hm = factor * 1.06 * np.std(xm[:, t, d], ddof=ddof) * n ** (-0.2)
            p = np.array([np.mean(np.exp(-0.5 * ((xj - x[:, t, d]) / h) ** 2)) / (h * np.sqrt(2 * np.pi))
                          for xj in x[:, t, d]])
            pm = np.array([np.mean(np.exp(-0.5 * ((xj - xm[:, t, d]) / hm) ** 2)) / (hm * np.sqrt(2 * np.pi))
                           for xj in x[:, t, d]])
            star = p * (p / pm) ** alpha
            star[p < keep * p.max()] = 0
            scores[:, t, d] = star if d < 6 else p
    return scores


def log_space_pcd(x, xm, alpha, factor, keep, ddof=1):
    """KDE-PM in log space with no floor at all (scipy's logsumexp): what the default preset computes
    when none of its safeguards acts."""
    from scipy.special import logsumexp

    n = x.shape[0]
    h = factor * 1.06 * np.std(x, axis=0, ddof=ddof) * n ** -0.2
    hm = factor * 1.06 * np.std(xm, axis=0, ddof=ddof) * n ** -0.2
    logp = logsumexp(-0.5 * ((x[:, None] - x[None]) / h) ** 2, axis=1) - np.log(n * h * np.sqrt(2 * np.pi))
    logpm = logsumexp(-0.5 * ((x[:, None] - xm[None]) / hm) ** 2, axis=1) - np.log(n * hm * np.sqrt(2 * np.pi))
    star = np.where(logp >= np.log(keep) + logp.max(axis=0), (1 + alpha) * logp - alpha * logpm, -np.inf)
    out = np.take_along_axis(x, np.argmax(star, axis=0)[None], axis=0)[0]
    out[:, 6] = np.take_along_axis(x, np.argmax(logp, axis=0)[None], axis=0)[0][:, 6]
    return out


def assert_picks_a_best_sample(got, x, scores, rtol=1e-9):
    for t in range(x.shape[1]):
        for d in range(x.shape[2]):
            s = scores[:, t, d]
            best = s.max()
            tied = np.isclose(s, best, rtol=rtol, atol=0) | (s == best)
            assert got[t, d] in x[tied, t, d], (t, d, got[t, d], x[:, t, d], s)


@settings(max_examples=60)
@given(samples, samples, alphas)
def test_reference_preset_matches_the_reference_formula(x, xm, alpha):
    spread = np.linspace(0, 0.5, N)[:, None, None]  # distinct samples: the reference needs std > 0
    x, xm = x + spread, xm + spread[::-1]
    cfg = KDEConfig.reference_octo(alpha=alpha)
    with np.errstate(all="ignore"):
        scores = naive_reference(x, xm, alpha, 2.0, 0.5, ddof=0)
    assert_picks_a_best_sample(decode_samples(x, xm, cfg), x, scores)
    cfg = KDEConfig.reference_pi0(alpha=alpha)
    with np.errstate(all="ignore"):
        scores = naive_reference(x, xm, alpha, 1.0, 0.5, ddof=1)
    assert_picks_a_best_sample(decode_samples(x, xm, cfg), x, scores)


def test_a_rounding_tie_between_symmetric_samples_is_not_a_mismatch():
    """The case CI's hypothesis run found: densities at 0.2 and 0.3 tie exactly in real arithmetic."""
    x = np.full((N, T, D), 2.220446049250313e-16)
    x[0, 0, 0] = 0.0
    spread = np.linspace(0, 0.5, N)[:, None, None]
    x, xm = x + spread, x + spread[::-1]
    with np.errstate(all="ignore"):
        scores = naive_reference(x, xm, 1.0, 2.0, 0.5, ddof=0)
    got = decode_samples(x, xm, KDEConfig.reference_octo(alpha=1.0))
    assert_picks_a_best_sample(got, x, scores)
    with pytest.raises(AssertionError):
        assert_picks_a_best_sample(np.full((T, D), 0.5), x, scores)  # a non-best sample is still caught


@given(samples, samples)
def test_alpha_zero_is_exactly_the_base_action_whatever_the_masked_samples(x, xm):
    for cfg in (KDEConfig(alpha=0.0), KDEConfig.reference_pi0(alpha=0.0)):
        with np.errstate(all="ignore"):
            got = decode_samples(x, xm, cfg)
            np.testing.assert_array_equal(got, base_action(x, cfg))
            np.testing.assert_array_equal(got, decode_samples(x, None, cfg))


@given(samples, st.one_of(samples, st.just(np.zeros((N, T, D))), st.just(np.full((N, T, D), 1e6))), alphas)
def test_safe_default_never_returns_nan_and_picks_original_samples(x, xm, alpha):
    got = decode_samples(x, xm, KDEConfig(alpha=alpha))
    assert np.all(np.isfinite(got))
    assert np.all(np.any(got[None] == x, axis=0)), "every element must be one of the original samples"


def test_zero_variance_and_far_masked_samples_break_the_reference_but_not_the_default():
    x = np.zeros((N, T, D))
    xm = np.full((N, T, D), 50.0)  # p_masked underflows to 0 at every grid point
    with np.errstate(all="ignore"):
        ref = decode_samples(x + np.linspace(0, 1, N)[:, None, None], xm, KDEConfig.reference_octo())
        assert np.all(np.isfinite(ref))  # inf p* still has an argmax ...
        p_zero_var = decode_samples(x, xm, KDEConfig.reference_octo())  # ... but std = 0 gives NaN densities
    assert np.all(p_zero_var == 0)  # argmax over NaN picks index 0, silently
    safe = decode_samples(x, xm, KDEConfig())
    np.testing.assert_array_equal(safe, np.zeros((T, D)))


def test_contrast_prefers_samples_the_masked_policy_finds_unlikely():
    rng = np.random.default_rng(0)
    near = rng.normal(0.0, 0.05, (12, 1, 7))
    far = rng.normal(0.6, 0.05, (12, 1, 7))
    x = np.concatenate([near, far])  # bimodal: 0.0 and 0.6
    xm = rng.normal(0.0, 0.05, (24, 1, 7))  # without the object the policy goes to 0.0
    got = decode_samples(x, xm, KDEConfig(alpha=1.0, keep_threshold=0.1))
    assert np.all(got[0, :6] > 0.4), got  # the object-driven mode wins on the arm dims
    assert abs(got[0, 6]) < 0.2 or got[0, 6] > 0.4  # the gripper follows p, not the contrast


def test_gripper_takes_the_base_density_mode():
    rng = np.random.default_rng(1)
    x, xm = rng.normal(size=(24, 3, 7)), rng.normal(size=(24, 3, 7))
    cfg = KDEConfig(alpha=2.0)
    np.testing.assert_array_equal(decode_samples(x, xm, cfg)[:, 6], base_action(x, cfg)[:, 6])


def test_bandwidth_is_silverman_times_factor():
    x = np.arange(24, dtype=float).reshape(24, 1, 1)
    assert bandwidth(x, 2.0)[0, 0] == pytest.approx(2.0 * 1.06 * np.std(x, ddof=1) * 24 ** -0.2)


@pytest.mark.parametrize("shape", [(1, 2, 7), (24, 7)])
def test_bad_sample_shapes_are_rejected(shape):
    with pytest.raises(ValueError, match="samples"):
        decode_samples(np.zeros(shape), np.zeros(shape), KDEConfig())


def test_non_finite_policy_samples_are_an_error():
    x = np.zeros((4, 1, 7))
    x[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        decode_samples(x, np.zeros((4, 1, 7)), KDEConfig())



class _TwoClusterPolicy:
    """A stand-in for the sample contract: on the original image dim 0 of the action has two modes
    (7 samples near -0.3, 5 near +0.3); on the masked image only the -0.3 mode. The other dims get
    the same samples on both images (the image does not move them)."""

    def sample_actions(self, obs_batch, instruction, n, seed):
        x = np.random.default_rng(seed).normal(0.0, 0.05, (n, 4, 7))
        out = []
        for o in obs_batch:
            y = x.copy()
            y[:, :, 0] += np.where(np.arange(n) < 7, -0.3, 0.3)[:, None] if o.name == "original" else -0.3
            out.append(y)
        return np.stack(out)


def test_sample_agent_counts_the_dims_pcd_moved():
    from types import SimpleNamespace

    from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding

    agent, dec = PCDSampleAgent(_TwoClusterPolicy()), SampleDecoding(kde=KDEConfig(alpha=1.0), num_samples=12)
    orig, masked = SimpleNamespace(step=0, name="original"), SimpleNamespace(step=0, name="masked")
    base, info = agent.act(orig, None, "", dec)
    assert base[0] < 0 and info["changed_dims"] == 0  # the base: the denser mode
    pcd, info = agent.act(orig, masked, "", dec)
    assert pcd[0] > 0 and info["changed_dims"] == 1  # the contrast moves dim 0 only, to the mode p_masked lacks
    np.testing.assert_array_equal(pcd[1:], base[1:])
    assert agent.act(orig, orig, "", dec)[1]["changed_dims"] == 0  # masked image = original: p* = p


def test_the_octo_and_pi0_presets_use_their_own_std():
    """On random N = 24, T = 4 inputs ddof changes the pick often: each preset must match its own path
    (Octo: jnp.std, ddof 0; π0: torch.std, ddof 1) and not the other one."""
    rng = np.random.default_rng(3)
    differ = {"octo": 0, "pi0": 0}
    for _ in range(20):
        x, xm = rng.normal(size=(24, 4, 7)), rng.normal(0.3, 1.0, size=(24, 4, 7))
        for name, cfg, factor, ddof in (("octo", KDEConfig.reference_octo(), 2.0, 0),
                                        ("pi0", KDEConfig.reference_pi0(), 1.0, 1)):
            got = decode_samples(x, xm, cfg)
            assert_picks_a_best_sample(got, x, naive_reference(x, xm, cfg.alpha, factor, 0.5, ddof=ddof))
            other = decode_samples(x, xm, replace(cfg, std_ddof=1 - ddof))
            differ[name] += not np.array_equal(got, other)
    assert differ["octo"] >= 10 and differ["pi0"] >= 10, differ


def test_bfloat16_rounding_matches_torch():
    torch = pytest.importorskip("torch")
    from workers.pcd.kde import round_bfloat16

    rng = np.random.default_rng(0)
    x = np.concatenate([rng.normal(size=5000), [0.0, -0.0, 1.0, 1 + 2**-8, 1 + 3 * 2**-8, 3.4e38, 1e-40]])
    want = torch.from_numpy(x.astype(np.float32)).to(torch.bfloat16).to(torch.float64).numpy()
    np.testing.assert_array_equal(round_bfloat16(x), want)


def test_sample_dtype_rounds_the_samples_before_the_kde():
    rng = np.random.default_rng(4)
    x, xm = rng.normal(size=(24, 1, 7)), rng.normal(size=(24, 1, 7))
    from workers.pcd.kde import round_bfloat16

    cfg = KDEConfig.reference_pi0(sample_dtype="bfloat16")
    got = decode_samples(x, xm, cfg)
    np.testing.assert_array_equal(got, decode_samples(round_bfloat16(x), round_bfloat16(xm), KDEConfig.reference_pi0()))
    assert np.all(np.isin(got, round_bfloat16(x)))


@pytest.mark.parametrize("masked_std", [0.05, 0.01])
def test_the_epsilon_floor_is_counted_when_it_switches_pcd_off(masked_std):
    """Tight or far masked samples: the floor on p_masked flattens the contrast to the base pick."""
    from workers.pcd.kde import decide

    rng = np.random.default_rng(5)
    counted, moved_ref = 0, 0
    for _ in range(20):
        x, xm = rng.normal(0.5, 0.2, (24, 1, 7)), rng.normal(0.0, masked_std, (24, 1, 7))
        d = decide(x, xm, KDEConfig(alpha=1.0))
        assert d.fallback == (not np.array_equal(d.action, log_space_pcd(x, xm, 1.0, 2.0, 0.5)))
        counted += d.fallback
        moved_ref += not np.array_equal(decode_samples(x, xm, KDEConfig.reference_octo()), d.base)
    assert counted >= 5 and moved_ref >= 5, (counted, moved_ref)


def test_no_fallback_on_ordinary_inputs_and_a_broken_masked_pass_is_counted():
    from workers.pcd.kde import decide

    rng = np.random.default_rng(6)
    x, xm = rng.normal(size=(24, 1, 7)), rng.normal(size=(24, 1, 7))
    assert not decide(x, xm, KDEConfig()).fallback
    xm[0, 0, 0] = np.nan
    d = decide(x, xm, KDEConfig())
    assert d.fallback and np.array_equal(d.action, d.base)


def test_decoding_the_executed_step_alone_gives_the_chunks_first_action():
    from workers.pcd.kde import decide

    rng = np.random.default_rng(7)
    for _ in range(20):
        x, xm = rng.normal(size=(24, 4, 7)), rng.normal(0.2, 0.8, size=(24, 4, 7))
        for cfg in (KDEConfig(), KDEConfig.reference_octo(), KDEConfig.reference_pi0()):
            full, first = decide(x, xm, cfg), decide(x[:, :1], xm[:, :1], cfg)
            np.testing.assert_array_equal(full.action[:1], first.action)
            np.testing.assert_array_equal(full.base[:1], first.base)


def test_contrast_dims_select_which_dims_are_contrasted():
    rng = np.random.default_rng(8)
    x, xm = rng.normal(size=(24, 1, 7)), rng.normal(0.5, 0.5, size=(24, 1, 7))
    full = decode_samples(x, xm, KDEConfig(alpha=2.0))
    xy = decode_samples(x, xm, KDEConfig(alpha=2.0, contrast_dims=(0, 1)))
    base = base_action(x, KDEConfig())
    np.testing.assert_array_equal(xy[:, :2], full[:, :2])
    np.testing.assert_array_equal(xy[:, 2:], base[:, 2:])


@pytest.mark.parametrize("masked_std", [0.05, 0.01])
def test_the_exact_preset_is_the_formula_with_no_epsilon_floor(masked_std):
    """#43: where the default preset's floor on p_masked decides the pick (``reason`` eps_floor), ``exact``
    returns the floor-free log-space formula itself, and counts nothing."""
    from workers.pcd.kde import decide

    rng = np.random.default_rng(5)
    floored = 0
    for _ in range(20):
        x, xm = rng.normal(0.5, 0.2, (24, 1, 7)), rng.normal(0.0, masked_std, (24, 1, 7))
        default, exact = decide(x, xm, KDEConfig(alpha=1.0)), decide(x, xm, KDEConfig.exact(alpha=1.0))
        np.testing.assert_array_equal(exact.action, log_space_pcd(x, xm, 1.0, 2.0, 0.5))
        assert not exact.fallback and exact.reason is None
        assert default.reason == ("eps_floor" if default.fallback else None)
        floored += default.fallback
        np.testing.assert_array_equal(exact.base, default.base)
    assert floored >= 5


def test_each_safeguard_is_named_when_it_decides():
    from workers.pcd.kde import FALLBACK_REASONS, decide

    rng = np.random.default_rng(6)
    x, xm = rng.normal(size=(24, 1, 7)), rng.normal(size=(24, 1, 7))
    xm[0, 0, 0] = np.nan
    assert decide(x, xm, KDEConfig.exact()).reason == "masked_nonfinite"
    flat = x.copy()
    flat[:, 0, 0] = 0.25  # zero variance in dim 0: the bandwidth floor decides, in both presets
    far = rng.normal(3.0, 1.0, (24, 1, 7))
    reasons = {decide(flat, far, cfg).reason for cfg in (KDEConfig(), KDEConfig.exact())}
    assert reasons <= set(FALLBACK_REASONS) | {None}


def test_the_agents_report_the_same_steps_base_action_and_the_safeguard():
    """The rollout measures |PCD - base| from ``info["base_action"]``: the base pick of the very samples PCD
    contrasted (alpha 0 on the same call gives it), and ``fallback_reason`` names the safeguard."""
    from types import SimpleNamespace

    from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding

    agent = PCDSampleAgent(_TwoClusterPolicy())
    orig, masked = SimpleNamespace(step=0, name="original"), SimpleNamespace(step=0, name="masked")
    base, _ = agent.act(orig, None, "", SampleDecoding(kde=KDEConfig(alpha=0.0), num_samples=12))
    for kde, reasons in ((KDEConfig(alpha=1.0), {None, "eps_floor"}), (KDEConfig.exact(alpha=1.0), {None})):
        pcd, info = agent.act(orig, masked, "", SampleDecoding(kde=kde, num_samples=12))
        np.testing.assert_array_equal(info["base_action"], base)
        assert not np.array_equal(pcd, base) and info["fallback_reason"] in reasons
        assert info["pcd_fallback"] == (info["fallback_reason"] is not None)


def test_the_exact_preset_is_built_for_every_family():
    from workers.pcd.build import build_decoder
    from workers.pcd.config import TokenContrastConfig

    assert build_decoder("diffusion", 0.2, "exact").kde == KDEConfig.exact(alpha=0.2)
    assert build_decoder("flow", 0.2, "exact").kde == KDEConfig.exact(alpha=0.2)
    # tokens: the authors' decode, which has no floor
    assert build_decoder("ar", 0.2, "exact") == TokenContrastConfig.reference(alpha=0.2)


def test_chunk_execution_returns_the_decided_chunk_and_plans_the_rest_open_loop():
    """chunk_execution = 3: the first action now and the next two planned, exactly the first three steps of the
    whole chunk's decode (every element is decoded on its own), each with its base pick; a chunk longer
    than the policy's is refused, naming both."""
    from types import SimpleNamespace

    from workers.pcd.kde import decide
    from workers.pcd.sample_agent import PCDSampleAgent, SampleDecoding

    policy = _TwoClusterPolicy()
    agent, dec = PCDSampleAgent(policy), SampleDecoding(kde=KDEConfig(alpha=1.0), num_samples=12, chunk_execution=3)
    orig, masked = SimpleNamespace(step=0, name="original"), SimpleNamespace(step=0, name="masked")
    first, info = agent.act(orig, masked, "", dec)
    x = policy.sample_actions([orig, masked], "", 12, 0)
    whole = decide(x[0], x[1], dec.kde)  # all 4 steps of the chunk
    planned = info["planned"]
    assert len(planned) == 2 and info["policy_ms"] > 0 and all(i["policy_ms"] == 0 for _, i in planned)
    got = np.stack([first, *(a for a, _ in planned)])
    np.testing.assert_array_equal(got, np.clip(whole.action[:3], -1, 1).astype(np.float32))
    np.testing.assert_array_equal(np.stack([info["base_action"], *(i["base_action"] for _, i in planned)]),
                                  np.clip(whole.base[:3], -1, 1).astype(np.float32))
    assert info["changed_dims"] == 1
    assert "planned" not in agent.act(orig, masked, "", replace(dec, chunk_execution=1))[1]
    with pytest.raises(ValueError, match="chunk_execution 5 exceeds the policy's chunk of 4"):
        agent.act(orig, masked, "", replace(dec, chunk_execution=5))
