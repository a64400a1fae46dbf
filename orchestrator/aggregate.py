"""Per-cell success rates with Wilson 95% intervals (scipy's binomtest), any-step and final-step."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from orchestrator.spec import TrialSpec


@dataclass(frozen=True)
class Rate:
    k: int
    n: int
    low: float
    high: float

    @property
    def rate(self) -> float:
        return self.k / self.n if self.n else float("nan")

    def __str__(self) -> str:
        return f"{100 * self.rate:5.1f}% [{100 * self.low:4.1f}, {100 * self.high:5.1f}] ({self.k}/{self.n})"


def wilson(k: int, n: int, confidence: float = 0.95) -> Rate:
    if n == 0:
        return Rate(0, 0, float("nan"), float("nan"))
    from scipy.stats import binomtest  # 0.7 s to import: `pcd sweep` loads it while Ray starts (sweep.py)

    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return Rate(k, n, float(ci.low), float(ci.high))


@dataclass(frozen=True)
class PairedDiff:
    """A method's success rate minus the base's on the seeds they share, with its confidence interval.
    ``b``: pairs the base won and the method lost; ``c``: the reverse (McNemar's discordant pairs)."""

    diff: float
    low: float
    high: float
    n: int
    b: int
    c: int

    def __str__(self) -> str:
        return f"{100 * self.diff:+.1f} pts [{100 * self.low:+.1f}, {100 * self.high:+.1f}]"


def mcnemar_p(pairs: list[tuple[bool, bool]]) -> float:
    """Exact McNemar p-value for paired (base, method) outcomes (a binomial test on the discordant pairs)."""
    from scipy.stats import binomtest

    b = sum(1 for x, y in pairs if x and not y)
    c = sum(1 for x, y in pairs if y and not x)
    return 1.0 if b + c == 0 else float(binomtest(min(b, c), b + c, 0.5).pvalue)


def paired_difference(pairs: list[tuple[bool, bool]], confidence: float = 0.95) -> PairedDiff | None:
    """(base, method) outcomes on shared seeds -> the difference method - base with Newcombe's hybrid score
    interval for paired proportions (Newcombe 1998, Stat Med 17:2635, method 10): each rate's Wilson interval,
    combined with the phi correlation of the pairs. It stays inside [-1, 1], is not degenerate at 0 or n
    discordant pairs (where a Wald interval collapses) and needs no resampling; scipy and statsmodels have
    no paired-difference interval, so it is written here from the paper's formula."""
    n = len(pairs)
    if n == 0:
        return None
    a = sum(1 for x, y in pairs if x and y)
    b = sum(1 for x, y in pairs if x and not y)
    c = sum(1 for x, y in pairs if y and not x)
    d = n - a - b - c
    method, base = wilson(a + c, n, confidence), wilson(a + b, n, confidence)
    p1, p2 = method.rate, base.rate
    denom = (a + b) * (c + d) * (a + c) * (b + d)
    phi = (a * d - b * c) / denom ** 0.5 if denom > 0 else 0.0
    dl1, du1, dl2, du2 = p1 - method.low, method.high - p1, p2 - base.low, base.high - p2
    low = (p1 - p2) - max(dl1 ** 2 - 2 * phi * dl1 * du2 + du2 ** 2, 0.0) ** 0.5
    high = (p1 - p2) + max(du1 ** 2 - 2 * phi * du1 * dl2 + dl2 ** 2, 0.0) ** 0.5
    return PairedDiff(p1 - p2, max(low, -1.0), min(high, 1.0), n, b, c)


def holm(pvalues: list[float | None]) -> list[float | None]:
    """Holm's step-down adjustment (family-wise error) of the p-values given; None stays None."""
    have = sorted((p, i) for i, p in enumerate(pvalues) if p is not None)
    out: list[float | None] = [None] * len(pvalues)
    running, m = 0.0, len(have)
    for rank, (p, i) in enumerate(have):
        running = max(running, min(1.0, (m - rank) * p))
        out[i] = running
    return out


@dataclass(frozen=True)
class CellSummary:
    task: str
    shift: str
    policy: str
    method: str
    alpha: float
    cfg_weight: float
    cfg_start: int
    annotator: str | None
    tracker: str | None
    inpainter: str | None
    beta: float
    strategy: str | None
    decoder_preset: str
    plausibility: float | None
    keep_threshold: float | None
    bandwidth_factor: float | None
    contrast_dims: str | None
    pcd_steps: tuple[int, int] | None
    gripper_phase: str | None
    preset_version: int | None
    any_step: Rate
    final_step: Rate
    mask_failure_rate: float
    pcd_fallback: float | None  # share of PCD steps a default-preset safeguard decided (None: not recorded)
    budget: dict[str, float] | None  # ms per step by stage (step_budget)
    policy_ms: float
    step_ms: float


def fallback_rate(rows: list[dict]) -> float | None:
    """Step-weighted share of steps where a default-preset safeguard decided; None where no trial recorded it
    (base trials, and trials stored before it was recorded)."""
    have = [r for r in rows if r.get("pcd_fallback") is not None]
    if not have:
        return None
    return sum(r["pcd_fallback"] * r["steps"] for r in have) / max(sum(r["steps"] for r in have), 1)


BUDGET = ("render", "physics", "policy", "mask", "transport", "queue")


def step_budget(rows: list[dict]) -> dict[str, float] | None:
    """Where a step's time goes, ms per step (step-weighted over the cell's trials): rendering and readback,
    physics and control, the policy's decision, masking, Ray transport (policy and masker round trips less
    their compute) and the replica's batching queue. None for trials stored before the sim split its time."""
    have = [r for r in rows if "physics_ms" in r.get("timings_ms", {})]
    if not have:
        return None
    mean = {k: _per_step_mean(have, k) for k in ("render_ms", "physics_ms", "policy_ms", "mask_ms", "transport_ms",
                                                 "mask_transport_ms", "queue_ms")}
    return {"render": mean["render_ms"], "physics": mean["physics_ms"], "policy": mean["policy_ms"],
            "mask": mean["mask_ms"] - mean["mask_transport_ms"],
            "transport": mean["transport_ms"] + mean["mask_transport_ms"], "queue": mean["queue_ms"]}


def format_budget(budget: dict[str, float] | None) -> str:
    return "-" if budget is None else " / ".join(f"{budget[k]:.1f}" for k in BUDGET)


def _per_step_mean(rows: list[dict], key: str) -> float:
    """Step-weighted mean of a per-episode mean timing."""
    steps = sum(r["steps"] for r in rows)
    return sum(r["timings_ms"].get(key, 0.0) * r["steps"] for r in rows) / max(steps, 1)


def summarise(results: list[tuple[TrialSpec, dict]]) -> list[CellSummary]:
    cells: dict[tuple, list[dict]] = defaultdict(list)
    for spec, res in results:
        cells[spec.cell].append(res)
    out = []
    for cell, rows in sorted(cells.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        n = len(rows)
        steps = sum(r["steps"] for r in rows)
        per_step = {k: _per_step_mean(rows, k) for k in ("policy_ms", "mask_ms", "env_ms")}
        out.append(
            CellSummary(
                *cell,
                any_step=wilson(sum(r["success_any"] for r in rows), n),
                final_step=wilson(sum(r["success_final"] for r in rows), n),
                mask_failure_rate=sum(r["mask_failures"] for r in rows) / max(steps, 1),
                pcd_fallback=fallback_rate(rows),
                budget=step_budget(rows),
                policy_ms=per_step["policy_ms"],
                step_ms=sum(per_step.values()),
            )
        )
    return out


def decoder_knobs(c) -> str:
    """A cell's decoder preset and the knobs set on it, in a few characters ("-" for the plain default)."""
    parts = [] if c.decoder_preset == "default" else [
        c.decoder_preset if c.preset_version else f"{c.decoder_preset}-v1 (old arithmetic)"]
    for name, short in (("plausibility", "plaus"), ("keep_threshold", "keep"), ("bandwidth_factor", "bw"),
                        ("contrast_dims", "dims"), ("pcd_steps", "steps"), ("gripper_phase", "grip")):
        v = getattr(c, name)
        if v is not None:
            text = f"[{v[0]},{v[1]})" if name == "pcd_steps" else f"{v:g}" if isinstance(v, float) else str(v)
            parts.append(f"{short}={text}")
    return " ".join(parts) or "-"


def _knob(c: CellSummary) -> str:
    return {"base": "-", "pcd": f"{c.alpha:g}"}.get(c.method, f"w={c.cfg_weight:g} k={c.cfg_start}")


def format_table(cells: list[CellSummary]) -> str:
    from tabulate import tabulate

    rows = [
        [
            c.task,
            c.shift,
            c.policy,
            c.method,
            _knob(c),
            c.annotator or "-",
            c.tracker or "-",
            c.inpainter or "-",
            "-" if c.method == "base" else f"{c.beta:g}",
            c.strategy or "-",
            decoder_knobs(c),
            str(c.any_step),
            str(c.final_step),
            f"{100 * c.mask_failure_rate:.1f}%",
            "-" if c.pcd_fallback is None else f"{100 * c.pcd_fallback:.1f}%",
            f"{c.policy_ms:.1f}",
            f"{c.step_ms:.1f}",
            format_budget(c.budget),
        ]
        for c in cells
    ]
    headers = [
        "task",
        "shift",
        "policy",
        "method",
        "alpha / cfg",
        "annotator",
        "tracker",
        "inpaint",
        "beta",
        "strategy",
        "decoder",
        "success any-step (95% Wilson CI)",
        "success final-step (95% CI)",
        "mask fail",
        "PCD fallback",
        "policy ms",
        "step ms",
        "ms: render / physics / policy / mask / transport / queue",
    ]
    return tabulate(rows, headers=headers, tablefmt="github")


def reading(results: list[tuple[TrialSpec, dict]]) -> str:
    """One line under a sweep's table: each PCD / CFG cell against the base on the seeds they share
    (any-step success, episodes won and lost, exact McNemar p), and what that many pairs can tell."""
    base = {(s.task, s.shift, s.policy, s.seed): r["success_any"] for s, r in results if s.method == "base"}
    cells: dict[tuple, list[tuple[bool, bool]]] = defaultdict(list)
    for s, r in results:
        key = (s.task, s.shift, s.policy, s.seed)
        if s.method != "base" and key in base:
            cells[s.cell].append((bool(base[key]), bool(r["success_any"])))
    if not cells:
        return "Reading: no cell has base trials on the same seeds to compare with."
    parts, significant = [], 0
    for cell, pairs in sorted(cells.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        spec = next(s for s, _ in results if s.cell == cell)
        d, p = paired_difference(pairs), mcnemar_p(pairs)
        significant += p < 0.05
        what = " ".join(x for x in (
            f"{spec.method} alpha {spec.alpha:g}" if spec.method == "pcd" else spec.method,
            spec.annotator if spec.annotator not in (None, "gt") else "",
            spec.strategy if spec.strategy not in (None, "all") else "",
            "" if decoder_knobs(spec) == "-" else decoder_knobs(spec)) if x)
        parts.append(f"{what} {100 * d.diff:+.0f} pts (won {d.c}, lost {d.b} of {d.n} pairs, p {p:.2g})")
    verdict = (f"{significant} of {len(cells)} significant at p < 0.05 before any correction"
               if significant else f"none significant at p < 0.05 with {min(len(p) for p in cells.values())} pairs")
    return (f"Reading (vs base, same seeds): {'; '.join(parts)}; {verdict}. "
            "What PCD does to policies like these, measured on hundreds of seeds, and why: RESULTS.md.")
