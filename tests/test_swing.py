"""One swing per return (tennis2d.envs.swing): the rally's turns (RallySwings)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.swing import LATEST_SWING, RallySwings
from tennis2d.experiments.config import RunConfig
from tennis2d.experiments.stack import make_env
from tennis2d.metrics import evaluate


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


def test_run_config_and_evaluation():
    with pytest.raises(ValueError, match="self_play"):
        RunConfig.from_dict({"task": "rally", "style": "swing"})
    with pytest.raises(ValueError, match="unknown style 'swing' for task 'counter'"):
        RunConfig.from_dict({"task": "counter", "style": "swing"})
    with pytest.raises(ValueError, match="style"):
        RunConfig.from_dict({"task": "counter", "style": "swings"})
    cfg = RunConfig.from_dict({"task": "rally", "style": "swing", "self_play": True,
                               "algo": "sac", "max_cycles": 300})  # fmt: skip
    env = make_env(cfg)
    assert isinstance(env, RallySwings)
    assert env.observation_space.shape == (13 * cfg.frame_stack,)
    rng = np.random.default_rng(0)
    m = evaluate(lambda obs: rng.uniform(-1, 1, 6).astype(np.float32), env, 5, seed=0)
    assert m["episodes"] == 5 and len(m["hits"]) == 5
    assert m["min_hits"] <= m["average_hits"] <= m["max_hits"]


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


def test_a_swing_run_trains_evaluates_and_reloads(tmp_path):
    import torch

    from tennis2d.experiments import loading, rl
    from tennis2d.experiments.runner import Run

    agent = {"hidden": [16, 16], "batch_size": 4, "learning_starts": 4, "random_steps": 2}
    cfg = {"task": "rally", "style": "swing", "self_play": True, "algo": "sac", "episodes": 2,
           "eval_every": 1, "eval_episodes": 1, "final_eval_episodes": 2, "max_cycles": 80,
           "agent": agent}  # fmt: skip
    result = rl.execute(Run("r", cfg), tmp_path)
    m = result["evaluations"]["in"]
    assert m["episodes"] == 2 and m["min_hits"] <= m["average_hits"] <= m["max_hits"]
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert list(state["agents"]) == ["agent"]  # one learner for both rackets
    assert state["agents"]["agent"]["buffer"]["size"] > 0
    policy, _ = loading.load_run(tmp_path)
    env = make_env(loading.read_run_config(tmp_path))
    obs, _ = env.reset(seed=0)
    action = policy(obs)
    assert action.shape == (6,) and np.all(np.abs(action) <= 1)
