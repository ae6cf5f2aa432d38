"""Frame stacking and the planning styles."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.single import MAX_EPISODE_STEPS, Tennis2DEnv
from tennis2d.envs.wrappers import (
    STYLES,
    FrameStack,
    PlanningStyle,
    RallyFrameStack,
)


def _stack(task="counter", style="fe", n=4):
    env = gym.wrappers.TimeLimit(Tennis2DEnv(task), MAX_EPISODE_STEPS)
    return FrameStack(PlanningStyle(env, style), n)


def test_frame_stack_is_newest_first_and_padded_at_reset():
    env = _stack(n=4)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (40,) and env.observation_space.contains(obs)
    frames = obs.reshape(4, 10)
    assert np.all(frames == frames[0])  # the missing history is the first observation
    raw = [frames[0]]
    for _ in range(5):
        obs, *_ = env.step(np.zeros(2, np.float32))
        raw.insert(0, obs.reshape(4, 10)[0])
    assert np.array_equal(obs.reshape(4, 10), np.array(raw[:4]))


@pytest.mark.parametrize("style", sorted(STYLES))
def test_every_style_passes_gymnasiums_checker(style):
    check_env(_stack("smash", style), skip_render_check=True)


def test_half_episode_starts_once_the_ball_is_over_the_net():
    env = PlanningStyle(gym.wrappers.TimeLimit(Tennis2DEnv("counter"), 150), "he")
    base = env.unwrapped
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        if env._pending is None:
            assert base.physics.ball_values()[0] < base.court.net_x
            assert obs[0] < 0  # the observation's ball x: left of the net
    serve = PlanningStyle(Tennis2DEnv("serve"), "he")
    obs, _ = serve.reset(seed=0)
    assert serve.unwrapped._steps == 0  # in Serve the ball starts on the agent's side


def _repeat(task, seed, action, skip_until_left):
    env = gym.wrappers.TimeLimit(Tennis2DEnv(task), 150)
    env.reset(seed=seed)
    total, steps, done = 0.0, 0, False
    base = env.unwrapped
    while not done:
        a = action
        if skip_until_left and base.physics.ball_values()[0] >= base.court.net_x:
            a = np.zeros(2, np.float32)
        else:
            skip_until_left = False
        _, r, te, tr, info = env.step(a)
        total, steps, done = total + r, steps + 1, te or tr
    return total, steps, info


@pytest.mark.parametrize("style", ["sfe", "she"])
def test_single_step_styles_are_bandits_repeating_one_action(style):
    action = np.array([0.6, 0.3], np.float32)
    for seed in range(5):
        env = PlanningStyle(gym.wrappers.TimeLimit(Tennis2DEnv("smash"), 150), style)
        env.reset(seed=seed)
        _, reward, terminated, truncated, info = env.step(action)
        assert terminated and not truncated  # one step is the whole episode
        total, steps, ref = _repeat("smash", seed, action, skip_until_left=style == "she")
        assert reward == pytest.approx(total)
        assert env.unwrapped._steps == steps
        assert info["outcome"] == ref["outcome"] and info["hits"] == ref["hits"]


def test_half_episode_action_sequence_matches_a_manual_replay():
    action = np.array([-0.5, 0.8], np.float32)
    env = PlanningStyle(gym.wrappers.TimeLimit(Tennis2DEnv("counter"), 150), "he")
    env.reset(seed=3)
    total, done = 0.0, False
    while not done:
        _, r, te, tr, info = env.step(action)
        total, done = total + r, te or tr
    ref_total, ref_steps, ref = _repeat("counter", 3, action, skip_until_left=True)
    assert total == pytest.approx(ref_total) and env.unwrapped._steps == ref_steps
    assert info["outcome"] == ref["outcome"]


def test_unknown_style_is_refused():
    with pytest.raises(ValueError, match="unknown planning style"):
        PlanningStyle(Tennis2DEnv("serve"), "full")


def test_rally_frame_stack_passes_pettingzoos_api_test():
    env = RallyFrameStack(RallyEnv(max_cycles=200), 4)
    parallel_api_test(env, num_cycles=300)
    obs, _ = env.reset(seed=0)
    assert all(o.shape == (52,) for o in obs.values())
    assert env.observation_space("player_0").shape == (52,)
