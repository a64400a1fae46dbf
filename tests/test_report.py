"""`pcd report`: numbers against a hand-built store, the paired test, and every output format."""

import csv
import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import binomtest, norm

from orchestrator.report import write_report
from orchestrator.report.data import report_data
from orchestrator.report.stats import holm, mcnemar_p, paired_difference
from tests.fixture_store import build


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("store") / "toy.sqlite"
    build(path)
    return path


def test_mcnemar_is_the_exact_binomial_on_discordant_pairs():
    pairs = [(True, False)] * 1 + [(False, True)] * 6 + [(True, True)] * 3
    assert mcnemar_p(pairs) == pytest.approx(binomtest(1, 7, 0.5).pvalue)
    assert mcnemar_p([(True, True), (False, False)]) == 1.0


def test_the_paired_difference_interval_covers_at_its_level_and_stays_inside_its_range():
    """Newcombe's paired interval: ~95% coverage on simulated correlated pairs (seeded), sane at the edges."""
    rng = np.random.default_rng(0)
    for p_base, p_method, rho in ((0.3, 0.5, 0.5), (0.1, 0.9, 0.0), (0.9, 0.95, 0.3)):
        z = rng.multivariate_normal([0, 0], [[1, rho], [rho, 1]], size=(400, 100))
        base, method = z[..., 0] < norm.ppf(p_base), z[..., 1] < norm.ppf(p_method)
        hits = 0
        for b, m in zip(base, method, strict=True):
            d = paired_difference(list(zip(b, m, strict=True)))
            hits += d.low <= p_method - p_base <= d.high
        assert 0.92 <= hits / 400 <= 0.985, (p_base, p_method, rho, hits)
    same = paired_difference([(True, True)] * 30 + [(False, False)] * 10)
    assert same.diff == 0 and same.low == pytest.approx(-same.high) and same.low < 0 < same.high
    lost = paired_difference([(True, False)] * 40)
    assert (lost.diff, lost.low, lost.b, lost.c) == (-1.0, -1.0, 40, 0) and lost.high < -0.8
    assert paired_difference([]) is None


def test_holm_is_the_step_down_adjustment():
    assert holm([0.01, None, 0.04, 0.03]) == [pytest.approx(0.03), None, pytest.approx(0.06), pytest.approx(0.06)]
    assert holm([0.5, 0.9]) == [pytest.approx(1.0), pytest.approx(1.0)]


def test_rows_carry_rates_gains_and_paired_tests(store):
    (data,) = report_data(store)
    assert data["study"] == "alpha" and data["total"] == 31 and data["counts"] == {"ok": 30, "pending": 1}
    rows = {(r["method"], r["alpha"]): r for r in data["rows"]}
    base, half, one = rows["base", 0.0], rows["pcd", 0.5], rows["pcd", 1.0]
    assert (base["any_step"]["k"], half["any_step"]["k"], one["any_step"]["k"]) == (6, 8, 8)
    assert half["gain_any"] == pytest.approx((0.8 - 0.6) / 0.6)
    # alpha 1.0 vs base: base-only successes on seeds {0, 1}, PCD-only on {6, 7, 8, 9}
    assert one["p_any"] == pytest.approx(binomtest(2, 6, 0.5).pvalue)
    assert half["p_any"] == pytest.approx(binomtest(0, 2, 0.5).pvalue) and one["pairs"] == 10
    diff = one["diff_any"]
    assert (diff["diff"], diff["b"], diff["c"]) == (pytest.approx(0.2), 2, 4) and diff["low"] < 0.2 < diff["high"]
    assert one["p_holm_any"] == pytest.approx(min(1.0, 2 * min(one["p_any"], half["p_any"])))
    assert base["diff_any"] is None and base["p_holm_any"] is None and base["predicted"] is None
    assert base["mask_failure_rate"] == pytest.approx(0.1) and base["policy_ms"] == pytest.approx(4.0)
    assert base["step_ms"] == pytest.approx(35.0) and base["x"] == "base"
    assert one["saliency_in_objects"] == pytest.approx(0.25) and one["saliency_episodes"] == 1
    assert base["saliency_in_objects"] is None


def test_every_paired_cell_pooled_by_alpha(store, tmp_path):
    from orchestrator.report.data import pooled_data

    rows = {r["alpha"]: r for r in pooled_data(store)}
    assert sorted(rows) == [0.5, 1.0]
    one = rows[1.0]  # base-only successes on seeds {0, 1}, PCD-only on {6, 7, 8, 9}
    assert (one["pairs"], one["cells"], one["b"], one["c"]) == (10, 1, 2, 4)
    assert one["diff"] == pytest.approx(0.2) and one["p"] == pytest.approx(binomtest(2, 6, 0.5).pvalue)
    write_report(store, tmp_path)
    assert "pooled by alpha" in (tmp_path / "README.md").read_text()
    assert "+20.0 [" in (tmp_path / "pooled_by_alpha.md").read_text()


def test_report_writes_every_format(store, tmp_path):
    written = {p.name for p in write_report(store, tmp_path)}
    assert {"toy_alpha.md", "toy_alpha.tex", "toy_alpha.csv", "toy_alpha.png", "toy_alpha.svg", "README.md"} <= written
    md = (tmp_path / "toy_alpha.md").read_text()
    assert "80.0% [49.0, 94.3] (8/10)" in md and "+33%" in md and "any-step" in md and "final-step" in md
    assert "+20.0 [" in md and "(2-/4+)" in md and "predicted" not in md  # paired diff; no prediction here
    tex = (tmp_path / "toy_alpha.tex").read_text()
    assert r"\begin{tabular}" in tex and r"toy\_policy" in tex and r"80.0\%" in tex
    rows = list(csv.DictReader((tmp_path / "toy_alpha.csv").open()))
    assert sorted(int(r["any_k"]) for r in rows) == [6, 8, 8]
    assert (tmp_path / "toy_alpha.png").read_bytes()[:4] == b"\x89PNG"
    assert "<svg" in (tmp_path / "toy_alpha.svg").read_text()[:400]
    forest = (tmp_path / "toy_alpha_forest.svg").read_text()  # the answer first: each arm against the base
    assert "<svg" in forest[:400] and "α=0.5" in forest and "Date" not in forest
    again = tmp_path / "again"
    write_report(store, again)
    assert (again / "toy_alpha_forest.svg").read_bytes() == (tmp_path / "toy_alpha_forest.svg").read_bytes()


def _cell(method, alpha, annotator, x, diff, p_holm, series="s"):
    return {"method": method, "alpha": alpha, "annotator": annotator, "x": x, "series": series, "pairs": 100,
            "p_holm_any": p_holm, "diff_any": None if diff is None else
            {"diff": diff, "low": diff - 0.1, "high": diff + 0.1, "b": 3, "c": 5}}


def test_the_forest_pairs_each_placebo_with_its_arm_marks_holm_and_facets_by_alpha():
    from orchestrator.report.forest import forest, verdict

    rows = [_cell("pcd", 1.0, "placebo", "PCD α=1 placebo", 0.01, 0.9), _cell("base", 0.0, None, "base", None, None),
            _cell("cfg", 0.0, "gt", "CFG k=0", -0.05, 0.5), _cell("pcd", 0.2, "gt", "PCD α=0.2", -0.30, 0.001),
            _cell("pcd", 1.0, "gt", "PCD α=1", 0.25, 0.01)]
    got = forest(rows)
    assert [(f["facet"], f["arm"], f["placebo"], f["significant"]) for f in got] == [
        ("α=0.2", "PCD α=0.2", False, True), ("α=1", "PCD α=1", False, True), ("α=1", "PCD α=1", True, False),
        ("CFG", "CFG k=0", False, False)]
    assert got[0]["diff"] == pytest.approx(-30) and got[0]["low"] == pytest.approx(-40)
    line = verdict(rows)
    assert line.startswith("1 of 3 arm cells better than the base, 1 worse (Holm p < 0.05)")
    assert "largest: PCD α=0.2 · s -30 pts [-40, -20]" in line
    assert verdict([rows[1]]) == "no arm cell has base trials on the same seeds yet"


def test_cli_report_and_a_missing_store(store, tmp_path):
    out = subprocess.run([sys.executable, "-m", "orchestrator.cli", "report", str(store), "--out", str(tmp_path / "r"),
                          "--html", str(tmp_path / "site")], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "r" / "toy_alpha.svg").is_file() and (tmp_path / "site" / "index.html").is_file()
    bad = subprocess.run([sys.executable, "-m", "orchestrator.cli", "report", str(tmp_path / "nope.sqlite")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "no results store" in bad.stderr


def test_a_shift_study_table_names_the_scene_once():
    """A shift study's x is the scene: its table must not repeat the scene column (with the setting's
    text glued on), in markdown or LaTeX; an alpha study keeps its alpha column."""
    from dataclasses import replace

    from orchestrator.report.cells import summarise
    from orchestrator.report.tables import latex, markdown
    from orchestrator.studies import STUDIES
    from tests.fixture_store import result, spec

    results = [(replace(spec(m, a, s), shift=shift), result(s % 2 == 0))
               for shift in ("train", "table_texture") for m, a in (("base", 0.0), ("pcd", 1.0)) for s in range(4)]
    for kind, x_header in (("alpha", "alpha"), ("shifts", None)):
        study = STUDIES.get(kind)
        data = {"name": "s", "study": kind, "title": study.title, "x_label": study.x_label,
                "rows": summarise(results, study)}
        header = markdown(data).splitlines()[2]
        cols = [c.strip() for c in header.strip("|").split("|")]
        assert cols.count("scene") == 1 and (x_header is None or x_header in cols), (kind, cols)
        assert len(cols) == markdown(data).splitlines()[4].count("|") - 1
    rows = [r for r in latex(data).splitlines() if r.startswith("pick")]
    assert rows and all(r.count("table\\_texture") <= 1 for r in rows)  # the last study: shifts


def test_what_stood_in_for_missing_assets_shows_in_every_table():
    """SIMPLER's stand-ins (docs/bridge.md) are part of the scene's name in the console, Markdown and CSV tables."""
    from orchestrator.report.cells import summarise
    from orchestrator.report.tables import csv_text, format_table, markdown
    from orchestrator.studies import STUDIES
    from tests.fixture_store import result, spec

    results = [(spec(m, a, s), {**result(True), "stage": "substitute", "gripper": "exclusions"})
               for m, a in (("base", 0.0), ("pcd", 1.0)) for s in range(2)]
    rows = summarise(results)
    assert {r["stand_ins"] for r in rows} == {"gripper: exclusions, stage: substitute"}
    study = STUDIES.get("main")
    data = {"name": "s", "study": "main", "title": study.title, "x_label": study.x_label, "rows": rows}
    for text in (format_table(rows), markdown(data), csv_text(data)):
        assert "stage: substitute" in text
    assert summarise([(spec("base", 0.0, 0), result(True))])[0]["stand_ins"] is None


def test_results_tables_script_prints_the_report_cells_compactly(store, capsys):
    """experiments/cue_attempts/results_tables.py formats report_data's cells, also as one line per
    (task, scene, policy), and counts distinct PCD cells by their paired test (a cell two studies share
    counts once); an unknown sweep is named in the error."""
    import importlib.util

    from tests.conftest import ROOT

    script = ROOT / "experiments" / "cue_attempts" / "results_tables.py"
    spec = importlib.util.spec_from_file_location("results_tables", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    (data,) = report_data(store)
    assert mod.main([str(store), data["name"], "--method", "pcd"]) == 0
    out = capsys.readouterr().out
    assert "| PCD α=0.5 gt | 80% [49, 94] (8/10) |" in out and "| base |" not in out
    assert mod.main([str(store), data["name"], "--matrix"]) == 0  # base 6/10, PCD alpha 1 8/10: 2 vs 4 discordant
    assert "| pick_cube | train | toy_policy | 60% | 80% (p 0.69) | · | · | · | 10 |" in capsys.readouterr().out
    assert mod.main([str(store), "toy_*", "--count", "--min-pairs", "10"]) == 0  # a pattern names the sweep
    assert "2 distinct PCD cells at >= 10 pairs: 0 significantly above their base, 0 below" in capsys.readouterr().out
    row = {k: None for k in mod.CELL_KEY} | {"method": "pcd", "alpha": 1.0, "pairs": 100}
    rows = [row | {"policy": "a", "p_any": 0.01, "gain_any": 0.5},
            row | {"policy": "a", "p_any": 0.01, "gain_any": 0.5},  # the same cell in a second study
            row | {"policy": "b", "p_any": 0.001, "gain_any": -0.4},
            row | {"policy": "c", "p_any": 0.3, "gain_any": -0.1},
            row | {"policy": "d", "pairs": 50, "p_any": 0.001, "gain_any": -0.9},  # too few pairs
            row | {"method": "base", "alpha": 0.0}]
    summary = mod.count(rows, 100)
    assert summary.startswith("3 distinct PCD cells at >= 100 pairs: 1 significantly above their base, 1 below")
    with pytest.raises(SystemExit):
        mod.main([str(store), "no_such_sweep"])
    assert "no sweep 'no_such_sweep'" in capsys.readouterr().err


def test_line_studies_draw_one_series_and_one_base_per_task_scene_and_policy():
    """An alpha sweep over two scenes of one policy: the scenes are separate curves, each with its own
    base line and its own paired test (a series per policy alone would merge the two scenes' cells)."""
    from dataclasses import replace

    from orchestrator.report.cells import summarise
    from orchestrator.report.figures import chart_series
    from orchestrator.studies import STUDIES
    from tests.fixture_store import SUCCESS, result, spec

    results = []
    for shift, shifted_seeds in (("train", 0), ("cue_broken", 3)):  # cue_broken: the same pattern, 3 seeds later
        for (method, alpha), wins in SUCCESS.items():
            for seed in range(10):
                s = replace(spec(method, alpha, seed), shift=shift)
                results.append((s, result(((seed - shifted_seeds) % 10) in wins)))
    rows = summarise(results, STUDIES.get("alpha"))
    assert {r["series"] for r in rows} == {"pick_cube / train / toy_policy", "pick_cube / cue_broken / toy_policy"}
    assert all("(" not in str(r["x"]) for r in rows)  # no two cells share an x within a series
    cs = chart_series({"rows": rows, "plot": "line"})
    assert set(cs["base"]) == set(cs["series"]) and all(len(s["x"]) == 2 for s in cs["series"].values())
    one = {r["shift"]: r for r in rows if r["alpha"] == 1.0}
    assert one["train"]["p_any"] == pytest.approx(binomtest(2, 6, 0.5).pvalue) and one["cue_broken"]["pairs"] == 10


def test_the_sweep_prints_a_one_line_reading_of_its_paired_cells():
    """base wins seeds 0-5 of 10; alpha 0.5 wins 0-7 (won 2, lost 0), alpha 1 wins 2-9 (won 4, lost 2)."""
    from dataclasses import replace

    from orchestrator.report.cells import reading
    from tests.fixture_store import SUCCESS, result, spec

    results = [(spec(m, a, s), result(s in wins)) for (m, a), wins in SUCCESS.items() for s in range(10)]
    line = reading(results)
    assert line.startswith("Reading (vs base, same seeds): pcd alpha 0.5 +20 pts (won 2, lost 0 of 10 pairs, p 0.5)")
    assert "pcd alpha 1 +20 pts (won 4, lost 2 of 10 pairs, p 0.69)" in line
    assert "none significant at p < 0.05 with 10 pairs" in line and line.endswith("and why: RESULTS.md.")
    assert reading([(spec("base", 0.0, 0), result(True))]).startswith("Reading: no cell has base trials")
    # cells of two scenes: each part names its scene (one scene: none does, the table says it once)
    chunked = [(replace(s, chunk_execution=4), r) for s, r in results]
    both = reading(results + chunked)
    assert "[train] pcd alpha 0.5 +20 pts" in both and "[train (4 steps open loop)] pcd alpha 0.5 +20 pts" in both


def test_a_sweep_without_a_study_is_titled_by_its_own_grid():
    from orchestrator.studies import STUDIES, sweep_title

    cfg = {"tasks": ["pick_cube"], "policies": {"ar_pick_cube": "checkpoints/ar_pick_cube"},
           "grid": {"method": ["base", "pcd"], "alpha": [0.5, 1.0], "annotator": ["gt"]}}
    assert sweep_title({"name": "quickstart", "study": None, "config": cfg}) == (
        "quickstart: pick_cube; ar_pick_cube; method base, pcd; alpha 0.5, 1; annotator gt")
    assert sweep_title({"name": "a", "study": "alpha", "config": cfg}) == STUDIES.get("alpha").title


def test_cue_cost_pairs_a_training_scene_with_its_cue_broken_twin_by_seed():
    """The base policy wins seeds 0-7 on the training scene and 0-3 + 8 on the broken one: it loses 4
    pairs there and wins 1 (diff -3 of 10), paired by seed; a scene with no twin gives no row."""
    from dataclasses import replace

    from orchestrator.report.cells import broken_scene, cue_cost
    from tests.fixture_store import result, spec

    assert (broken_scene("train"), broken_scene("beacon")) == ("cue_broken", "beacon_cue_broken")
    train = [(replace(spec("base", 0.0, s), shift="beacon"), result(s < 8)) for s in range(10)]
    broken = [(replace(spec("base", 0.0, s), shift="beacon_cue_broken"), result(s < 4 or s == 8)) for s in range(10)]
    lone = [(replace(spec("base", 0.0, s), shift="dim"), result(True)) for s in range(10)]
    [row] = cue_cost(train + broken + lone + [(spec("pcd", 1.0, 0), result(True))])
    assert (row["scene"], row["broken"], row["pairs"], row["b"], row["c"]) == ("beacon", "beacon_cue_broken", 10, 4, 1)
    assert row["diff"] == pytest.approx(-0.3) and row["low"] < -0.3 < 0 < row["high"] < 0.2  # 4 vs 1: no claim
    assert row["p"] == pytest.approx(0.375)


def test_a_report_of_a_store_with_no_finished_trial_says_so(tmp_path, capsys):
    """#44.7: `pcd report` on a store with no trials wrote an empty README that claimed every study's table."""
    from orchestrator.cli import main
    from orchestrator.store import ResultStore

    ResultStore(tmp_path / "empty.sqlite").close()
    assert main(["report", str(tmp_path / "empty.sqlite"), "--out", str(tmp_path / "r")]) == 0
    assert "no table: the store holds no finished trial yet" in capsys.readouterr().out
    assert "holds no finished trial yet" in (tmp_path / "r" / "README.md").read_text()


def test_pcd_report_writes_the_tables_a_study_kind_owns(tmp_path):
    """The pre-registered test's table (the one RESULTS.md cites) comes out of `pcd report` of its committed store,
    with the numbers RESULTS.md quotes; a store without that study kind gets no such file."""
    from tests.conftest import ROOT

    written = {p.name for p in write_report(ROOT / "results" / "preregistered.sqlite", tmp_path / "pre")}
    assert "preregistered_tables.md" in written and "bridge_tables.md" not in written
    text = (tmp_path / "pre" / "preregistered_tables.md").read_text()
    assert "| primary (attempt 13) | PCD α=0.2 | 800 of 800 | 81.6% vs 81.5% | +0.1 [-2.5, +2.8] | 57 / 58 |" in text
    assert "The cue cost, re-measured on the test's seeds" in text
