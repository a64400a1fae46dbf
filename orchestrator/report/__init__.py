"""`pcd report STORE`: per study, a paper-style table (Markdown, LaTeX, CSV) and plots (PNG, SVG).

Every number is computed from the store's finished trials:
- success at any step and at the final step (always labelled), 95% Wilson intervals;
- relative gain over the base cell with the same task, scene and policy: (rate - base) / base;
- a paired comparison with that base on the shared seeds: the difference in success (method - base)
  with Newcombe's paired 95% interval, the exact McNemar p (a two-sided binomial test on the discordant
  pairs; p = 1 when there are none) and its Holm adjustment over the study's cells (many cells, one
  family of tests);
- where the study was run against a committed prediction (the positive control), the predicted success;
- the per-step mask-failure rate, decision latency (policy ms), whole-step ms and the policy
  replica's resident memory.

    python -m orchestrator.cli report runs/studies-smoke.sqlite --out runs/report [--html runs/site]
"""

from __future__ import annotations

import json
from pathlib import Path

from orchestrator.report import forest, reliance_tables
from orchestrator.report.data import pooled_data, report_data
from orchestrator.report.figures import plot
from orchestrator.report.provenance import mixed_cells, warning_lines
from orchestrator.report.study_reports import study_tables
from orchestrator.report.tables import csv_text, latex, markdown, pooled_markdown
from orchestrator.store import ResultStore

# The package: stats (the tests and intervals), cells (the one cell summariser and the store-wide pairings),
# tables (console, Markdown, LaTeX, CSV), figures, data (a store's studies), reliance_tables.


def write_report(store_path: str | Path, out_dir: str | Path) -> list[Path]:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    studies = report_data(store_path)
    for data in studies:
        stem = out_dir / _safe(data["name"])
        for suffix, text in ((".md", markdown(data)), (".tex", latex(data)), (".csv", csv_text(data))):
            stem.with_suffix(suffix).write_text(text)
            written.append(stem.with_suffix(suffix))
        if data["rows"]:
            written += forest.plot(data["rows"], stem)  # the answer first: each arm against its base, paired
            written += plot(data, stem)
    # the tables a study kind owns (the ones RESULTS.md cites), beside the generic ones
    for name, text in study_tables(store_path, {d["study"] for d in studies}).items():
        (out_dir / name).write_text(text)
        written.append(out_dir / name)
    checks = reliance_tables.reliance_data(store_path)
    if checks:
        stem = out_dir / "object_reliance"
        for suffix, text in ((".md", reliance_tables.markdown(checks)), (".csv", reliance_tables.csv_text(checks))):
            stem.with_suffix(suffix).write_text(text)
            written.append(stem.with_suffix(suffix))
        written += reliance_tables.plot(checks, stem)
        (out_dir / "object_reliance.json").write_text(json.dumps(checks, indent=1))
        written.append(out_dir / "object_reliance.json")
    pooled = pooled_data(store_path)
    if pooled:
        (out_dir / "pooled_by_alpha.md").write_text(pooled_markdown(pooled))
        written.append(out_dir / "pooled_by_alpha.md")
    (out_dir / "report.json").write_text(json.dumps({"studies": studies, "pooled_by_alpha": pooled}, indent=1,
                                                    default=str))
    mixed = mixed_code_versions(store_path)
    parts = (mixed + [reliance_tables.markdown(checks)] * bool(checks) + [pooled_markdown(pooled)] * bool(pooled)
             + [markdown(d) for d in studies if d["rows"]])
    (out_dir / "README.md").write_text("\n".join(parts) if parts else
                                       f"# {Path(store_path).name}\n\nThis store holds no finished trial yet: there "
                                       "is no table to write. Run its sweep (`pcd sweep CONFIG`), then report again.\n")
    return written + [out_dir / "report.json", out_dir / "README.md"]


def mixed_code_versions(store_path: str | Path) -> list[str]:
    """The README's warning, first, where a cell pools trials from different code versions (else nothing)."""
    store = ResultStore(store_path, readonly=True)
    try:
        lines = warning_lines(mixed_cells(store, current=True))
    finally:
        store.close()
    return ["> " + "\n> ".join(lines) + "\n"] if lines else []


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)
