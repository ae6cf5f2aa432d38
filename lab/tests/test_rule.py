"""The verdicts' rule: the exact rank-sum test, its false-verdict rate at every (n, m) the
tables use (counted by brute force where that is small), Holm, and the goal test."""

import itertools
import math

import numpy as np
import pytest
from scipy.stats import mannwhitneyu

from tennis2d_lab.experiments.rule import (
    decidable,
    false_verdict_rate,
    goal_test,
    holm,
    rank_test,
)
from tennis2d_lab.experiments.specs import RL_PROFILES, SPECS

LEVEL = 0.05


def _brute_force_rate(n: int, m: int) -> float:
    """Every split of the ranks 1 ... n + m into the two rows, each equally likely under no
    difference: the share the rule gives a verdict on."""
    ranks = list(range(1, n + m + 1))
    decided = 0
    splits = list(itertools.combinations(ranks, n))
    for chosen in splits:
        rest = [r for r in ranks if r not in chosen]
        decided += rank_test(list(chosen), rest).verdict in ("reproduced", "contradicted")
    return decided / len(splits)


@pytest.mark.parametrize("n, m", [(3, 3), (4, 4), (5, 3), (3, 5), (5, 5), (2, 10), (6, 4)])
def test_the_false_verdict_rate_is_counted_exactly_and_is_at_most_the_level(n, m):
    rate = false_verdict_rate(n, m)
    assert rate == pytest.approx(_brute_force_rate(n, m), abs=1e-12)
    assert rate <= LEVEL


def test_every_seed_count_the_tables_compare_stays_within_the_level():
    counts = set()
    for spec in SPECS.values():
        profiles = getattr(spec, "profiles", None) or RL_PROFILES
        seeds = [p.get("seeds", 0) for kinds in profiles.values() for p in kinds.values()
                 if isinstance(p, dict)]  # fmt: skip
        counts |= {s for s in seeds if s}
    pairs = [(n, m) for n in counts | {3, 5, 10, 30} for m in counts | {3, 5, 10, 30}]
    assert all(false_verdict_rate(n, m) <= LEVEL for n, m in pairs)
    assert false_verdict_rate(30, 10) > 0.04  # large samples come close to the level


def test_three_seeds_against_three_can_never_decide():
    assert not decidable(3, 3) and decidable(4, 4) and decidable(5, 3)
    apart = rank_test([90.0, 91.0, 92.0], [10.0, 11.0, 12.0])
    assert apart.verdict == "too few seeds" and apart.p_greater == pytest.approx(1 / 20)
    assert rank_test([90.0, 91.0, 92.0, 93.0], [10.0, 11.0, 12.0, 13.0]).verdict == "reproduced"
    assert rank_test([1.0, 2.0, 3.0, 4.0], [10.0, 11.0, 12.0, 13.0]).verdict == "contradicted"


def test_the_p_values_are_mann_whitneys_and_ties_are_exact():
    rng = np.random.default_rng(2)
    for _ in range(20):
        x, y = rng.normal(size=5), rng.normal(size=7) + 0.5
        exact = mannwhitneyu(x, y, alternative="greater", method="exact").pvalue
        assert rank_test(x, y).p_greater == pytest.approx(exact)
    tied = rank_test([100.0] * 5, [100.0] * 4 + [99.0])
    # ties: every split of the pooled values counted; the rows are barely apart
    assert tied.verdict == "inconclusive" and tied.p_greater == pytest.approx(5 / 10)
    with pytest.raises(ValueError, match="finite"):
        rank_test([1.0, math.nan], [2.0])


def test_holm_rejects_step_down():
    assert holm([0.001, 0.04, 0.01, 0.2]) == [True, False, True, False]
    assert holm([0.03, 0.04]) == [False, False]  # 0.03 > 0.05 / 2: none rejected
    assert holm([0.02, 0.03]) == [True, True]  # 0.02 <= 0.05 / 2, then 0.03 <= 0.05
    assert holm([]) == []


def test_a_goal_needs_five_seeds_and_reads_the_thesis_spread():
    assert goal_test([99.0, 98.0, 97.0], 95.5, 1.4)[0] == "too few seeds"
    # Serve's held-out seeds against the thesis's 95.5 (1.4, its 5 seeds): not shown higher
    said, above, _ = goal_test([96.0, 97.0, 98.0, 95.6, 97.0], 95.5, 1.4)
    assert said == "inconclusive" and 0.025 < above < 0.2
    assert goal_test([60.0, 62.0, 61.0, 63.0, 59.0], 53.2, 3.5)[0] == "met"
    assert goal_test([7.0, 8.0, 7.5, 6.9, 8.3], 17.1, 5.6)[0] == "short"
    assert goal_test([112.0, 130.0, 91.0, 115.0, 100.0], 76.3)[0] == "met"  # no spread: 1-sample
