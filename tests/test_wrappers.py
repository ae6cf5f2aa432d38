"""Frame stacking, the planning styles, action repeat and the end at the release."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.release import ReleaseEnd
from tennis2d.envs.single import MAX_EPISODE_STEPS, Tennis2DEnv
from tennis2d.envs.wrappers import (
    STYLES,
    ActionRepeat,
    FrameStack,
    PlanningStyle,
    RallyFrameStack,
)
from tennis2d.experiments.config import RunConfig
from tennis2d.experiments.stack import make_env
from tennis2d.policies import HeuristicPolicy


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


def test_action_repeat_holds_each_action_for_k_control_steps():
    """An episode played through ActionRepeat(k) is the plain episode with each action given k
    times: the same observations every k steps, the rewards summed, the same ending."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (MAX_EPISODE_STEPS, 2)).astype(np.float32)
    plain = gym.wrappers.TimeLimit(Tennis2DEnv("serve"), MAX_EPISODE_STEPS)
    held = ActionRepeat(gym.wrappers.TimeLimit(Tennis2DEnv("serve"), MAX_EPISODE_STEPS), 3)
    plain.reset(seed=4)
    held.reset(seed=4)
    agent_steps, plain_steps, done = 0, 0, False
    while not done:
        action = actions[agent_steps]
        obs, reward, terminated, truncated, info = held.step(action)
        agent_steps += 1
        rewards = 0.0
        for _ in range(3):
            p_obs, p_reward, p_term, p_trunc, p_info = plain.step(action)
            plain_steps += 1
            rewards += p_reward
            if p_term or p_trunc:
                break
        assert np.array_equal(obs, p_obs) and (terminated, truncated) == (p_term, p_trunc)
        assert reward == rewards
        done = terminated or truncated
    assert info["outcome"] == p_info["outcome"] and info["landing_x"] == p_info["landing_x"]
    assert agent_steps == -(-plain_steps // 3) and agent_steps < plain_steps
    for bad in (0, 2.0, True):
        with pytest.raises(ValueError, match="action_repeat must be"):
            ActionRepeat(plain, bad)


def test_action_repeat_sums_the_rewards_and_the_run_config_builds_it():
    cfg = RunConfig.from_dict({"task": "serve", "action_repeat": 2})
    assert cfg.to_dict()["action_repeat"] == 2
    assert "action_repeat" not in RunConfig.from_dict({"task": "serve"}).to_dict()  # old runs
    env = make_env(cfg)
    assert isinstance(env.env, ActionRepeat) and env.env.k == 2
    # The landing's reward, paid on one control step, reaches the agent whole (this serve,
    # full torque and force throughout, lands).
    plain = make_env(RunConfig.from_dict({"task": "serve"}))
    for e in (env, plain):
        e.reset(seed=0)
    returns = []
    for e in (env, plain):
        total, done = 0.0, False
        while not done:
            _, reward, terminated, truncated, _ = e.step(np.array([1.0, 1.0], np.float32))
            total += reward
            done = terminated or truncated
        returns.append(total)
    assert returns[0] == pytest.approx(returns[1]) and returns[1] > 0


def _heuristic_actions(task: str, seed: int) -> list[np.ndarray]:
    """The oracle's actions in one episode; on odd seeds with noise, so that some miss."""
    env = Tennis2DEnv(task, distance_scale=100.0)
    policy = HeuristicPolicy(env, seed=seed)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = []
    for _ in range(MAX_EPISODE_STEPS):
        action = policy(obs)
        if seed % 2:
            action = np.clip(action + rng.normal(0.0, 0.3, 2), -1, 1).astype(np.float32)
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    return actions


def _play(env: gym.Env, seed: int, actions: list[np.ndarray]) -> tuple[float, int, dict]:
    env.reset(seed=seed)
    total = 0.0
    for steps, action in enumerate(actions, 1):
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            return total, steps, {**info, "terminated": terminated, "truncated": truncated}
    raise AssertionError("the episode did not end")


@pytest.mark.parametrize(("task", "seeds"), [("serve", (0, 1, 2, 3)), ("smash", (0, 3))])
def test_release_end_pays_what_the_landing_would_and_only_skips_the_free_flight(task, seeds):
    released = 0
    for seed in seeds:
        actions = _heuristic_actions(task, seed)
        plain = gym.wrappers.TimeLimit(Tennis2DEnv(task, distance_scale=100.0), MAX_EPISODE_STEPS)
        ends = ReleaseEnd(Tennis2DEnv(task, distance_scale=100.0))
        wrapped = gym.wrappers.TimeLimit(ends, MAX_EPISODE_STEPS)
        p_return, p_steps, p_info = _play(plain, seed, actions)
        w_return, w_steps, w_info = _play(wrapped, seed, actions)
        assert w_return == p_return
        for key in ("landing_x", "success", "outcome", "hits", "ever_net_pass"):
            assert w_info[key] == p_info[key], (task, seed, key)
        if "released_after" in w_info:  # the copy played exactly the steps the world did
            released += 1
            assert w_info["terminated"] and w_steps + w_info["released_after"] == p_steps
        else:
            assert w_steps == p_steps
    # The oracle's own (even-seed) episodes hit the ball, and every episode that hits and
    # lands is cut short; the noisy ones may not hit.
    assert released >= len(seeds) // 2


def test_release_end_respects_the_time_limit_and_refuses_what_it_cannot_copy():
    for seed in (0, 2, 4, 6):  # an oracle serve that lands (nearly all do)
        actions = _heuristic_actions("serve", seed)
        _, p_steps, p_info = _play(Tennis2DEnv("serve", distance_scale=100.0), seed, actions)
        if p_info["outcome"] == "landed":
            break
    assert p_info["outcome"] == "landed"
    # A limit one step short of the landing: nothing is released, the limit cuts the episode.
    limit = p_steps - 1
    env = gym.wrappers.TimeLimit(ReleaseEnd(Tennis2DEnv("serve", distance_scale=100.0), limit),
                                 limit)  # fmt: skip
    total, steps, info = _play(env, seed, actions)
    assert (total, steps, info["truncated"]) == (0.0, limit, True)
    assert "released_after" not in info
    with pytest.raises(ValueError, match="fixed within an episode"):
        ReleaseEnd(Tennis2DEnv("serve", dynamics="gusts"))
    with pytest.raises(ValueError, match="single-agent task"):
        ReleaseEnd(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="max_steps"):
        ReleaseEnd(Tennis2DEnv("serve"), 0)


def test_release_end_is_in_the_training_stack_only():
    cfg = RunConfig.from_dict({"task": "serve", "algo": "sac", "release_end": True})
    assert cfg.to_dict()["release_end"] is True
    assert "release_end" not in RunConfig.from_dict({"task": "serve"}).to_dict()

    def wrappers(env):
        names = []
        while hasattr(env, "env"):
            names.append(type(env).__name__)
            env = env.env
        return names

    assert "ReleaseEnd" in wrappers(make_env(cfg, training=True))
    assert "ReleaseEnd" not in wrappers(make_env(cfg))  # evaluations play the unchanged task
    with pytest.raises(ValueError, match="not the rally"):
        RunConfig.from_dict({"task": "rally", "release_end": True})
    with pytest.raises(ValueError, match="true or false"):
        RunConfig.from_dict({"task": "serve", "release_end": "yes"})
