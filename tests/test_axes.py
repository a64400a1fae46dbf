"""Adding an axis is one declaration: a package declares an Axis under the ``pcd.axes`` entry point, and the
grid, the trial id, the cell, the report's tables and the dashboard's cell filter all carry it, with no other
change. The package is built by the test (a module and its dist-info in a temporary folder); the check runs in
a fresh process, since the axis table is read once, when orchestrator.axes is imported."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

from tests.conftest import ROOT

PLUGIN = '''
from orchestrator.axes import Axis, _rule

# A hypothetical PCD knob: a softmax temperature on the masked pass (no decoder reads it; the test follows
# the declaration through the product, not a behaviour).
TEMPERATURE = Axis("temperature", float | None, check=_rule(lambda t: t > 0, "temperature must be > 0"),
                   applies=lambda m: m.contrasts, optional=True, short="temp")
'''

DRIVER = '''
import json, sys
from pathlib import Path
from orchestrator.config import load_config, ConfigError
from orchestrator.grid import axis_sizes, expand
from orchestrator.report import write_report
from orchestrator.spec import TrialSpec
from orchestrator.store import ResultStore
from dashboards.app import Dashboard

tmp = Path(sys.argv[1])
cfg = load_config(tmp / "sweep.yaml")
specs = expand(cfg)
out = {"axis_sizes": axis_sizes(cfg), "grid_field": "temperature" in type(cfg.grids[0]).model_fields,
       "trials": {s.trial_id: [s.method, s.alpha, s.temperature] for s in specs},
       "roundtrip": all(TrialSpec.from_json(s.to_json()) == s for s in specs),
       "cells": len({s.cell for s in specs})}
bad = (tmp / "sweep.yaml").read_text().replace("temperature: [null, 0.5]", "temperature: [-1]")
(tmp / "bad.yaml").write_text(bad)
try:
    load_config(tmp / "bad.yaml")
except ConfigError as err:
    out["bad"] = str(err)
store = ResultStore(tmp / "s.sqlite")
store.register("t", specs)
store.record_sweep("t", None, cfg.model_dump_json(), [s.trial_id for s in specs])
for s in specs:
    store.start(s.trial_id, "w")
    store.finish(s.trial_id, {"success_any": s.seed % 2 == 0, "success_final": False, "first_success_step": None,
                              "steps": 5, "mask_failures": 0, "timings_ms": {}})
store.close()
paths = write_report(tmp / "s.sqlite", tmp / "report")
out["md"] = next(p for p in paths if p.suffix == ".md" and p.name != "README.md").read_text()
out["csv"] = next(p for p in paths if p.suffix == ".csv").read_text()
out["filter"] = sorted({e["cell"] for e in Dashboard(tmp / "s.sqlite").episodes()})
print(json.dumps(out))
'''


def _plugin(tmp_path):
    site = tmp_path / "site"
    dist = site / "lab_axes-0.1.dist-info"
    dist.mkdir(parents=True)
    (site / "lab_axes.py").write_text(PLUGIN)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: lab-axes\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[pcd.axes]\ntemperature = lab_axes:TEMPERATURE\n")
    return site


def test_an_axis_declared_once_reaches_the_grid_id_cell_tables_and_dashboard(tmp_path):
    (tmp_path / "sweep.yaml").write_text(textwrap.dedent(f"""
        name: t
        store: {tmp_path}/s.sqlite
        tasks: [pick_cube]
        policies: {{ar: {ROOT / "checkpoints" / "ar_pick_cube"}}}
        grid: {{method: [base, pcd], alpha: [0.5], temperature: [null, 0.5]}}
        episodes: 2
    """))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(_plugin(tmp_path)), str(ROOT)])}
    run = subprocess.run([sys.executable, "-c", DRIVER, str(tmp_path)], env=env, capture_output=True, text=True,
                         timeout=300, cwd=ROOT)
    assert run.returncode == 0, run.stderr[-3000:]
    got = json.loads(run.stdout.strip().splitlines()[-1])

    # the grid: a field of its own, varied for PCD only (the base has no temperature), values checked
    assert got["grid_field"] and got["axis_sizes"]["temperature"] == 2
    assert sorted(map(str, got["trials"].values())) == sorted(
        map(str, [["base", 0.0, None]] * 2 + [["pcd", 0.5, None]] * 2 + [["pcd", 0.5, 0.5]] * 2))
    assert "field 'grid.temperature': temperature must be > 0, got -1" in got["bad"]
    # the trial id: unset, the axis stays out of the JSON, so every id stored before it existed is unchanged
    from orchestrator.config import load_config
    from orchestrator.grid import expand

    plain = tmp_path / "plain.yaml"
    plain.write_text((tmp_path / "sweep.yaml").read_text().replace(", temperature: [null, 0.5]", ""))
    before = {s.trial_id for s in expand(load_config(plain))}
    assert before < set(got["trials"]) and len(got["trials"]) == len(before) + 2 and got["roundtrip"]
    # the cell, the tables (Markdown and CSV) and the dashboard's cell filter
    assert got["cells"] == 3
    assert "temp=0.5" in got["md"]
    header, *rows = got["csv"].splitlines()
    assert "temperature" in header.split(",") and sum(",0.5," in r for r in rows) >= 1
    assert any("temp=0.5" in c for c in got["filter"]) and len(got["filter"]) == 3
