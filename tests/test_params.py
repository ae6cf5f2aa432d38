"""The named parameter sets and the schedules."""

import numpy as np
import pytest

from tennis2d.params import NAMED_SETS, EpisodeDraw, Fixed, WindGusts, make_schedule, param_set
from tennis2d.physics import PhysicalParams

NOMINAL = PhysicalParams()


def _masses(name):
    return sorted({p.ball_mass for p in param_set(name)})


def _winds(name):
    return sorted({p.wind for p in param_set(name)})


def test_set_sizes_and_the_nominal_in_training():
    assert {k: len(v) for k, v in NAMED_SETS.items()} == {
        "nominal": 1, "training": 25, "interpolation": 4, "extrapolation": 16,
    }  # fmt: skip
    assert NOMINAL in param_set("training")
    for name in NAMED_SETS:
        assert len(set(param_set(name))) == len(param_set(name))  # no duplicates


def test_interpolation_lies_inside_the_training_grid_and_extrapolation_outside():
    tm, tw = _masses("training"), _winds("training")
    for p in param_set("interpolation"):
        assert tm[0] < p.ball_mass < tm[-1] and tw[0] < p.wind < tw[-1]
        assert p.ball_mass != NOMINAL.ball_mass and p.wind != 0.0
    assert sorted(np.sign(_winds("interpolation"))) == [-1.0, 1.0]
    em = _masses("extrapolation")
    assert (
        sum(m < NOMINAL.ball_mass for m in em) == 2 and sum(m > NOMINAL.ball_mass for m in em) == 2
    )
    assert all(m < tm[0] or m > tm[-1] for m in em)
    ew = _winds("extrapolation")
    assert all(abs(w) > max(abs(v) for v in tw) for w in ew)
    assert sum(w < 0 for w in ew) == 2 and sum(w > 0 for w in ew) == 2


def test_episode_draw_is_seeded_and_covers_the_set():
    s = EpisodeDraw("training")
    a = [s.reset(np.random.default_rng(3)) for _ in range(3)]
    assert a[0] == a[1] == a[2]
    rng = np.random.default_rng(0)
    drawn = {s.reset(rng) for _ in range(500)}
    assert drawn == set(param_set("training"))


def test_episode_draw_from_ranges():
    s = EpisodeDraw(ranges={"ball_mass": (0.03, 0.09), "wind": (-5, 5)})
    rng = np.random.default_rng(0)
    for _ in range(100):
        p = s.reset(rng)
        assert 0.03 <= p.ball_mass <= 0.09 and -5 <= p.wind <= 5
        assert p.drag == NOMINAL.drag
    with pytest.raises(ValueError, match="ball_mass must be"):
        EpisodeDraw(ranges={"ball_mass": (-1.0, 0.1)})
    with pytest.raises(ValueError, match="unknown physical parameter"):
        EpisodeDraw(ranges={"mass": (0.1, 0.2)})
    with pytest.raises(ValueError, match="low <= high"):
        EpisodeDraw(ranges={"wind": (3, -3)})


def test_wind_gusts_schedule():
    s = WindGusts("extrapolation", every=100)
    rng = np.random.default_rng(0)
    first = s.reset(rng)
    assert first.ball_mass == NOMINAL.ball_mass and first.wind in _winds("extrapolation")
    assert all(s.after_step(k, first, rng) is None for k in range(1, 100))
    assert s.after_step(100, first, rng) is not None
    with pytest.raises(ValueError, match="every must be a positive integer"):
        WindGusts(every=0)


def test_make_schedule_accepts_the_documented_forms():
    assert isinstance(make_schedule(None), Fixed)
    assert make_schedule("nominal").reset(np.random.default_rng()) == NOMINAL
    assert isinstance(make_schedule("extrapolation"), EpisodeDraw)
    assert isinstance(make_schedule("gusts"), WindGusts)
    assert make_schedule({"wind": 2.0}).reset(np.random.default_rng()) == NOMINAL.replace(wind=2.0)
    with pytest.raises(ValueError, match="unknown dynamics"):
        make_schedule("hurricane")
    with pytest.raises(ValueError, match="unknown parameter set"):
        param_set("tropical")
