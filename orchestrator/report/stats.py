"""The statistics every table uses: Wilson intervals, the exact McNemar test, Newcombe's paired difference
and Holm's adjustment. scipy's binomtest supplies the binomial parts (0.7 s to import: `pcd sweep` loads it
while Ray starts, sweep.py)."""

from __future__ import annotations

from dataclasses import dataclass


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
    from scipy.stats import binomtest  # lazy: scipy.stats (seconds to import), only where the test runs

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
