"""What a store holds, per recorded sweep: its study's title, counts, cell rows and cue cost (what `pcd report`
writes and the dashboard serves), and every PCD cell pooled by alpha."""

from __future__ import annotations

import json
from pathlib import Path

from orchestrator.report.cells import cue_cost, episode_seconds, pooled_by_alpha, summarise
from orchestrator.report.tables import repeats_column
from orchestrator.store import ResultStore
from orchestrator.studies import STUDIES, study_kind, sweep_title


def pooled_data(store_path: str | Path) -> list[dict]:
    store = ResultStore(store_path, readonly=True)
    try:
        return pooled_by_alpha(store.results(current=True))
    finally:
        store.close()


def study_data(store: ResultStore, sweep: dict) -> dict:
    study = study_kind(sweep.get("study"))
    counts = store.counts(sweep["name"])
    results = store.results(sweep["name"])
    return {"name": sweep["name"], "study": sweep.get("study") or "main", "title": sweep_title(sweep),
            "x_label": study.x_label, "x_repeats": repeats_column(study.x), "plot": study.plot,
            "counts": dict(counts), "total": sum(counts.values()), "episodes": len(results),
            "episode_hours": sum(episode_seconds(r) for _, r in results) / 3600,
            "predicted": study.predict is not None, "cue_cost": cue_cost(results),
            "rows": summarise(results, study, _saliency(store), sweep.get("config"))}


def _saliency(store: ResultStore) -> dict[str, float]:
    """trial id -> mean saliency mass inside the task objects (original frames), from `pcd saliency`."""
    out = {}
    for path in store.path.with_suffix(".artifacts").glob("*.saliency.json"):
        value = json.loads(path.read_text()).get("mass_in_objects", {}).get("original")
        if value is not None:
            out[path.name.split(".")[0]] = value
    return out


def report_data(store_path: str | Path) -> list[dict]:
    store = ResultStore(store_path, readonly=True)
    try:
        sweeps = store.sweeps()
        if sweeps:
            return [study_data(store, s) for s in sweeps]
        # A store written before sweeps were recorded: one main-table study per sweep name.
        names = store.sweep_names()
        study = STUDIES.get("main")
        return [{"name": n, "study": "main", "title": study.title, "x_label": study.x_label, "plot": study.plot,
                 "predicted": False,
                 "counts": dict(store.counts(n)), "total": sum(store.counts(n).values()),
                 "rows": summarise(store.results(n), study)} for n in names]
    finally:
        store.close()
