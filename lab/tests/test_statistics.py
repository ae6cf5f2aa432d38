"""Statistics over seeds (rliable): the IQM and its interval, the probability of improvement,
and their cache."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tennis2d_lab.experiments.statistics import improvement, over_seeds

REPS = 500  # enough for the properties below; reports use statistics.REPS


def test_over_seeds_gives_the_mean_the_ddof_1_std_and_the_iqm_inside_its_interval():
    values = [10.0, 12.0, 13.0, 15.0, 16.0, 18.0, 40.0, 1.0]
    s = over_seeds(values, reps=REPS)
    assert s.n == 8
    assert s.mean == pytest.approx(np.mean(values))
    assert s.std == pytest.approx(np.std(values, ddof=1))
    assert s.iqm == pytest.approx(np.mean(sorted(values)[2:6]))  # the middle half
    assert s.low <= s.iqm <= s.high
    assert s.high - s.low < max(values) - min(values)  # the outliers do not set the interval
    assert over_seeds(values, reps=REPS) == s  # seeded: a rebuilt report says the same
    np.random.seed(3)
    expected = np.random.rand()
    np.random.seed(3)
    over_seeds(values, reps=REPS)
    assert np.random.rand() == expected  # the caller's global NumPy stream is left alone


def test_one_seed_has_no_std_and_no_interval():
    s = over_seeds([42.0], reps=REPS)
    assert (s.n, s.std, s.iqm, s.low, s.high) == (1, None, 42.0, 42.0, 42.0)


@pytest.mark.parametrize("bad", [[], [1.0, float("nan")], [float("inf")]])
def test_bad_scores_are_refused(bad):
    with pytest.raises(ValueError, match="over_seeds"):
        over_seeds(bad)


def test_probability_of_improvement_reads_how_far_apart_two_rows_are():
    better, worse = [95.0, 94.0, 96.0, 93.0], [40.0, 30.0, 35.0, 20.0, 50.0]
    p = improvement(better, worse, reps=REPS)
    assert (p.probability, p.low, p.high, p.n_x, p.n_y) == (1.0, 1.0, 1.0, 4, 5)
    same = improvement([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], reps=REPS)
    assert same.probability == pytest.approx(0.5)  # ties count half
    assert same.low < 0.5 < same.high
    # Overlapping rows: a probability between, with an interval around it.
    mixed = improvement([5.0, 7.0, 9.0, 11.0], [4.0, 6.0, 8.0, 10.0], reps=REPS)
    assert mixed.probability == pytest.approx(10 / 16)
    assert mixed.low <= mixed.probability <= mixed.high


def test_the_cache_gives_back_what_was_computed_and_keeps_only_what_a_report_used(
    tmp_path, monkeypatch
):
    from tennis2d_lab.experiments import statistics

    path = tmp_path / "statistics-cache.json"
    cache = statistics.StatisticsCache.load(path)  # no file yet: empty
    first = over_seeds([1.0, 2.0, 5.0], reps=REPS, cache=cache)
    p = improvement([3.0, 4.0], [1.0, 2.0], reps=REPS, cache=cache)
    over_seeds([9.0, 9.5], reps=REPS, cache=cache)
    cache.save()

    def no_bootstrap(*_args):
        raise AssertionError("a cached statistic was computed again")

    monkeypatch.setattr(statistics, "_over_seeds", no_bootstrap)
    monkeypatch.setattr(statistics, "_improvement", no_bootstrap)
    again = statistics.StatisticsCache.load(path)
    assert over_seeds([1.0, 2.0, 5.0], reps=REPS, cache=again) == first
    assert improvement([3.0, 4.0], [1.0, 2.0], reps=REPS, cache=again) == p
    again.save()
    assert len(json.loads(path.read_text())) == 2  # the unused [9, 9.5] entry is gone
    with pytest.raises(AssertionError, match="computed again"):  # other inputs: computed
        over_seeds([1.0, 2.0, 6.0], reps=REPS, cache=again)
    path.write_text("{not json")  # a damaged cache is recomputed, not trusted
    assert statistics.StatisticsCache.load(path).get(next(iter(again.used))) is None
