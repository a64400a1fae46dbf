"""The object-reliance diagnostic: the fit recovers known weights and flags an object-blind policy;
a sample policy that sees the object (toy, no simulator) gets the verdict and PCD's amplification
right; `pcd reliance` on the real simulator writes results the report and the dashboard show."""

import json

import numpy as np
import pytest

from tests.fixture_store import EVIL_POLICY, reliance_checks
from workers.diagnostics.reliance import FLAG, ProbeFrame, diagnose, fit_reliance
from workers.simulators.base import Observation


def test_fit_recovers_known_weights_and_its_interval_covers_them():
    covered = 0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        obj, cue = rng.uniform(-1, 1, (80, 2)), rng.uniform(-1, 1, (80, 2))
        actions = 0.7 * obj + 0.25 * cue + np.array([0.1, -0.2]) + 0.05 * rng.normal(size=(80, 2))
        fit = fit_reliance(actions, obj, cue, n_boot=300, seed=seed)
        assert abs(fit["object"]["w"] - 0.7) < 0.05 and abs(fit["cue"]["w"] - 0.25) < 0.05 and fit["r2"] > 0.9
        covered += fit["object"]["lo"] < 0.7 < fit["object"]["hi"]
    assert covered >= 34, f"the 95% interval covered the true weight in only {covered} of 40 data sets"


def test_a_policy_that_ignores_the_object_is_flagged_and_one_that_uses_it_is_not():
    both, cue_only = reliance_checks()
    assert both["flag"] is None and both["uses_object"] and both["uses_cue"]
    assert cue_only["flag"] == FLAG and not cue_only["uses_object"] and cue_only["uses_cue"]
    assert both["fits"]["pcd_1"]["object"]["w"] > both["fits"]["original"]["object"]["w"]


def test_constant_actions_have_no_object_weight_and_few_seeds_are_refused():
    rng = np.random.default_rng(0)
    obj = rng.uniform(-1, 1, (20, 2))
    fit = fit_reliance(np.full((20, 2), 0.3), obj, None, n_boot=100)
    assert fit["cue"] is None and fit["object"]["lo"] <= 0 <= fit["object"]["hi"]
    with pytest.raises(ValueError, match="at least 3 seeds"):
        fit_reliance(np.zeros((2, 2)), obj[:2], None)


class ToySamplePolicy:
    """Samples around the object direction written into the image (red = x, green = y, 128 = 0);
    a masked image (grey) gives samples around 0. Same contract as the shipped sample policies."""

    def sample_actions(self, obs_batch, instruction, n, seed):
        rng = np.random.default_rng(seed)
        noise = 0.05 * rng.normal(size=(n, 1, 7))
        out = []
        for obs in obs_batch:
            centre = np.zeros(7)
            centre[:2] = (obs.images["base_camera"][0, 0, :2].astype(float) - 128) / 100
            out.append(centre + noise)
        return np.stack(out)


def _frame(seed, obj):
    img = np.full((8, 8, 3), 128, np.uint8)
    img[..., :2] = np.round(128 + 100 * obj).astype(np.uint8)
    obs = Observation(images={"base_camera": img}, proprio=np.zeros(5, np.float32), step=0)
    masked = obs.with_images({"base_camera": np.full((8, 8, 3), 128, np.uint8)})
    return ProbeFrame(seed, "reach", obs, masked, obj, None, True)


def test_diagnose_a_toy_sample_policy_end_to_end():
    rng = np.random.default_rng(0)
    probes = [_frame(s, rng.uniform(-0.6, 0.6, 2)) for s in range(12)]
    r = diagnose(ToySamplePolicy(), probes, alphas=(1.0,), n_boot=200)
    assert r["flag"] is None and r["uses_cue"] is None
    assert abs(r["fits"]["original"]["object"]["w"] - 1.0) < 0.1  # the toy follows the object fully
    assert abs(r["fits"]["masked"]["object"]["w"]) < 0.1  # and sees nothing without it
    assert r["divergence_w1"]["mean"] > 0.1


def test_the_gripper_control_removes_the_weight_a_proprio_only_policy_gets_on_both_directions():
    """Both directions are written from the gripper's position; a policy that acts on its gripper's
    position alone gets weight on both in the plain fit (the confound), none with ``nuisance`` (the
    gripper xy, `--control tcp`), and one that follows the object keeps weight 1 either way."""
    rng = np.random.default_rng(0)
    n = 200
    tcp = rng.uniform(-0.1, 0.1, (n, 2))
    obj = 5 * (rng.uniform(-0.1, 0.1, (n, 2)) - tcp)
    cue = 5 * (rng.uniform(-0.1, 0.1, (n, 2)) - tcp)
    proprio_only = -5 * tcp + 0.01 * rng.normal(size=(n, 2))
    plain = fit_reliance(proprio_only, obj, cue, n_boot=300)
    assert plain["object"]["lo"] > 0.2 and plain["cue"]["lo"] > 0.2
    held = fit_reliance(proprio_only, obj, cue, n_boot=300, nuisance=tcp)
    for k in ("object", "cue"):
        assert held[k]["lo"] < 0 < held[k]["hi"] and abs(held[k]["w"]) < 0.05, held[k]
    follows = fit_reliance(obj + 0.01 * rng.normal(size=(n, 2)), obj, cue, n_boot=300, nuisance=tcp)
    assert abs(follows["object"]["w"] - 1) < 0.02 and abs(follows["cue"]["w"]) < 0.02


def test_a_pooled_fit_takes_an_intercept_per_frame_and_resamples_whole_seeds():
    """Frames pooled (`--carry-step 27-30`): each frame has its own offset, which one shared intercept
    would read as object weight (the offset tracks the object direction's mean per frame); the pooled
    fit recovers the weight, and its bootstrap, over seeds rather than frames, is not narrower than a
    fit that (wrongly) counts the four frames of a seed as independent."""
    rng = np.random.default_rng(0)
    seeds, steps = 60, (27, 28, 29, 30)
    scene = rng.uniform(-1, 1, (seeds, 2))  # per-seed component shared by its frames
    obj = np.concatenate([0.3 * scene + 0.2 * k + 0.1 * rng.normal(size=(seeds, 2)) for k in range(4)])
    cue = rng.uniform(-1, 1, (4 * seeds, 2))
    offset = np.repeat(np.array([0.0, 0.3, 0.6, 0.9]), seeds)[:, None]
    per_seed = np.tile(0.1 * rng.normal(size=(seeds, 2)), (4, 1))  # a seed's error, shared by its frames
    actions = 0.5 * obj + 0.2 * cue + offset + per_seed + 0.02 * rng.normal(size=(4 * seeds, 2))
    groups, clusters = np.repeat(steps, seeds), np.tile(np.arange(seeds), 4)
    shared = fit_reliance(actions, obj, cue, n_boot=300)
    pooled = fit_reliance(actions, obj, cue, n_boot=300, groups=groups, clusters=clusters)
    naive = fit_reliance(actions, obj, cue, n_boot=300, groups=groups)
    assert abs(shared["object"]["w"] - 0.5) > 0.3  # the frames' offsets leak into the weight
    assert abs(pooled["object"]["w"] - 0.5) < 0.05 and abs(pooled["cue"]["w"] - 0.2) < 0.05
    assert pooled["n"] == seeds and naive["n"] == 4 * seeds
    width = {k: f["object"]["hi"] - f["object"]["lo"] for k, f in (("pooled", pooled), ("naive", naive))}
    assert width["pooled"] > 1.2 * width["naive"], width
    one = fit_reliance(actions[:seeds], obj[:seeds], cue[:seeds], n_boot=300, seed=3)
    assert one == fit_reliance(actions[:seeds], obj[:seeds], cue[:seeds], n_boot=300, seed=3,
                               groups=groups[:seeds], clusters=clusters[:seeds])  # one frame: as before


def test_the_carry_frame_is_checked_and_only_a_non_default_frame_enters_the_key():
    """`--carry-step`: frames outside the expert's carry are refused by name; the default frame keeps
    the keys of results stored before the frame was a choice; pick_cube (reach at step 0) never varies."""
    from orchestrator.reliance import result_key
    from orchestrator.report.reliance_tables import probe_label
    from workers.diagnostics.reliance import carry_label, check_carry_step, check_control, parse_carry_step

    for bad in (26, 37, (30, 40)):
        with pytest.raises(ValueError, match="carry phase, 27-36; got"):
            check_carry_step(bad)
    assert parse_carry_step("30") == (30,) and parse_carry_step("27-30") == (27, 28, 29, 30)
    for bad, why in (("27-", "a frame"), ("a", "a frame"), ("30-27", "is empty"), ("26-30", "got 26")):
        with pytest.raises(ValueError, match=why):
            parse_carry_step(bad)
    assert carry_label((30, 27, 28, 29)) == "27-30" and carry_label(30) == "30" and carry_label((27, 30)) == "27,30"
    with pytest.raises(ValueError, match="control must be one of none, tcp, got 'gripper'"):
        check_control("gripper")
    old = "object_reliance|move_near|cue_broken|p|abc|0+100|0.5,1"
    assert result_key("move_near", "cue_broken", "p", "abc", 100, 0, (0.5, 1.0)) == old
    assert result_key("move_near", "cue_broken", "p", "abc", 100, 0, (0.5, 1.0), 30) == old + "|carry30"
    assert result_key("pick_cube", "train", "p", "abc", 100, 0, (1.0,), 30).endswith("|1")
    assert probe_label({"task": "move_near"}) == "carry@27" and probe_label({"task": "pick_cube"}) == "reach@0"
    assert probe_label({"task": "move_near", "probe": "carry@30"}) == "carry@30"
    assert probe_label({"task": "move_near", "probe": "carry@30", "control": "tcp"}) == "carry@30 +tcp"
    assert result_key("move_near", "s", "p", "abc", 100, 0, (1.0,), 30, "tcp").endswith("|1|carry30|tcp")
    assert result_key("move_near", "s", "p", "abc", 100, 0, (1.0,), (27,)) == result_key(
        "move_near", "s", "p", "abc", 100, 0, (1.0,))
    assert result_key("move_near", "s", "p", "abc", 100, 0, (1.0,), range(27, 31), "tcp").endswith("|carry27-30|tcp")


@pytest.mark.sim
def test_pcd_reliance_writes_results_the_report_and_dashboard_show(tmp_path):
    from dashboards.app import Dashboard
    from orchestrator.cli import main
    from orchestrator.report import write_report
    from workers.runtime import PROJECT_ROOT as root

    cfg = tmp_path / "rel.yaml"
    store = tmp_path / "rel.sqlite"
    cfg.write_text(json.dumps({"name": "rel", "store": str(store), "tasks": ["pick_cube", "move_near"],
                               "policies": {"diffusion_multitask": str(root / "checkpoints/diffusion_multitask")},
                               "episodes": 1}))
    assert main(["reliance", str(cfg), "--seeds", "4", "--alphas", "1.0"]) == 0
    assert main(["reliance", str(cfg), "--seeds", "4", "--alphas", "1.0"]) == 0  # resumes: nothing to redo
    checks = Dashboard(store).reliance()
    assert {r[0] for r in checks["rows"]} == {"pick_cube", "move_near"}
    assert {r[5] for r in checks["rows"]} == {"original", "masked", "pcd_1"}
    by_task = {r[0]: r for r in checks["rows"] if r[5] == "original"}
    assert by_task["pick_cube"][1] == "train" and by_task["pick_cube"][7] == "-"  # no cue on pick_cube
    assert by_task["move_near"][1] == "cue_broken" and by_task["move_near"][7] != "-"
    assert (by_task["pick_cube"][4], by_task["move_near"][4]) == ("reach@0", "carry@27")
    assert main(["reliance", str(cfg), "--seeds", "4", "--alphas", "1.0", "--carry-step", "29-30"]) == 0
    pooled = [r for r in Dashboard(store).reliance()["rows"] if r[4] == "carry@29-30" and r[5] == "original"]
    assert len(pooled) == 1 and pooled[0][3] == "4"  # two frames per seed, four seeds
    with pytest.raises(SystemExit):
        main(["reliance", str(cfg), "--carry-step", "20-30"])
    written = write_report(store, tmp_path / "report")
    text = (tmp_path / "report" / "object_reliance.md").read_text()
    assert "Object reliance" in text and "move_near" in text
    assert any(p.name == "object_reliance.png" for p in written)


def test_report_tables_the_fixture_checks_and_keeps_html_as_text(tmp_path):
    from orchestrator.report.reliance_tables import RETIRED, markdown, setting_rows, table_rows

    checks = reliance_checks()
    rows = table_rows(checks)
    assert len(rows) == 6 and rows[3][10] == FLAG and rows[3][2] == EVIL_POLICY
    assert rows[0][10] == "uses object and cue" and rows[0][4] == "carry@27"
    assert "| move_near" in markdown(checks)
    assert setting_rows(checks) == [["carry@27", "diffusion", "2", "1", "move_near/cue_broken/follows_both",
                                     "the check's"]]
    later = [{**checks[0], "probe": "carry@30", "control": "tcp", "uses_cue": False}, checks[1]]
    assert setting_rows(later) == [["carry@27", "diffusion", "1", "0", "none", "the check's"],
                                   ["carry@30 +tcp", "diffusion", "1", "1", "none", RETIRED]]
