"""The thesis's DDPG as its author ran it: its action map, noise, losses, schedule and state, and
a run of it in the thesis preset."""

import math

import numpy as np
import pytest
import torch

from tennis2d_lab.agents import make_agent
from tennis2d_lab.agents.thesis_ddpg import ThesisDDPG
from tennis2d_lab.experiments import rl
from tennis2d_lab.experiments.runner import Run


def _agent(**config):
    return ThesisDDPG(8, 2, {"hidden": [32, 32], **config}, seed=3, device="cpu")


def test_the_policy_acts_as_two_sigmoids_minus_one():
    agent = _agent()
    obs = np.linspace(-1, 1, 8).astype(np.float32)
    with torch.no_grad():
        u = agent.actor.net(torch.as_tensor(obs).unsqueeze(0))[0].numpy()
    expected = 2 / (1 + np.exp(-u)) - 1
    assert np.allclose(agent.act(obs, explore=False), expected, atol=1e-6)


def test_exploration_pushes_towards_counter_clockwise_torque_and_rightward_force():
    # The author's OU mean 0.5 on (force, counter-clockwise torque), in [0, 1]: in our
    # (clockwise torque, force) order, towards (-1, +1).
    agent = _agent()
    obs = np.zeros(8, np.float32)
    agent.start_episode(0, 1000)
    plain = agent.act(obs, explore=False)
    explored = np.array([agent.act(obs) for _ in range(400)])
    shift = explored.mean(axis=0) - plain
    assert shift[0] < -0.3 and shift[1] > 0.3
    assert explored.min() >= -1 and explored.max() <= 1


def test_sigma_starts_each_episode_high_and_decays_over_the_runs_decisions():
    agent = _agent()
    obs = np.zeros(8, np.float32)
    agent.start_episode(0, 10)  # decays over 0.6 x 10 x 150 = 900 decisions
    assert agent.sigma == 0.8
    agent.steps = 450
    agent.act(obs)
    assert agent.sigma == pytest.approx(0.8 - 0.6 * 0.5)
    agent.start_episode(5, 10)
    assert agent.sigma == 0.8  # a new noise object per episode: its first draw uses 0.8
    agent.steps = 5000
    agent.act(obs)
    assert agent.sigma == pytest.approx(0.2)


def test_an_update_sums_the_huber_loss_and_the_learning_rates_warm_up():
    agent = _agent(batch_size=16, learning_starts=16)
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, 2)
        agent.observe(rng.normal(size=8), a, float(rng.uniform()), rng.normal(size=8),
                      bool(rng.random() < 0.3))  # fmt: skip
    assert agent.updates == 5
    assert agent.buffer.actions.min() >= 0 and agent.buffer.actions[:20].max() <= 1  # [0, 1]
    batch = agent._sample(16)
    assert len(torch.unique(batch.obs, dim=0)) == 16  # 16 distinct of the 20 stored
    obs, act, rew, nxt, done = batch
    with torch.no_grad():
        target = rew + (1 - done) * agent.critic_target(nxt, agent.actor_target(nxt))
        q = agent.critic(obs, act)
        d = (q - target).abs()
        huber = torch.where(d < 1, 0.5 * d**2, d - 0.5).sum()
        loss = torch.nn.functional.smooth_l1_loss(q, target, reduction="sum")
    assert math.isclose(float(loss), float(huber), rel_tol=1e-5)
    lrs = [g["lr"] for opt in (agent.actor_opt, agent.critic_opt) for g in opt.param_groups]
    assert lrs == pytest.approx([0.9e-4, 0.9e-4])
    agent.updates = 1000
    agent.update(batch)
    lrs = [g["lr"] for opt in (agent.actor_opt, agent.critic_opt) for g in opt.param_groups]
    assert lrs == pytest.approx([1e-4, 1e-4])


def test_its_state_round_trips_and_the_next_actions_are_the_same():
    agent = _agent(batch_size=8, learning_starts=8)
    rng = np.random.default_rng(1)
    agent.start_episode(0, 100)
    for _ in range(12):
        agent.observe(rng.normal(size=8), agent.act(rng.normal(size=8)), 0.5,
                      rng.normal(size=8), False)  # fmt: skip
    state = agent.state_dict()
    copy = make_agent("thesis_ddpg", 8, 2, {"hidden": [32, 32], "batch_size": 8,
                                            "learning_starts": 8}, seed=99)  # fmt: skip
    copy.load_state_dict(state)
    obs = rng.normal(size=8).astype(np.float32)
    assert np.array_equal(agent.act(obs), copy.act(obs))
    assert agent.sigma == copy.sigma and np.array_equal(agent.ou, copy.ou)


def test_a_thesis_run_trains_in_the_preset_and_refuses_our_options(tmp_path):
    config = {"task": "counter", "preset": "thesis", "algo": "thesis_ddpg", "episodes": 4,
              "eval_every": 2, "eval_episodes": 2, "eval_fresh": True, "final_eval_episodes": 3,
              "checkpoint_every": 2, "agent": {"hidden": [16], "batch_size": 8,
                                               "learning_starts": 8}}  # fmt: skip
    result = rl.execute(Run("t", config), tmp_path)
    m = result["evaluations"]["in"]
    assert m["episodes"] == 3 and 0 <= m["SR"] <= 100 and "flights" not in m
    assert result["train"]["steps"] > 0
    for ours in ({"relabel": "final"}, {"style": "he"}, {"distance_scale": 100.0},
                 {"augment": {"predictor": "true"}}, {"dynamics": "extrapolation"},
                 {"reward": "drop"}, {"preset": "thesys"}):  # fmt: skip
        with pytest.raises(ValueError):
            rl.resolve({**config, **ours})


def test_its_critic_fits_a_constant_reward_over_its_own_actions():
    agent = _agent(batch_size=32, learning_starts=32, critic_lr=3e-3, actor_lr=1e-3)
    rng = np.random.default_rng(0)
    agent.start_episode(0, 10)
    for _ in range(600):
        obs = rng.normal(size=8)
        agent.observe(obs, agent.act(obs), 1.0, rng.normal(size=8), True)
    x = torch.as_tensor(rng.normal(size=(256, 8)), dtype=torch.float32)
    a01 = torch.as_tensor(rng.uniform(0, 1, (256, 2)), dtype=torch.float32)
    with torch.no_grad():
        q = agent.critic(x, a01)
    assert float((q - 1.0).abs().mean()) < 0.15  # every step terminal: Q = 1
    d = agent.diagnostics(x[:5].numpy(), x.numpy())
    assert abs(d["q_first"] - 1.0) < 0.3 and 0.0 <= d["saturated"] <= 1.0
