"""Agents: buffer, noise, the three algorithms, checkpoints, learning, SB3 on our env."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch

import tennis2d  # noqa: F401  (registers the ids)
from tennis2d.files import load_checkpoint
from tennis2d.validation import field_names
from tennis2d_lab.agents import ALGOS, DDPG, DDPGConfig, make_agent
from tennis2d_lab.agents.buffer import ReplayBuffer
from tennis2d_lab.agents.ddpg import actor_objective
from tennis2d_lab.agents.networks import TwinQ
from tennis2d_lab.agents.noise import GaussianNoise, OrnsteinUhlenbeckNoise, linear_decay

SMALL = {"hidden": [32, 32], "batch_size": 16, "learning_starts": 16, "random_steps": 0}
RL_ALGOS = sorted(ALGOS)
# Our learners' own properties (their ±3e-3 output layers, critics read [-1, 1] actions): the
# thesis's DDPG as its author ran it has neither (PyTorch's default layers, a critic of [0, 1]
# actions); lab/tests/test_thesis_ddpg.py tests it on its own terms.
OUR_ALGOS = [a for a in RL_ALGOS if a != "thesis_ddpg"]


def test_buffer_is_a_ring_and_round_trips():
    buf = ReplayBuffer(5, 3, 2, seed=0)
    for i in range(7):
        buf.add(np.full(3, i), np.full(2, i), float(i), np.full(3, i + 1), i == 6)
    assert len(buf) == 5
    assert sorted(buf.rewards.tolist()) == [2.0, 3.0, 4.0, 5.0, 6.0]  # 0 and 1 overwritten
    batch = buf.sample(64)
    assert batch.obs.shape == (64, 3) and batch.actions.shape == (64, 2)
    assert batch.rewards.shape == (64,) and batch.dones.shape == (64,)
    assert torch.equal(batch.next_obs[:, 0], batch.obs[:, 0] + 1)  # rows stay together
    other = ReplayBuffer(5, 3, 2, seed=99)
    other.load_state_dict(buf.state_dict())
    assert torch.equal(other.sample(8).obs, buf.sample(8).obs)  # the generator travelled too
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(6, 3, 2).load_state_dict(buf.state_dict())


def test_ou_noise_has_the_stationary_spread_of_its_recursion():
    theta, sigma = 0.15, 0.5
    noise = OrnsteinUhlenbeckNoise(2, np.random.default_rng(0), theta, sigma)
    xs = np.array([noise() for _ in range(60_000)])[1000:]
    # x' = (1 - θ)x + σε has variance σ² / (1 - (1 - θ)²).
    expected = sigma / np.sqrt(1 - (1 - theta) ** 2)
    assert xs.std(axis=0) == pytest.approx([expected, expected], rel=0.05)
    lag1 = np.corrcoef(xs[:-1, 0], xs[1:, 0])[0, 1]
    assert lag1 == pytest.approx(1 - theta, abs=0.02)  # correlated in time, unlike Gaussian
    g = GaussianNoise(2, np.random.default_rng(0), 0.3)
    ys = np.array([g() for _ in range(20_000)])
    assert ys.std() == pytest.approx(0.3, rel=0.03)
    assert abs(np.corrcoef(ys[:-1, 0], ys[1:, 0])[0, 1]) < 0.03


def test_noise_scale_decays_linearly_over_episodes():
    assert linear_decay(0, 100, 1.0, 0.1) == 1.0
    assert linear_decay(99, 100, 1.0, 0.1) == pytest.approx(0.1)
    assert linear_decay(49.5, 100, 1.0, 0.1) == pytest.approx(0.55)
    agent = DDPG(4, 2, SMALL, seed=0, device="cpu")
    agent.start_episode(99, 100)
    assert agent.noise.scale == pytest.approx(agent.config.noise_end)


def test_thesis_defaults():
    c = DDPGConfig()
    assert c.hidden == (512, 256, 128) and c.gamma == 1.0 and c.tau == 0.01
    assert c.buffer_size == 10_000 and c.actor_lr == c.critic_lr == 1e-4 and c.batch_size == 128
    assert c.noise == "ou"
    agent = DDPG(40, 2, seed=0, device="cpu")
    sizes = [m.out_features for m in agent.actor.modules() if isinstance(m, torch.nn.Linear)]
    assert sizes == [512, 256, 128, 2]
    sizes = [m.in_features for m in agent.critic.modules() if isinstance(m, torch.nn.Linear)]
    assert sizes[0] == 42  # state and action join at the critic's input


@pytest.mark.parametrize("algo", ["ddpg", "td3"])
def test_preactivation_penalty_pulls_a_saturated_actor_back(algo):
    small = {"hidden": [16], "batch_size": 8, "learning_starts": 8, "random_steps": 0,
             "actor_lr": 1e-2}  # fmt: skip
    agent = make_agent(algo, 6, 2, small, seed=0, device="cpu")
    assert agent.config.preactivation_penalty == 0.01  # on by default
    critic = agent.critic.q1 if algo == "td3" else agent.critic
    with torch.no_grad():
        for p in critic.parameters():
            p.zero_()  # a critic that sees no value anywhere: only the penalty is left
        agent.actor.net[-1].bias.fill_(6.0)  # tanh(6) = 0.99999: saturated
    obs = torch.zeros(8, 6)
    assert actor_objective(agent.actor, critic, obs, 0.0).item() == 0.0  # off: nothing to pull
    before = agent.actor.net(obs).abs().mean().item()
    for _ in range(50):
        loss = actor_objective(agent.actor, critic, obs, agent.config.preactivation_penalty)
        agent.actor_opt.zero_grad()
        loss.backward()
        agent.actor_opt.step()
    after = agent.actor.net(obs).abs().mean().item()
    assert after < 0.5 * before, (before, after)


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="unknown DDPGConfig key"):
        DDPG(4, 2, {"hiden": [8]})
    with pytest.raises(ValueError, match="unknown algo"):
        make_agent("ppo", 4, 2)
    with pytest.raises(ValueError, match="unknown noise"):
        DDPG(4, 2, {**SMALL, "noise": "pink"})


def _fill(agent, n=64, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        agent.observe(rng.standard_normal(agent.obs_dim), rng.uniform(-1, 1, 2),
                      float(rng.random()), rng.standard_normal(agent.obs_dim), False)  # fmt: skip


@pytest.mark.parametrize("algo", OUR_ALGOS)
def test_each_algorithm_fits_a_constant_reward(algo):
    # One-step episodes with reward 1 everywhere: Q(s, a) must learn 1 for every s, a.
    cfg = {**SMALL, "critic_lr": 3e-3, "actor_lr": 1e-3}
    agent = make_agent(algo, 4, 2, cfg, device="cpu")
    rng = np.random.default_rng(0)
    for _ in range(600):
        obs = rng.standard_normal(4)
        agent.observe(obs, agent.act(obs), 1.0, rng.standard_normal(4), True)
    critic = agent.critic.q1 if isinstance(agent.critic, TwinQ) else agent.critic
    x = torch.as_tensor(rng.standard_normal((256, 4)), dtype=torch.float32)
    a = torch.as_tensor(rng.uniform(-1, 1, (256, 2)), dtype=torch.float32)
    with torch.no_grad():
        q = critic(x, a)
    # Every step is terminal, so no bootstrap (nor SAC's entropy term) enters the target: Q = 1.
    assert float((q - 1.0).abs().mean()) < 0.1
    act = agent.act(rng.standard_normal(4), explore=False)
    assert act.shape == (2,) and act.dtype == np.float32 and np.all(np.abs(act) <= 1)


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_state_round_trips_through_a_safe_load(algo, tmp_path):
    a = make_agent(algo, 6, 2, SMALL, seed=3, device="cpu")
    _fill(a, 80)
    torch.save(a.state_dict(), tmp_path / "s.pt")
    b = make_agent(algo, 6, 2, SMALL, seed=4, device="cpu")
    b.load_state_dict(torch.load(tmp_path / "s.pt", weights_only=True))
    _fill(a, 20, seed=1)
    _fill(b, 20, seed=1)
    obs = np.ones(6, dtype=np.float32)
    assert np.array_equal(a.act(obs), b.act(obs))  # noise, RNGs, buffer and nets all resumed
    assert a.updates == b.updates
    for (k, p), q in zip(a.actor.state_dict().items(), b.actor.state_dict().values(), strict=True):
        assert torch.equal(p, q), k
    with pytest.raises(ValueError, match="checkpoint is for"):
        other = "td3" if algo != "td3" else "ddpg"
        make_agent(other, 6, 2, SMALL).load_state_dict(a.state_dict())


def test_corrupt_checkpoint_is_a_clear_error(tmp_path):
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"not a checkpoint at all")
    with pytest.raises(ValueError, match="not a readable tennis2d checkpoint"):
        load_checkpoint(path)


def test_sb3_td3_trains_on_counter_unchanged():
    from stable_baselines3 import TD3
    from stable_baselines3.common.env_checker import check_env

    env = gym.make("Tennis2D/Counter-v1")
    check_env(env.unwrapped)
    model = TD3("MlpPolicy", env, learning_starts=100, batch_size=64, seed=0, device="cpu",
                policy_kwargs={"net_arch": [64, 64]})  # fmt: skip
    model.learn(400)
    assert model.num_timesteps >= 400 and model.replay_buffer.size() >= 400
    assert model._n_updates > 0
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action.astype(np.float32))


@pytest.mark.slow
def test_ddpg_learns_pendulum_on_a_reduced_budget():
    # The full check against the published returns (20,000 steps per algorithm) is
    # benchmarks/published_returns.py; this is its reduced form: 1,000 warm-up steps, 5,000 in
    # all, and the return must beat a random policy's (about -1,200) by a wide margin. After
    # 4,000 steps so, seeds 0-4 returned -141, -134, -149, -134, -151 (10 episodes each, 2-core
    # AMD EPYC; `published_returns.py --algos ddpg --steps 4000 --warmup 1000 --eval-episodes 10
    # --seed S`; docs/design.md, "Tests that train"): the bar leaves 240 to spare.
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[2] / "benchmarks" / "published_returns.py"
    spec = importlib.util.spec_from_file_location("published_returns", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    r = mod.run("ddpg", 5_000, seed=0, eval_episodes=10, warmup=1000)
    assert r["mean_return"] > -400, r


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_twin_critics_are_one_module_with_the_checkpoint_names_of_two(algo):
    agent = make_agent(algo, 6, 2, SMALL, seed=0, device="cpu")
    twin = agent.critic
    assert isinstance(twin, TwinQ) and twin.q1 is not twin.q2
    x, a = torch.randn(5, 6), torch.rand(5, 2) * 2 - 1
    with torch.no_grad():
        q1, q2 = twin(x, a)
        assert not torch.equal(q1, q2)  # drawn apart
        assert torch.equal(twin.min(x, a), torch.minimum(q1, q2))
        target = torch.zeros(5)
        expected = ((q1 - target) ** 2).mean() + ((q2 - target) ** 2).mean()
        assert torch.allclose(twin.loss(x, a, target), expected)
    # One optimiser over both halves; checkpoints keep the names they had before TwinQ.
    assert len(agent.critic_opt.param_groups[0]["params"]) == len(list(twin.parameters()))
    state = agent.state_dict()
    assert {"critic1", "critic2", "critic1_target", "critic2_target"} <= set(state["modules"])


def _expert(obs, proposal=None):
    """A smooth expert for the imitation tests: a fixed function of the observation."""
    return np.tanh(np.array([0.8 * obs[0] - 0.5 * obs[2], 0.6 * obs[1] * obs[3]]))


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_value_bounds_keep_a_bootstrapping_critic_inside_the_returns_range(algo):
    # Non-terminal steps paying 1 at γ = 1: the unbounded target grows without end (every
    # value is 1 plus the next), the bounded one cannot leave [0, 1].
    def critic_values(bounds):
        agent = make_agent(algo, 4, 2, {**SMALL, "critic_lr": 3e-3, "value_bounds": bounds},
                           device="cpu")  # fmt: skip
        rng = np.random.default_rng(0)
        for _ in range(400):
            obs = rng.standard_normal(4)
            agent.observe(obs, agent.act(obs), 1.0, rng.standard_normal(4), False)
        x = torch.as_tensor(rng.standard_normal((256, 4)), dtype=torch.float32)
        with torch.no_grad():
            q = (
                agent.critic.min(x, agent.actor(x))
                if isinstance(agent.critic, TwinQ)
                else (agent.critic(x, agent.actor(x)))
            )
        return q

    bounded, free = critic_values([0.0, 1.0]), critic_values(())
    assert float(bounded.max()) < 1.1 and float(bounded.mean()) > 0.7
    assert float(free.mean()) > 1.5


def test_value_bounds_and_critic_weight_decay_are_checked():
    for bad in ([1.0, 0.0], [0.0], [0.0, math.inf]):
        with pytest.raises(ValueError, match="value_bounds"):
            DDPG(4, 2, {**SMALL, "value_bounds": bad})
    with pytest.raises(ValueError, match="critic_weight_decay"):
        DDPG(4, 2, {**SMALL, "critic_weight_decay": -1e-2})


def test_critic_weight_decay_shrinks_the_critic_and_leaves_the_actor_alone():
    def norms(decay):
        agent = DDPG(4, 2, {**SMALL, "critic_weight_decay": decay}, device="cpu")
        _fill(agent, 300)
        critic = sum(float(p.detach().pow(2).sum()) for p in agent.critic.parameters())
        return critic, agent.actor_opt.param_groups[0]["weight_decay"]

    (plain, actor_plain), (decayed, actor_decayed) = norms(0.0), norms(0.1)
    assert decayed < 0.9 * plain
    assert actor_plain == actor_decayed == 0.0


@pytest.mark.parametrize("algo", OUR_ALGOS)
def test_diagnostics_read_the_critic_the_saturation_and_the_preactivation(algo):
    agent = make_agent(algo, 4, 2, SMALL, device="cpu")
    obs = np.random.default_rng(0).standard_normal((50, 4))
    d = agent.diagnostics(obs[:5], obs)
    # untrained: the output layers are small (DDPG's ±3e-3; SAC's mean head PyTorch's
    # default), so nothing saturates, and the critic's ±3e-3 head gives Q ≈ 0
    assert d["saturated"] == 0.0 and 0.0 < d["preact_abs"] < 0.5
    assert abs(d["q_first"]) < 0.05
    # a policy pushed to ±1 saturates: scale the output layer up
    net = agent.actor.net if algo != "sac" else agent.actor.mean
    last = net[-1] if isinstance(net, torch.nn.Sequential) else net
    with torch.no_grad():
        last.weight.mul_(1e4)
    d = agent.diagnostics(obs[:5], obs)
    assert d["saturated"] > 0.5 and d["preact_abs"] > 3.0
    with pytest.raises(ValueError, match="obs must be"):
        agent.diagnostics(obs[:5], obs[:, :3])


def test_a_saved_config_of_an_archived_option_loads_off_and_is_refused_on():
    from tennis2d_lab.agents.base import saved_config

    stored = {**SMALL, "n_step": 1, "critic_hidden": [], "policy_average": 0.0}
    assert saved_config(DDPGConfig, stored) == SMALL
    DDPG(4, 2, saved_config(DDPGConfig, stored))  # an agent saved before the options were archived
    with pytest.raises(ValueError, match=r"archived option\(s\) \['lr_end', 'n_step'\]"):
        saved_config(DDPGConfig, {**SMALL, "n_step": 5, "lr_end": 0.1})


def test_each_learner_config_holds_only_its_own_fields_and_old_sac_configs_still_load():
    from tennis2d_lab.agents import SAC, SACConfig
    from tennis2d_lab.agents.base import saved_config

    assert "noise_sigma" not in field_names(SACConfig)
    assert "preactivation_penalty" not in field_names(SACConfig)
    assert {"noise_sigma", "preactivation_penalty"} <= set(field_names(DDPGConfig))
    with pytest.raises(ValueError, match=r"unknown SACConfig key\(s\) \['noise_sigma'\]"):
        SAC(4, 2, {**SMALL, "noise_sigma": 0.3})  # a noise SAC would silently ignore
    # A SAC agent saved when its config still carried DDPG's noise and penalty fields.
    stored = {
        **SMALL, "noise": "none", "noise_sigma": 0.0, "noise_theta": 0.0, "noise_start": 1.0,
        "noise_end": 1.0, "preactivation_penalty": 0.01, "init_alpha": 0.2,
    }  # fmt: skip
    agent = SAC(4, 2, saved_config(SACConfig, stored))
    assert agent.config.init_alpha == 0.2 and agent.noise is None
    assert DDPG(4, 2, SMALL).noise is not None  # DDPG's OU noise is still built from its config
