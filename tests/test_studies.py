"""Every study config (configs/studies/, and the pre-registered test's primary config) validates at both
scales, and all of them run at smoke scale
into one store (real ManiSkill episodes with the shipped multi-task policies, local Ray), after which
`pcd report` writes every study's table and plots and the dashboard's summary lists them all."""

import io
import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.config import load_config
from orchestrator.studies import STUDIES
from tests.conftest import ROOT

BRIDGE = ROOT / "configs" / "studies" / "bridge.yaml"  # needs the Bridge assets: tests/test_bridge.py runs it
# as does the Bridge shift study's
BRIDGE_KINDS = {"bridge", "bridge_shift"}
CONFIGS = [*sorted(p for p in (ROOT / "configs" / "studies").glob("*.yaml") if p != BRIDGE),
           ROOT / "configs" / "preregistered" / "test_primary.yaml"]


def test_every_study_kind_has_a_config_that_validates_at_both_scales():
    kinds = set()
    for path in CONFIGS:
        full, smoke = load_config(path), load_config(path, scale="smoke")
        kinds.add(full.study)
        assert smoke.episodes < full.episodes or smoke.episodes == 1, path.name
        assert Path(smoke.store).name.endswith("-smoke.sqlite") and smoke.study == full.study
    assert kinds == set(STUDIES.names()) - BRIDGE_KINDS


@pytest.mark.e2e
@pytest.mark.sim
@pytest.mark.first
def test_all_studies_run_at_smoke_scale_and_are_reported(tmp_path):
    store = tmp_path / "studies.sqlite"
    # one call for all of them: one Ray session, the simulator workers handed from study to study. --max-steps 6
    # caps every study's episodes below its smoke scale's 15: each trial still masks, decodes and is stored, and
    # the test's 89 episodes cost a third of the steps (the suite's longest test: BENCHMARKS.md, "Test suite")
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", *map(str, CONFIGS), "--scale", "smoke",
                          "--max-steps", "6", "--store", str(store), "--no-wandb"], cwd=ROOT, capture_output=True,
                         text=True, timeout=1800)
    assert run.returncode == 0, (run.stdout[-2000:], run.stderr[-3000:])
    assert all(f"sweep '{load_config(p).name}'" in run.stdout for p in CONFIGS)
    out = subprocess.run([sys.executable, "-m", "orchestrator.cli", "report", str(store), "--out", str(tmp_path / "r")],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    from dashboards.app import Dashboard

    summary = Dashboard(store).summary()
    assert {s["study"] for s in summary["studies"]} == set(STUDIES.names()) - BRIDGE_KINDS
    assert all(s["counts"] == {"ok": s["total"]} for s in summary["studies"]), summary["studies"]
    for s in summary["studies"]:
        md = (tmp_path / "r" / f"{s['name']}.md").read_text()
        assert md.count("\n| ") >= 2, s["name"]  # a header and at least one cell
        assert (tmp_path / "r" / f"{s['name']}.svg").is_file()
    with sqlite3.connect(store) as db:
        assert {json.loads(spec).get("max_steps") for (spec,) in db.execute("SELECT spec FROM trials")} == {6}


def test_results_configs_validate_at_every_scale_and_a_scale_can_pick_subgrids(tmp_path):
    from orchestrator.grid import expand

    for path in sorted((ROOT / "experiments" / "cue_attempts" / "configs").glob("*.yaml")):
        full = load_config(path)
        for name in full.scales:
            scaled = load_config(path, scale=name)
            assert {s.trial_id for s in expand(scaled)} <= {s.trial_id for s in expand(full)}, (path.name, name)
    main = ROOT / "experiments" / "cue_attempts" / "configs" / "multitask_main.yaml"
    gt = load_config(main, scale="diffusion_gt")
    assert {(s.method, s.annotator) for s in expand(gt)} == {("base", None), ("pcd", "gt")}
    fam = load_config(main, scale="families_move_near")
    assert {s.shift for s in expand(fam)} == {"train"} and {s.shift for s in expand(gt)} == {"train", "cue_broken"}
    no_scene = main.read_text().replace("shifts: [train]", "shifts: [dim]")
    (tmp_path / "no_scene.yaml").write_text(no_scene)
    with pytest.raises(Exception, match=r"keeps shifts \['dim'\], which leaves a grid with no scene"):
        load_config(tmp_path / "no_scene.yaml", scale="families_move_near")
    bad = main.read_text().replace("subgrids: [0, 1]", "subgrids: [0, 7]")
    (tmp_path / "bad.yaml").write_text(bad)
    with pytest.raises(Exception, match=r"picks subgrids \[0, 7\], but the config has 3"):
        load_config(tmp_path / "bad.yaml", scale="diffusion_gt")


def test_a_study_run_at_two_scales_into_one_store_keeps_both(tmp_path):
    """main.yaml is run as `--scale diffusion_gt` and later `--scale families_move_near` into one store:
    the study must report both runs' trials, not only the last scale's. (Every trial is finished
    beforehand, so run_sweep records the sweep and starts no Ray.)"""
    from orchestrator.grid import expand
    from orchestrator.store import ResultStore
    from orchestrator.sweep import run_sweep
    from tests.fixture_store import result

    main = ROOT / "experiments" / "cue_attempts" / "configs" / "multitask_main.yaml"
    declared = load_config(main).model_copy(update={"store": str(tmp_path / "s.sqlite")})
    scales = [load_config(main, scale=n).model_copy(update={"store": declared.store})
              for n in ("diffusion_gt", "families_move_near")]
    store = ResultStore(declared.store)
    for cfg in scales:
        store.register(cfg.name, expand(cfg))
        for s in expand(cfg):
            store.start(s.trial_id, "w")
            store.finish(s.trial_id, result(True))
    for cfg in scales:
        assert run_sweep(cfg, out=io.StringIO(), declared=declared) == 0
    got = {s.trial_id for s, _ in store.results(declared.name)}
    assert got == {s.trial_id for cfg in scales for s in expand(cfg)}
    assert {s.policy for s, _ in store.results(declared.name)} == set(declared.policies)
    run_sweep(scales[1], out=io.StringIO())  # without the declared study: only the last scale's
    assert {s.policy for s, _ in store.results(declared.name)} == {"ar_multitask", "flow_multitask"}


def test_a_research_wing_config_dry_runs_from_its_new_home_with_its_own_shifts():
    """The research record's configs (experiments/cue_attempts/) keep running: one is dry-run through
    the CLI in a fresh process, where its scenes exist only through its shift_files."""
    import subprocess
    import sys

    cfg = "experiments/cue_attempts/configs/decoy_diffusion.yaml"
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", cfg, "--dry-run"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "400 trials" in run.stdout and "shift=2" in run.stdout and '"shift":"decoy"' in run.stdout


def test_shift_files_register_data_rows_and_name_what_is_wrong(tmp_path):
    from workers.simulators.scenes import SHIFTS, TRAIN, load_shift_file

    good = tmp_path / "shifts.yaml"
    good.write_text("dusk_test:\n  what: dim and broken\n  factors: {brightness: 0.5, cue_correct: 0.0}\n")
    assert load_shift_file(good) == ["dusk_test"] and load_shift_file(good) == ["dusk_test"]  # twice: a no-op
    assert SHIFTS.get("dusk_test").brightness == 0.5 and SHIFTS.get("dusk_test").table == TRAIN.table
    bad = tmp_path / "bad.yaml"
    bad.write_text("glare_test:\n  factors: {brightnes: 2.0}\n")
    with pytest.raises(ValueError, match=r"bad.yaml: shift 'glare_test' sets unknown factors \['brightnes'\]"):
        load_shift_file(bad)
    bad.write_text("glare_test2:\n  factors: {brightness: 99}\n")
    with pytest.raises(ValueError, match=r"shift 'glare_test2': brightness must lie in"):
        load_shift_file(bad)
    taken = tmp_path / "taken.yaml"
    taken.write_text("dim:\n  factors: {brightness: 0.3}\n")
    with pytest.raises(ValueError, match="shift 'dim' is registered twice"):
        load_shift_file(taken)
    cfg = (ROOT / "experiments" / "cue_attempts" / "configs" / "decoy_diffusion.yaml").read_text()
    (tmp_path / "c.yaml").write_text(cfg.replace("experiments/cue_attempts/shifts.yaml", str(tmp_path / "none.yaml")))
    with pytest.raises(Exception, match="shift file .*none.yaml does not exist"):
        load_config(tmp_path / "c.yaml")


def test_the_shift_table_in_docs_is_the_registered_product_table():
    """docs/configs.md carries `python -m workers.simulators.scenes`'s table of the product's shifts."""
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-m", "workers.simulators.scenes"], cwd=ROOT, capture_output=True,
                         text=True, timeout=60, check=True)
    doc = (ROOT / "docs" / "configs.md").read_text()
    table = doc.split("<!-- shift table -->\n", 1)[1].split("\n<!-- /shift table -->", 1)[0]
    assert table == run.stdout.strip()
    assert "| beacon_cue_broken |" in table and "| decoy |" not in table  # the record's scenes live elsewhere
