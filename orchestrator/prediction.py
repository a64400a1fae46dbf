"""A study's written prediction, read beside what it measured (the positive control).

The prediction is the Markdown table `scripts/control_prediction.py` wrote and the project committed before the
study ran (``docs/positive_control_prediction.md``); the report reads that file, so the column "predicted"
is the committed text, rounded as it was committed, and never a number computed after the fact.

A cell's key: the control policy's cue weight pi_c (read from its checkpoint's ``config.json``), the decoder
("token, plausibility off" / "token, plausibility 0.1" / "KDE-PM, keep 0.5"), alpha (0 for the base) and the
mask ("all", "second", "placebo"; "-" for the base).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

from orchestrator.methods import is_baseline

ROOT = Path(__file__).resolve().parent.parent
CONTROL_PREDICTION = ROOT / "docs" / "positive_control_prediction.md"
TASK_COLUMNS = {"success move_near": "move_near", "success put_on_plate": "put_on_plate"}


class PredictionError(ValueError):
    pass


@lru_cache(maxsize=4)
def read_control_prediction(path: Path = CONTROL_PREDICTION) -> dict[tuple, dict[str, float]]:
    """(pi_c, decoder, alpha, mask) -> {task: predicted success (0-1)}, from the first table of ``path``."""
    lines = Path(path).read_text().splitlines()
    header = next((i for i, line in enumerate(lines) if line.startswith("| pi_c | decoder | alpha | mask")), None)
    if header is None:
        raise PredictionError(f"{path}: no prediction table (a header '| pi_c | decoder | alpha | mask ...')")
    names = [c.strip() for c in lines[header].strip("|").split("|")]
    table = {}
    for line in lines[header + 2:]:
        if not line.startswith("|"):
            break
        cells = dict(zip(names, (c.strip() for c in line.strip("|").split("|")), strict=True))
        alpha = 0.0 if cells["alpha"].startswith("0 (base)") else float(cells["alpha"])
        key = (float(cells["pi_c"]), cells["decoder"], alpha, cells["mask"])
        table[key] = {task: float(cells[col].rstrip("%")) / 100 for col, task in TASK_COLUMNS.items()}
    if not table:
        raise PredictionError(f"{path}: the prediction table has no rows")
    return table


def control_key(spec, pi_c: float) -> tuple:
    """The prediction's key for a trial of the positive-control study."""
    if spec.family == "control_token":
        decoder = "token, plausibility 0.1" if spec.plausibility else "token, plausibility off"
    elif spec.family == "control_sample" and spec.keep_threshold in (None, 0.5):
        decoder = "KDE-PM, keep 0.5"
    else:
        return (pi_c, spec.family, spec.alpha, spec.strategy)  # nothing was predicted for it
    if is_baseline(spec):
        return (pi_c, decoder, 0.0, "-")
    return (pi_c, decoder, float(spec.alpha), "placebo" if spec.annotator == "placebo" else spec.strategy)


def _pi_cue(checkpoint: str) -> float | None:
    path = Path(checkpoint) / "config.json"
    try:
        return float(json.loads(path.read_text())["config"]["pi_cue"])
    except (OSError, KeyError, TypeError, ValueError):
        return None  # the checkpoint is not here (a store read elsewhere): no prediction to show


def control_predicted(spec, sweep_config: dict) -> float | None:
    """The committed prediction for this trial's cell, or None where it has none (its checkpoint is not on this
    machine, or the cell is not one the prediction covers)."""
    checkpoint = sweep_config.get("policies", {}).get(spec.policy)
    pi_c = _pi_cue(checkpoint) if checkpoint else None
    if pi_c is None or spec.shift != "cue_broken":
        return None
    return read_control_prediction().get(control_key(spec, pi_c), {}).get(spec.task)
