"""One swing per return (tennis2d.envs.swing): the rally's turns (RallySwings)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.swing import LATEST_SWING, RallySwings


def _swings() -> RallySwings:
    return RallySwings(RallyEnv(mirror=True))


def test_action_maps_onto_the_oracle_search_box():
    env = _swings()
    court = env.base.court
    low = env.swing(-np.ones(6))
    high = env.swing(np.ones(6))
    assert (low.x_ready, high.x_ready) == court.left_range
    assert low.angle_ready == pytest.approx(-court.angle_limit)
    assert high.angle_ready == pytest.approx(court.angle_limit)
    assert (low.t_swing, high.t_swing) == (0, LATEST_SWING)
    assert (low.direction, high.direction) == (-1, 1)
    assert (low.torque, high.torque) == pytest.approx((0.3, 1.0))
    assert (low.force, high.force) == (-1.0, 1.0)
    mid = env.swing(np.zeros(6))
    assert mid.x_ready == pytest.approx(sum(court.left_range) / 2)
    assert mid.t_swing == round(LATEST_SWING / 2)


@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros((2, 3)), [0, 0, math.nan, 0, 0, 0]])
def test_bad_action_is_refused_and_the_rally_goes_on(bad):
    env = _swings()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(bad)
    obs, reward, terminated, truncated, info = env.step(np.zeros(6))  # still playable
    assert obs.shape == env.observation_space.shape


def test_needs_a_mirrored_rally():
    with pytest.raises(ValueError, match="mirror"):
        RallySwings(RallyEnv())


def test_turns_alternate_and_the_return_counts_the_returns():
    """Over random rallies: a rewarded turn passes the ball to the other racket, and the
    rally's hits count the turns that ended in play (rewarded or not)."""
    env = _swings()
    rng = np.random.default_rng(0)
    rewarded_total = hits_total = 0
    for seed in range(60):
        obs, info = env.reset(seed=seed)
        mover = info["mover"]
        assert mover == 1 - env.base.task.server  # the serve is a lob: the receiver plays first
        total, unrewarded_turns = 0.0, 0
        while True:
            assert obs.shape == env.observation_space.shape
            obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 6))
            assert info["control_steps"] >= 1
            total += reward
            if terminated or truncated:
                break
            if reward == 1.0:
                assert info["mover"] == 1 - mover
            else:
                # A return that will not land over the net, or the other racket's touch of a
                # ball the mover missed: either way a turn without reward.
                unrewarded_turns += 1
            mover = info["mover"]
        # Every turn that ended in play was a return; the last turn may hold one more.
        assert info["hits"] - (total + unrewarded_turns) in (0, 1)
        rewarded_total += total
        hits_total += info["hits"]
    # Random swings touch the serve now and then (about 1 in 3), and few of those touches
    # would land over the net.
    assert 0 < rewarded_total < hits_total


def test_a_swing_replays_exactly():
    """The same seed and swings give the same rally: the turns are deterministic."""

    def rally(seed: int) -> list[tuple]:
        env = _swings()
        rng = np.random.default_rng(5)
        obs, _ = env.reset(seed=seed)
        out = [tuple(obs)]
        for _ in range(4):
            obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 6))
            out.append((*obs, reward, info["control_steps"]))
            if terminated or truncated:
                break
        return out

    assert rally(3) == rally(3)


def test_action_of_inverts_swing():
    env = _swings()
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, 6)
        plan = env.swing(a)
        again = env.swing(env.action_of(plan))
        assert again.t_swing == plan.t_swing and again.direction == plan.direction
        for name in ("x_ready", "angle_ready", "torque", "force"):
            assert getattr(again, name) == pytest.approx(getattr(plan, name), abs=1e-4)


def test_a_recording_has_a_frame_per_control_step(tmp_path):
    from tennis2d.video import record_episode

    env = RallySwings(RallyEnv(mirror=True, max_cycles=60, render_mode="rgb_array"))
    rng = np.random.default_rng(0)
    out = record_episode(env, lambda obs: rng.uniform(-1, 1, 6), tmp_path / "r.gif", scale=4)
    steps = env.base.elapsed_steps
    assert out["frames"] == 1 + steps + 8  # the reset, every control step, the held outcome
