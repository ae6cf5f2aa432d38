"""The goal-conditioned form of the single-agent tasks, for SB3's HerReplayBuffer."""

import warnings

import gymnasium as gym
import numpy as np
import pytest

import tennis2d  # noqa: F401  (registers the ids)
from tennis2d.envs.goal import TargetGoalEnv
from tennis2d.envs.single import TARGET_INDEX, Tennis2DEnv
from tennis2d.policies import RandomPolicy


def test_sb3_check_env_is_clean():
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(TargetGoalEnv("counter"), warn=True)
    assert [str(w.message) for w in caught] == []


def test_goal_ids_are_registered_with_the_time_limit():
    env = gym.make("Tennis2D/ServeGoal-v1", distance_scale=100.0)
    assert env.spec.max_episode_steps == 150
    assert isinstance(env.unwrapped, TargetGoalEnv)
    assert env.unwrapped.task_env.task.distance_scale == 100.0


def _record(task: str, episodes: int):
    """The goal env and the plain env, same seeds and actions: (goal steps, plain rewards)."""
    goal_env, plain = TargetGoalEnv(task), Tennis2DEnv(task)
    policy = RandomPolicy(plain.action_space, seed=3)
    steps, plain_rewards = [], []
    for seed in range(episodes):
        g_obs, _ = goal_env.reset(seed=seed)
        p_obs, _ = plain.reset(seed=seed)
        done = False
        while not done:
            assert np.array_equal(g_obs["observation"], np.delete(p_obs, TARGET_INDEX))
            assert g_obs["desired_goal"][0] == p_obs[TARGET_INDEX]
            action = policy(p_obs)
            g_obs, g_reward, term, trunc, info = goal_env.step(action)
            p_obs, p_reward, p_term, p_trunc, _ = plain.step(action)
            assert (term, trunc) == (p_term, p_trunc)
            steps.append((g_obs["achieved_goal"], g_obs["desired_goal"], g_reward, info))
            plain_rewards.append(p_reward)
            done = term or len(steps) > 10_000
    return goal_env, steps, np.array(plain_rewards)


def test_compute_reward_gives_the_envs_rewards_on_recorded_episodes():
    env, steps, plain = _record("serve", 40)
    achieved = np.stack([s[0] for s in steps])
    desired = np.stack([s[1] for s in steps])
    rewards = np.array([s[2] for s in steps])
    landed = achieved[:, 1] == 1.0
    assert 5 <= landed.sum() < len(steps)  # both kinds of step are tested
    assert np.array_equal(landed, np.array([s[3]["landing_x"] is not None for s in steps]))
    # Vectorised equals step by step, exactly; equals the task env's float64 reward to rounding.
    batch = env.compute_reward(achieved, desired, np.array([s[3] for s in steps]))
    assert batch.shape == (len(steps),) and np.array_equal(batch, rewards)
    np.testing.assert_allclose(rewards, plain, rtol=0, atol=1e-6)
    assert np.all(rewards[~landed] == 0.0) and np.all(plain[landed] > 0.0)
    # A landing relabeled as its own target is paid the reward's maximum (RBF: 1).
    relabeled = env.compute_reward(achieved[landed], achieved[landed], None)
    np.testing.assert_allclose(relabeled, 1.0, atol=1e-12)


def test_compute_reward_refuses_goals_without_the_flag():
    env = TargetGoalEnv("serve")
    with pytest.raises(ValueError, match="last axis of 2"):
        env.compute_reward(np.zeros(3), np.zeros(3), None)


def test_sb3_td3_with_her_trains_on_counter():
    from stable_baselines3 import TD3, HerReplayBuffer

    env = gym.make("Tennis2D/CounterGoal-v1", distance_scale=100.0)
    model = TD3(
        "MultiInputPolicy", env, learning_starts=200, batch_size=64, seed=0,
        policy_kwargs={"net_arch": [64, 64]},
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "final"},
    )  # fmt: skip
    model.learn(total_timesteps=1_000)
    buffer = model.replay_buffer
    assert buffer.size() * buffer.n_envs == 1_000
    # Relabeled samples carry the rewards compute_reward gives their goals.
    batch = buffer.sample(512, env=model.get_vec_normalize_env())
    goal_env = env.unwrapped
    achieved = batch.next_observations["achieved_goal"].numpy()
    desired = batch.observations["desired_goal"].numpy()
    expected = goal_env.compute_reward(achieved, desired, None)
    np.testing.assert_allclose(batch.rewards.numpy()[:, 0], expected, atol=1e-6)
    action = model.predict(env.reset(seed=0)[0], deterministic=True)[0]
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
