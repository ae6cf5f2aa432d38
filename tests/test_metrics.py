"""The evaluation's numbers: landing error, SR at tolerances, the best-model score."""

import numpy as np
import pytest

from tennis2d.envs import Tennis2DEnv
from tennis2d.metrics import (
    evaluate,
    landing_metrics,
    mean_interval,
    proportion_interval,
    target_bands,
)
from tennis2d_lab.experiments.table_spec import RLTable

# The reports these tests write read their statistics with fewer bootstrap resamples.


def test_landing_metrics_count_every_episode_and_quartile_the_landed_ones():
    m = landing_metrics([5.0, 15.0, 30.0, 50.0, 100.0], episodes=10)
    assert m["SR_10"] == 10.0 and m["SR_20"] == 20.0 and m["SR_40"] == 30.0
    assert m["SR_80"] == 40.0
    e = m["landing_error"]
    assert e == {"median": 30.0, "q25": 15.0, "q75": 50.0, "landed": 5}
    empty = landing_metrics([], episodes=4)
    assert empty["SR_80"] == 0.0 and empty["landing_error"]["median"] is None


def test_target_bands_split_episodes_by_the_targets_x():
    bands = target_bands(
        targets=[420.0, 480.0, 499.9, 650.0, 720.0],
        landings=[430.0, 440.0, None, 650.0, 700.0],
        successes=[True, False, False, True, True],
    )
    assert list(bands) == ["400-500", "600-700", "700-800"]
    near = bands["400-500"]
    assert near["episodes"] == 3 and near["SR"] == pytest.approx(100 / 3)
    assert near["median_error"] == 25.0  # |10| and |-40|; the episode that did not land is out
    assert near["bias"] == -15.0  # short on average
    assert bands["700-800"] == {"episodes": 1, "SR": 100.0, "median_error": 20.0, "bias": -20.0}


def test_the_sr_interval_is_wilsons_and_narrows_with_more_episodes():
    lo, hi = proportion_interval(50, 100)
    assert lo == pytest.approx(40.38, abs=0.01) and hi == pytest.approx(59.62, abs=0.01)
    lo0, hi0 = proportion_interval(0, 100)
    assert lo0 == 0.0 and 3.0 < hi0 < 4.0  # never a negative rate, nor a zero-width one
    lo_n, hi_n = proportion_interval(500, 1000)
    assert lo < lo_n < 50.0 < hi_n < hi


def test_the_mean_interval_covers_the_true_mean_about_as_often_as_it_says():
    rng = np.random.default_rng(7)
    # Skewed like a rally's hits: exponential with mean 10, 60 rallies per evaluation.
    covered = 0
    for _ in range(100):
        lo, hi = mean_interval(list(rng.exponential(10.0, size=60)))
        covered += lo <= 10.0 <= hi
    assert 85 <= covered <= 100
    values = [2.0, 9.0, 3.0, 40.0, 7.0]
    assert mean_interval(values) == mean_interval(values)  # its own fixed seed
    lo, hi = mean_interval(values)
    assert lo < float(np.mean(values)) < hi
    assert mean_interval([4.0, 4.0, 4.0]) == [4.0, 4.0]
    with pytest.raises(ValueError, match="no values"):
        mean_interval([])


def _table(**parts) -> RLTable:
    """A one-table spec for a report test: name and title "t", nothing fixed."""
    return RLTable(name="t", title="t", fixed={}, **parts)


def test_rows_that_pick_their_best_model_by_different_rules_cannot_share_a_score_axis():
    parts = {"protocol": "single", "groups": {"serve": {"task": "serve"}},
             "rows": {"thesis": {}, "ours": {"select_by": "SR"}},
             "labels": {"thesis": "AR-picked", "ours": "SR-picked"},
             "evaluations": ["in"], "metrics": ["SR"]}  # fmt: skip
    with pytest.raises(ValueError, match="curve 'score' would draw different metrics"):
        _table(**parts)
    assert _table(**parts, curve="SR").curve == "SR"  # SR is on every single-task curve
    same = {**parts, "rows": {"a": {"select_by": "SR"}, "b": {"select_by": "SR"}},
            "labels": {"a": "A", "b": "B"}}  # fmt: skip
    assert _table(**same).curve == "score"


def test_evaluation_landing_error_matches_the_episodes_it_played():
    env = Tennis2DEnv("serve")
    errors, successes = [], 0

    class Recorder:  # a fixed swing: lands somewhere, differently for each target
        def __call__(self, obs):
            return np.array([1.0, 0.6], dtype=np.float32)

    m = evaluate(Recorder(), env, 20, seed=0)
    for i in range(20):
        env.reset(seed=i)
        done = False
        while not done:
            _, _, term, trunc, info = env.step(np.array([1.0, 0.6], dtype=np.float32))
            done = term or trunc
        if info["landing_x"] is not None:
            errors.append(abs(info["landing_x"] - info["target_x"]))
        successes += info["success"]
    assert errors, "the fixed swing should land right of the net"
    assert m["landing_error"]["median"] == pytest.approx(float(np.median(errors)))
    assert m["SR"] == 100.0 * successes / 20
    # Success is touching the target: every success lies within 30 px, SR_20 ≤ SR ≤ SR_40.
    assert m["SR_20"] <= m["SR"] <= m["SR_40"]
    assert sum(b["episodes"] for b in m["by_target"].values()) == 20
    band_successes = sum(b["SR"] * b["episodes"] / 100 for b in m["by_target"].values())
    assert band_successes == pytest.approx(successes)


def test_target_slope_is_one_for_a_landing_that_follows_the_target_and_zero_for_a_blind_one():
    from tennis2d.metrics import target_slope

    targets = [450.0, 520.0, 600.0, 690.0, 750.0]
    assert target_slope(targets, [t + 12.0 for t in targets]) == pytest.approx(1.0)  # biased
    assert target_slope(targets, [600.0] * 5) == pytest.approx(0.0)  # goal-blind
    half = [600.0 + 0.5 * (t - 600.0) for t in targets]
    assert target_slope(targets, [*half[:4], None]) == pytest.approx(0.5)  # misses left out
    assert target_slope(targets, [None, None, None, None, 610.0]) is None
