"""Statistics of experiment results: intervals over batches and paired comparisons of agents.

Every agent of a run meets the same seeded goals (trial ``t`` of a size has one goal for
all agents), so two agents are compared *paired*, trial by trial:

* success, a yes/no per trial, by McNemar's test on the discordant pairs (the trials one
  agent succeeds on and the other fails): an exact two-sided binomial test of those
  counts against 1/2;
* F1, a ratio of counts summed over trials, by a paired bootstrap: the trials are
  resampled with replacement (the same indices for both agents) and the difference of
  the two F1 scores recomputed; the interval is the percentile interval.

:func:`mean_interval` is the t-interval of a metric's mean over batches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dialog.experiments.metrics import TrialRecord, f1_score, success, update_counts

__all__ = [
    "F1Difference",
    "McNemar",
    "PairedComparison",
    "bootstrap_f1_difference",
    "compare_agents",
    "mcnemar",
    "mean_interval",
]


@dataclass(frozen=True, slots=True)
class McNemar:
    """McNemar's exact test of paired yes/no outcomes.

    Attributes:
        only_a: pairs where the first succeeded and the second did not.
        only_b: pairs where the second succeeded and the first did not.
        p_value: two-sided exact binomial p-value of ``only_a`` among ``only_a + only_b`` at 1/2
            (1.0 when there is no discordant pair).
    """

    only_a: int
    only_b: int
    p_value: float


@dataclass(frozen=True, slots=True)
class F1Difference:
    """The F1 of the first agent minus the second's, with a paired bootstrap interval.

    Attributes:
        difference: F1(a) - F1(b) on all trials.
        low, high: the percentile interval of the bootstrap differences at ``level``.
        level: the interval's coverage (0.95).
        resamples: the bootstrap resamples drawn.
    """

    difference: float
    low: float
    high: float
    level: float
    resamples: int

    @property
    def significant(self) -> bool:
        """The interval excludes 0."""
        return self.low > 0.0 or self.high < 0.0


@dataclass(frozen=True, slots=True)
class PairedComparison:
    """Two agents on the same trials: success by McNemar, F1 by the bootstrap.

    Attributes:
        a, b: the agents' names.
        trials: the paired trials (same size and trial index for both).
        success_a, success_b: the success rates on those trials.
        success_test: McNemar's test of the successes.
        f1: the F1 difference and its interval.
    """

    a: str
    b: str
    trials: int
    success_a: float
    success_b: float
    success_test: McNemar
    f1: F1Difference


def mcnemar(a: Sequence[bool], b: Sequence[bool]) -> McNemar:
    """McNemar's exact test of the paired outcomes ``a[i]``, ``b[i]``.

    >>> t = mcnemar([True] * 10 + [False] * 2 + [True] * 5, [False] * 10 + [True] * 2 + [True] * 5)
    >>> (t.only_a, t.only_b, round(t.p_value, 5))
    (10, 2, 0.03857)
    """
    if len(a) != len(b):
        raise ValueError(f"paired outcomes need equal lengths, found {len(a)} and {len(b)}")
    only_a = sum(1 for x, y in zip(a, b) if x and not y)
    only_b = sum(1 for x, y in zip(a, b) if y and not x)
    n = only_a + only_b
    if n == 0:
        return McNemar(0, 0, 1.0)
    from scipy.stats import binomtest

    return McNemar(only_a, only_b, float(min(1.0, binomtest(only_a, n, 0.5).pvalue)))


def _f1(counts: np.ndarray) -> float:
    return f1_score(*counts)[2]


def bootstrap_f1_difference(
    counts_a: np.ndarray,
    counts_b: np.ndarray,
    *,
    resamples: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> F1Difference:
    """F1(a) - F1(b) with a paired percentile-bootstrap interval.

    ``counts_a`` and ``counts_b`` are ``(trials, 3)`` arrays of per-trial ``(TP, FP, FN)``, row ``i``
    of both being the same trial. The same resampled rows are used for both agents.
    """
    a = np.asarray(counts_a, dtype=float).reshape(-1, 3)
    b = np.asarray(counts_b, dtype=float).reshape(-1, 3)
    if a.shape != b.shape:
        raise ValueError(f"paired counts need equal shapes, found {a.shape} and {b.shape}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), found {level}")
    if resamples < 1:
        raise ValueError(f"resamples must be at least 1, found {resamples}")
    difference = _f1(a.sum(axis=0)) - _f1(b.sum(axis=0))
    n = a.shape[0]
    if n == 0:
        return F1Difference(difference, math.nan, math.nan, level, 0)
    rng = np.random.default_rng(seed)
    # Counts per resample: a multinomial draw of how often each trial is taken, times the counts.
    weights = rng.multinomial(n, np.full(n, 1.0 / n), size=resamples).astype(float)
    sums_a, sums_b = weights @ a, weights @ b

    def f1s(sums: np.ndarray) -> np.ndarray:
        tp, fp, fn = sums[:, 0], sums[:, 1], sums[:, 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            f1 = np.where(2 * tp + fp + fn > 0, 2 * tp / (2 * tp + fp + fn), 0.0)
        return f1

    diffs = f1s(sums_a) - f1s(sums_b)
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(diffs, [tail, 1.0 - tail])
    return F1Difference(float(difference), float(low), float(high), level, resamples)


def mean_interval(values: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """``(mean, half width)`` of the t-interval of the mean of ``values`` (NaNs left out).

    The half width is NaN with fewer than two values.

    >>> m, h = mean_interval([1.0, 2.0, 3.0])
    >>> (m, round(h, 4))
    (2.0, 2.4841)
    """
    x = np.asarray([v for v in values if not math.isnan(v)], dtype=float)
    if x.size == 0:
        return math.nan, math.nan
    if x.size == 1:
        return float(x[0]), math.nan
    from scipy.stats import t

    half = float(t.ppf(0.5 + level / 2.0, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return float(x.mean()), half


def compare_agents(
    records: Sequence[TrialRecord],
    a: str,
    b: str,
    *,
    resamples: int = 2000,
    seed: int = 0,
) -> PairedComparison:
    """Agent ``a`` against agent ``b`` on the trials both ran (paired by size and trial index).

    Raises:
        ValueError: the two agents share no trial.
    """
    by: dict[str, dict[tuple[int, int, int], TrialRecord]] = {a: {}, b: {}}
    for r in records:
        if r.agent in by:
            by[r.agent][(r.n_items, r.n_recipients, r.trial)] = r
    keys = sorted(set(by[a]) & set(by[b]))
    if not keys:
        raise ValueError(f"agents {a!r} and {b!r} share no trial")
    ra = [by[a][k] for k in keys]
    rb = [by[b][k] for k in keys]
    sa = [success(r) for r in ra]
    sb = [success(r) for r in rb]
    f1 = bootstrap_f1_difference(
        np.array([update_counts(r) for r in ra]), np.array([update_counts(r) for r in rb]), resamples=resamples, seed=seed
    )
    return PairedComparison(a, b, len(keys), float(np.mean(sa)), float(np.mean(sb)), mcnemar(sa, sb), f1)
