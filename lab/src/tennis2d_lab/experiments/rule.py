"""The verdicts' rule: an exact rank test on the per-seed values, with its error rate known.

A claim "row X beats row Y" is read on the two rows' per-seed values (one final evaluation per
training seed) by the **Wilcoxon–Mann–Whitney rank-sum test, exact**: under no difference
(every assignment of the pooled values to the two rows equally likely) the rank sum of X's
values has a known distribution, counted here over every assignment (a subset-sum count over
the pooled mid-ranks, so ties are exact too). Verdict:

* ``reproduced``: X's ranks are high, one-sided p ≤ 0.025;
* ``contradicted``: X's ranks are low, one-sided p ≤ 0.025 the other way;
* ``inconclusive``: neither;
* ``too few seeds``: with n and m seeds no assignment reaches p ≤ 0.025 (1 / C(n + m, n) >
  0.025, e.g. 3 against 3: 1/20), so the rule could never decide.

So the rule is a two-sided test at level 0.05: under no difference it gives a verdict other
than *inconclusive* at most 5 % of the time. :func:`false_verdict_rate` counts that rate
exactly for each (n, m) (for values without ties; ties only make the test more conservative).
Across a page of many comparisons :func:`holm` says which verdicts survive Holm's correction
at a family-wise 5 %, and the page states the expected number of false verdicts under no
difference anywhere (the sum of the rates).

A goal "row X beats the thesis's figure" (:func:`goal_test`) needs n ≥ 5 seeds: with the
thesis's own spread, Welch's t-test of our seeds against the thesis's mean and standard
deviation over its 5 seeds; without one, a one-sample t-test against the figure; one-sided at
0.025 each way (*met* / *short*), *inconclusive* otherwise, *too few seeds* under 5.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np

__all__ = [
    "ALPHA_ONE_SIDED",
    "GOAL_MIN_SEEDS",
    "RankTest",
    "decidable",
    "false_verdict_rate",
    "goal_test",
    "holm",
    "rank_test",
]

ALPHA_ONE_SIDED = 0.025  # each direction: a two-sided test at 0.05
GOAL_MIN_SEEDS = 5
THESIS_SEEDS = 5  # the thesis reports its best 5 runs (the author's utils.py l. 120-133)


@dataclass(frozen=True)
class RankTest:
    """The exact rank-sum test of X against Y: one-sided p-values each way, and the verdict."""

    n_x: int
    n_y: int
    p_greater: float  # P(X's rank sum at least as high as seen | no difference)
    p_less: float
    verdict: str


def decidable(n: int, m: int) -> bool:
    """Whether n against m seeds can ever give a verdict (the most extreme split reaches the
    level)."""
    return n >= 1 and m >= 1 and 1.0 / math.comb(n + m, n) <= ALPHA_ONE_SIDED


def _midranks(values: np.ndarray) -> np.ndarray:
    order = np.argsort(values, kind="mergesort")
    ranks = np.empty(len(values))
    sorted_values = values[order]
    i = 0
    while i < len(values):
        j = i
        while j + 1 < len(values) and sorted_values[j + 1] == sorted_values[i]:
            j += 1
        ranks[order[i : j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def _sum_distribution(doubled_ranks: tuple[int, ...], n: int) -> np.ndarray:
    """``ways[s]``: how many n-subsets of the pooled ranks (doubled, integers) sum to s."""
    top = sum(sorted(doubled_ranks)[-n:])
    ways = np.zeros((n + 1, top + 1))
    ways[0, 0] = 1.0
    for r in doubled_ranks:
        for k in range(n - 1, -1, -1):
            ways[k + 1, r:] += ways[k, : top + 1 - r]
    return ways[n]


def rank_test(x: Sequence[float], y: Sequence[float]) -> RankTest:
    """The exact rank-sum test of ``x`` (the row claimed better) against ``y``."""
    xs, ys = np.asarray(x, np.float64), np.asarray(y, np.float64)
    n, m = len(xs), len(ys)
    if n == 0 or m == 0 or not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys))):
        raise ValueError(f"rank_test needs finite values on both sides, got {x!r} and {y!r}")
    doubled = np.rint(2 * _midranks(np.concatenate([xs, ys]))).astype(int)
    ways = _sum_distribution(tuple(int(r) for r in doubled), n)
    total = ways.sum()
    seen = int(doubled[:n].sum())
    p_greater = float(ways[seen:].sum() / total)
    p_less = float(ways[: seen + 1].sum() / total)
    if not decidable(n, m):
        said = "too few seeds"
    elif p_greater <= ALPHA_ONE_SIDED:
        said = "reproduced"
    elif p_less <= ALPHA_ONE_SIDED:
        said = "contradicted"
    else:
        said = "inconclusive"
    return RankTest(n, m, p_greater, p_less, said)


@cache
def false_verdict_rate(n: int, m: int) -> float:
    """The exact probability that the rule says *reproduced* or *contradicted* when the two
    rows do not differ (values without ties: every split of the ranks 1 … n + m alike)."""
    if not decidable(n, m):
        return 0.0
    ways = _sum_distribution(tuple(2 * r for r in range(1, n + m + 1)), n)
    total = ways.sum()
    upper = np.cumsum(ways[::-1])[::-1] / total  # P(sum >= s)
    lower = np.cumsum(ways) / total  # P(sum <= s)
    present = ways > 0
    return float((ways[present & ((upper <= ALPHA_ONE_SIDED) | (lower <= ALPHA_ONE_SIDED))]).sum()
                 / total)  # fmt: skip


def holm(p_values: Sequence[float], family_alpha: float = 0.05) -> list[bool]:
    """Which of ``p_values`` (two-sided) Holm's step-down procedure rejects at a family-wise
    ``family_alpha``."""
    order = sorted(range(len(p_values)), key=lambda i: p_values[i])
    survives = [False] * len(p_values)
    for rank, i in enumerate(order):
        if p_values[i] > family_alpha / (len(p_values) - rank):
            break
        survives[i] = True
    return survives


def goal_test(values: Sequence[float], figure: float, figure_std: float | None = None,
              figure_n: int = THESIS_SEEDS) -> tuple[str, float, float]:  # fmt: skip
    """``(verdict, p of ours above, p of ours below)`` of a goal to beat ``figure`` (see the
    module docstring)."""
    from scipy import stats

    x = np.asarray(values, np.float64)
    if len(x) < GOAL_MIN_SEEDS:
        return "too few seeds", math.nan, math.nan
    mean, var = float(x.mean()), float(x.var(ddof=1))
    if figure_std is not None and figure_std > 0:
        se2_x, se2_t = var / len(x), figure_std**2 / figure_n
        se = math.sqrt(se2_x + se2_t)
        dof = (se2_x + se2_t) ** 2 / (se2_x**2 / (len(x) - 1) + se2_t**2 / (figure_n - 1))
    else:
        se, dof = math.sqrt(var / len(x)), len(x) - 1
    if se == 0:
        above = 0.0 if mean > figure else 1.0
        below = 0.0 if mean < figure else 1.0
    else:
        t = (mean - figure) / se
        above, below = float(stats.t.sf(t, dof)), float(stats.t.cdf(t, dof))
    said = (
        "met"
        if above <= ALPHA_ONE_SIDED
        else "short"
        if below <= ALPHA_ONE_SIDED
        else ("inconclusive")
    )
    return said, above, below
