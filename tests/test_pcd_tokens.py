"""Token contrast: the reference semantics, the safe defaults, and invariants (hypothesis)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from workers.pcd import TokenContrastConfig, decode_autoregressive, decode_tokens
from workers.pcd.tokens import log_softmax

D, BINS = 7, 16
logit_arrays = arrays(np.float64, (D, BINS), elements=st.floats(-30, 30))
alphas = st.floats(0.0, 5.0)


def naive_reference(logits, logits_m, alpha):
    """The authors' OpenVLA contrast, written as plainly as possible."""
    out = []
    for d in range(logits.shape[0]):
        s = (1 + alpha) * logits[d] - alpha * logits_m[d] if d < 6 else logits[d]
        out.append(int(np.argmax(s)))
    return np.array(out)


@given(logit_arrays, logit_arrays, alphas)
def test_reference_preset_matches_the_reference_formula(logits, logits_m, alpha):
    got = decode_tokens(logits, logits_m, TokenContrastConfig.reference(alpha=alpha))
    np.testing.assert_array_equal(got, naive_reference(logits, logits_m, alpha))


@given(logit_arrays, logit_arrays, alphas)
def test_safe_default_picks_the_same_tokens_as_the_reference_on_finite_logits(logits, logits_m, alpha):
    # log-softmax shifts each distribution by a constant, which never changes an argmax
    safe = decode_tokens(logits, logits_m, TokenContrastConfig(alpha=alpha))
    ref = decode_tokens(logits, logits_m, TokenContrastConfig.reference(alpha=alpha))
    ls, lsm = log_softmax(logits), log_softmax(logits_m)
    scores = (1 + alpha) * ls - alpha * lsm
    for d in range(6):  # near-ties go to the base's favourite in the safe path; skip those dims
        top = np.sort(scores[d])[-2:]
        if top[1] - top[0] > 1e-6 * (1 + abs(top[1])):
            assert safe[d] == ref[d]


@given(logit_arrays, st.one_of(logit_arrays, st.just(np.full((D, BINS), np.nan))))
def test_alpha_zero_is_exactly_the_base_greedy_action(logits, logits_m):
    base = logits.argmax(-1)
    for cfg in (TokenContrastConfig(alpha=0.0), TokenContrastConfig.reference(alpha=0.0)):
        np.testing.assert_array_equal(decode_tokens(logits, logits_m, cfg), base)


@given(logit_arrays, alphas)
def test_identical_distributions_leave_the_base_action(logits, alpha):
    np.testing.assert_array_equal(decode_tokens(logits, logits, TokenContrastConfig(alpha=alpha)),
                                  logits.argmax(-1))


@given(logit_arrays, logit_arrays, alphas)
def test_gripper_is_never_contrasted(logits, logits_m, alpha):
    got = decode_tokens(logits, logits_m, TokenContrastConfig(alpha=alpha))
    assert got[6] == logits[6].argmax()


@given(logit_arrays, alphas)
def test_nan_or_inf_in_the_masked_pass_falls_back_to_base(logits, alpha):
    bad = np.full((D, BINS), np.nan)
    bad[0, 0] = np.inf
    np.testing.assert_array_equal(decode_tokens(logits, bad, TokenContrastConfig(alpha=alpha)), logits.argmax(-1))


def test_contrast_moves_away_from_what_the_masked_image_predicts():
    logits = np.log(np.array([[0.5, 0.4, 0.1]] * 7))
    masked = np.log(np.array([[0.8, 0.1, 0.1]] * 7))  # bin 0 is what the policy says without the object
    got = decode_tokens(logits, masked, TokenContrastConfig(alpha=1.0))
    assert list(got[:6]) == [1] * 6 and got[6] == 0


def test_plausibility_cutoff_keeps_implausible_tokens_out():
    logits = np.log(np.array([[0.90, 0.09, 0.01]] * 7))
    masked = np.log(np.array([[0.98, 0.019, 0.001]] * 7))
    no_cut = decode_tokens(logits, masked, TokenContrastConfig(alpha=5.0))
    cut = decode_tokens(logits, masked, TokenContrastConfig(alpha=5.0, plausibility=0.2))
    assert no_cut[0] == 2 and cut[0] == 0


def test_non_finite_base_logits_are_an_error_not_a_silent_action():
    logits = np.zeros((D, BINS))
    logits[2, 3] = np.nan
    with pytest.raises(ValueError, match="dim 2"):
        decode_tokens(logits, np.zeros((D, BINS)), TokenContrastConfig(alpha=1.0))


@pytest.mark.parametrize("bad", [dict(alpha=-0.1), dict(alpha=float("nan")), dict(plausibility=1.0),
                                 dict(prefix="mine"), dict(alpha=float("inf"))])
def test_bad_configs_are_rejected_with_the_field_named(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        TokenContrastConfig(**bad)


class ToyAR:
    """An autoregressive scorer whose dim-d logits depend on the previous token (known answer)."""

    def __init__(self, table_orig, table_masked):
        self.tables = (table_orig, table_masked)

    def __call__(self, prefixes):
        rows = []
        for row, prefix in enumerate(prefixes):
            prev = prefix[-1] if len(prefix) else 0
            rows.append(self.tables[row][len(prefix), prev])
        return np.array(rows)


@settings(max_examples=50)
@given(arrays(np.float64, (D, BINS, BINS), elements=st.floats(-10, 10)),
       arrays(np.float64, (D, BINS, BINS), elements=st.floats(-10, 10)), alphas)
def test_autoregressive_decode_conditions_as_configured(t_orig, t_masked, alpha):
    toy = ToyAR(t_orig, t_masked)
    for prefix in ("independent", "chosen", "mixed"):
        cfg = TokenContrastConfig(alpha=alpha, prefix=prefix, safe=False)
        chosen, _ = decode_autoregressive(toy, D, cfg, with_masked=True)
        prev_c, prev_o, prev_m = 0, 0, 0
        for d in range(D):
            lo = t_orig[d, prev_o if prefix == "independent" else prev_c]
            lm = t_masked[d, prev_c if prefix == "chosen" else prev_m]
            s = (1 + alpha) * lo - alpha * lm if d < 6 else lo
            assert chosen[d] == int(np.argmax(s))
            prev_o, prev_m, prev_c = int(np.argmax(lo)), int(np.argmax(lm)), chosen[d]


def authors_token_pcd(t_orig, t_masked, alpha):
    """The authors' OpenVLA PCD as REFERENCE.md states it, re-derived plainly: two independent greedy
    decodes (each fed its own argmax tokens), then per dim (1+a)*s - a*s_masked on dims 0-5, the gripper
    row from the original decode, and the per-dim argmax of the combined rows."""
    rows_o, rows_m, prev_o, prev_m = [], [], 0, 0
    for d in range(D):  # decode 1: the original image, greedy
        rows_o.append(t_orig[d, prev_o])
        prev_o = int(np.argmax(rows_o[-1]))
    for d in range(D):  # decode 2: the masked image, greedy, on its own tokens
        rows_m.append(t_masked[d, prev_m])
        prev_m = int(np.argmax(rows_m[-1]))
    combined = [(1 + alpha) * rows_o[d] - alpha * rows_m[d] if d < 6 else rows_o[d] for d in range(D)]
    return np.array([int(np.argmax(r)) for r in combined])


@settings(max_examples=80)
@given(arrays(np.float64, (D, BINS, BINS), elements=st.floats(-10, 10)),
       arrays(np.float64, (D, BINS, BINS), elements=st.floats(-10, 10)), st.floats(0.2, 3.0))
def test_reference_preset_is_two_independent_decodes(t_orig, t_masked, alpha):
    chosen, _ = decode_autoregressive(ToyAR(t_orig, t_masked), D, TokenContrastConfig.reference(alpha), True)
    np.testing.assert_array_equal(chosen, authors_token_pcd(t_orig, t_masked, alpha))


def test_the_reference_and_the_conditioned_variants_differ_on_a_prefix_dependent_policy():
    """On a policy whose logits depend on the previous token, feeding PCD's tokens back changes the action:
    the test above would not catch a reference preset that conditioned on the chosen tokens otherwise."""
    rng = np.random.default_rng(0)
    differs = {"chosen": 0, "mixed": 0}
    for _ in range(50):
        t_orig, t_masked = rng.normal(0, 3, (D, BINS, BINS)), rng.normal(0, 3, (D, BINS, BINS))
        want = authors_token_pcd(t_orig, t_masked, 1.0)
        ref, _ = decode_autoregressive(ToyAR(t_orig, t_masked), D, TokenContrastConfig.reference(1.0), True)
        np.testing.assert_array_equal(ref, want)
        for prefix in differs:
            cfg = TokenContrastConfig(alpha=1.0, prefix=prefix, safe=False)
            got, _ = decode_autoregressive(ToyAR(t_orig, t_masked), D, cfg, True)
            differs[prefix] += not np.array_equal(got, want)
    assert differs["chosen"] > 25 and differs["mixed"] > 25, differs


def test_minus_inf_logits_are_impossible_tokens_not_an_error():
    logits = np.full((D, BINS), -np.inf)
    logits[:, 2:5] = np.log([0.2, 0.5, 0.3])  # a policy that masks tokens outside its action bins
    masked = logits.copy()
    masked[:, 3] = np.log(0.9)
    got = decode_tokens(logits, masked, TokenContrastConfig(alpha=1.0))
    assert all(2 <= t <= 4 for t in got) and got[6] == 3
    masked[:, 4] = -np.inf  # ruled out by the masked pass only: infinitely favoured by the contrast
    assert decode_tokens(logits, masked, TokenContrastConfig(alpha=1.0))[0] == 4


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_nan_and_plus_inf_in_the_original_pass_are_errors(bad):
    logits = np.zeros((D, BINS))
    logits[1, 0] = bad
    with pytest.raises(ValueError, match="dim 1"):
        decode_tokens(logits, np.zeros((D, BINS)), TokenContrastConfig(alpha=1.0))


def test_safeguards_that_decide_are_counted():
    from workers.pcd.tokens import choose_token

    cfg = TokenContrastConfig(alpha=1.0)
    logits = np.array([0.0, 1.0, 0.5])
    assert choose_token(logits, np.array([0.0, 1.2, 0.0]), 0, cfg) == (2, False)  # plain contrast: not counted
    assert choose_token(logits, np.array([np.nan, 0, 0]), 0, cfg) == (1, True)  # non-finite masked pass
    from workers.pcd.tokens import contrast_scores

    # p = [.2 .3 .5], p_m = [.2 .09 .25] / 0.54: bins 1 and 2 tie in real arithmetic; the base prefers bin 2
    orig, masked = np.log([0.2, 0.3, 0.5]), np.log(np.array([0.2, 0.09, 0.25]) / 0.54)
    token, counted = choose_token(orig, masked, 0, cfg)
    plain = int(np.argmax(contrast_scores(orig, masked, 0, cfg)[0]))
    assert token == 2 and counted == (plain != 2)
    assert choose_token(logits, np.array([np.nan, 0, 0]), 6, cfg) == (1, False)  # the gripper is never contrasted


def test_the_safeguard_that_decided_a_token_is_named():
    from workers.pcd.tokens import choose_token_why

    cfg = TokenContrastConfig(alpha=1.0)
    logits = np.array([0.0, 1.0, 0.5])
    assert choose_token_why(logits, np.array([0.0, 1.2, 0.0]), 0, cfg) == (2, None)
    assert choose_token_why(logits, np.array([np.nan, 0, 0]), 0, cfg) == (1, "masked_nonfinite")
    # the reference decode (and so the exact preset) has no safeguard to name
    assert choose_token_why(logits, np.array([np.nan, 0, 0]), 0, TokenContrastConfig.reference(1.0))[1] is None


@given(arrays(np.float64, (D, BINS, BINS), elements=st.floats(-10, 10)))
def test_autoregressive_alpha_zero_equals_a_plain_greedy_decode(t_orig):
    toy = ToyAR(t_orig, t_orig)
    chosen, base = decode_autoregressive(toy, D, TokenContrastConfig(alpha=0.0), with_masked=True)
    plain, _ = decode_autoregressive(toy, D, TokenContrastConfig(alpha=0.0), with_masked=False)
    np.testing.assert_array_equal(chosen, plain)
    np.testing.assert_array_equal(chosen, base)
