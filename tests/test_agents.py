"""Agents: buffer, noise, the three algorithms, checkpoints, learning, SB3 on our env."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch

import tennis2d  # noqa: F401  (registers the ids)
from tennis2d.agents import ALGOS, DDPG, DDPGConfig, make_agent
from tennis2d.agents.buffer import ReplayBuffer
from tennis2d.agents.ddpg import actor_objective
from tennis2d.agents.networks import TwinQ
from tennis2d.agents.noise import GaussianNoise, OrnsteinUhlenbeckNoise, linear_decay
from tennis2d.agents.value_histogram import ValueHistogram
from tennis2d.files import load_checkpoint

SMALL = {"hidden": [32, 32], "batch_size": 16, "learning_starts": 16, "random_steps": 0}
RL_ALGOS = sorted(a for a in ALGOS if a != "dagger")  # the ones with a critic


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


@pytest.mark.parametrize("algo", RL_ALGOS)
@pytest.mark.parametrize("layer_norm", [False, True])
@pytest.mark.parametrize("dense", [False, True])
def test_each_algorithm_fits_a_constant_reward(algo, layer_norm, dense):
    # One-step episodes with reward 1 everywhere: Q(s, a) must learn 1 for every s, a.
    cfg = {**SMALL, "critic_lr": 3e-3, "actor_lr": 1e-3, "critic_layer_norm": layer_norm,
           "critic_dense": dense}  # fmt: skip
    agent = make_agent(algo, 4, 2, cfg, device="cpu")
    norms = [m for m in agent.critic.modules() if isinstance(m, torch.nn.LayerNorm)]
    critics = 2 if isinstance(agent.critic, TwinQ) else 1
    assert len(norms) == (critics * len(SMALL["hidden"]) if layer_norm else 0)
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


def _linear_widths(module: torch.nn.Module) -> list[int]:
    return [m.out_features for m in module.modules() if isinstance(m, torch.nn.Linear)]


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_critic_hidden_widens_only_the_critics(algo):
    # From JSON the sizes come as a list; the actor keeps ``hidden``, every critic (and its
    # target) gets ``critic_hidden``, and the agent still fits the constant reward it did.
    agent = make_agent(algo, 4, 2, {**SMALL, "critic_hidden": [48, 40, 24]}, device="cpu")
    assert agent.config.critic_hidden == (48, 40, 24)
    actor_widths = _linear_widths(agent.actor)
    assert actor_widths[:2] == [32, 32]
    critics = (
        [agent.critic.q1, agent.critic.q2] if isinstance(agent.critic, TwinQ) else [agent.critic]
    )
    targets = (
        list(agent.critic_target.children())
        if isinstance(agent.critic, TwinQ)
        else [agent.critic_target]
    )
    for critic in critics + targets:
        assert _linear_widths(critic) == [48, 40, 24, 1]
    # Empty (the default): the critic has the actor's layers, as before the field existed.
    plain = make_agent(algo, 4, 2, SMALL, device="cpu")
    first = plain.critic.q1 if isinstance(plain.critic, TwinQ) else plain.critic
    assert _linear_widths(first) == [32, 32, 1]
    for bad in ([0, 8], [-4]):
        with pytest.raises(ValueError, match="critic_hidden must be positive"):
            make_agent(algo, 4, 2, {**SMALL, "critic_hidden": bad}, device="cpu")


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_critic_dense_feeds_the_state_and_action_to_every_hidden_layer(algo):
    cfg = {**SMALL, "critic_hidden": [48, 40, 24], "critic_dense": True}
    agent = make_agent(algo, 4, 2, cfg, device="cpu")
    critic = agent.critic.q1 if isinstance(agent.critic, TwinQ) else agent.critic
    linears = [m for m in critic.modules() if isinstance(m, torch.nn.Linear)]
    # Input (4 + 2 = 6) to the first layer and beside each later hidden layer's input.
    assert [m.in_features for m in linears] == [6, 48 + 6, 40 + 6, 24]
    assert [m.out_features for m in linears] == [48, 40, 24, 1]
    # The last hidden layer sees the action directly: its gradient w.r.t. the action is
    # nonzero even with every earlier layer's weights zeroed.
    with torch.no_grad():
        for m in linears[:2]:
            m.weight.zero_()
            m.bias.zero_()
    obs = torch.randn(5, 4)
    action = torch.zeros(5, 2, requires_grad=True)
    critic(obs, action).sum().backward()
    assert float(action.grad.abs().sum()) > 0
    # The actor keeps its plain MLP.
    assert not any(isinstance(m, torch.nn.ModuleList) for m in agent.actor.modules())
    assert agent.config.critic_architecture["dense"] is True


def test_value_histogram_spreads_a_target_over_its_bins_and_learns_it():
    h = ValueHistogram(-0.5, 1.5, 101)
    targets = torch.tensor([0.0, 0.3, 0.987, 1.0, 7.0, -3.0])
    p = h.target_probabilities(targets)
    assert p.shape == (6, 101) and torch.allclose(p.sum(-1), torch.ones(6))
    # Inside the support the smoothed histogram's mean is the target itself (σ = 0.75 bins is
    # far from the edges); outside, the target counts as its nearest edge.
    assert torch.allclose((p * h.centres).sum(-1)[:4], targets[:4], atol=1e-4)
    assert float(p[4].argmax()) == 100 and float(p[5].argmax()) == 0
    # Descending the cross-entropy moves free logits' mean onto the target.
    logits = torch.zeros(3, 101, requires_grad=True)
    goal = torch.tensor([0.1, 0.55, 0.93])
    opt = torch.optim.Adam([logits], lr=0.1)
    for _ in range(300):
        opt.zero_grad()
        h.loss(logits, goal).backward()
        opt.step()
    assert torch.allclose(h.mean(logits.detach()), goal, atol=0.01)
    for bad in ((1.0, 0.0, 51, 0.75), (0.0, 1.0, 1, 0.75), (0.0, math.inf, 51, 0.75),
                (0.0, 1.0, 51, 0.0)):  # fmt: skip
        with pytest.raises(ValueError):
            ValueHistogram(*bad)


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_histogram_critics_learn_a_value_that_depends_on_the_action(algo, tmp_path):
    # One-step episodes paying 0.5 + 0.4·a₀: each critic (and its target) outputs 41 logits,
    # its value is their histogram's mean, and it learns the slope in the action.
    cfg = {**SMALL, "critic_lr": 3e-3, "critic_bins": 41, "critic_value_range": [-0.5, 1.5]}
    agent = make_agent(algo, 4, 2, cfg, device="cpu")
    assert agent.config.critic_value_range == (-0.5, 1.5)
    critics = (
        [agent.critic.q1, agent.critic.q2] if isinstance(agent.critic, TwinQ) else [agent.critic]
    )
    for critic in critics:
        assert _linear_widths(critic)[-1] == 41 and critic.histogram.bins == 41
    rng = np.random.default_rng(0)
    for _ in range(800):
        obs, action = rng.standard_normal(4), rng.uniform(-1, 1, 2)
        agent.observe(obs, action, 0.5 + 0.4 * action[0], rng.standard_normal(4), True)
    x = torch.as_tensor(rng.standard_normal((256, 4)), dtype=torch.float32)
    a = torch.as_tensor(rng.uniform(-1, 1, (256, 2)), dtype=torch.float32)
    with torch.no_grad():
        q = critics[0](x, a)
    assert float((q - (0.5 + 0.4 * a[:, 0])).abs().mean()) < 0.06
    # A checkpoint restores it through a safe load, config (the range a list in JSON) and all.
    torch.save(agent.state_dict(), tmp_path / "s.pt")
    other = make_agent(algo, 4, 2, cfg, seed=9, device="cpu")
    other.load_state_dict(torch.load(tmp_path / "s.pt", weights_only=True))
    with torch.no_grad():
        assert torch.equal(
            critics[0](x, a), (other.critic.q1 if critics[1:] else other.critic)(x, a)
        )
    for bad in ({"critic_bins": 1}, {"critic_bins": 41, "critic_value_range": [1.0, 0.0]},
                {"critic_bins": 41, "critic_value_range": [0.0]}):  # fmt: skip
        with pytest.raises(ValueError, match=r"bins|value range|critic_value_range"):
            make_agent(algo, 4, 2, {**SMALL, **bad}, device="cpu")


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


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_policy_average_is_the_moving_average_of_the_actor_and_is_what_acts(algo, tmp_path):
    cfg = {**SMALL, "policy_average": 0.05}
    a = make_agent(algo, 6, 2, cfg, seed=3, device="cpu")
    expected = {k: v.clone() for k, v in a.actor.state_dict().items()}
    rng = np.random.default_rng(0)
    for _ in range(60):  # the same EMA, computed by hand after each update
        before = a.updates
        obs = rng.standard_normal(6)
        a.observe(obs, rng.uniform(-1, 1, 2), float(rng.random()), rng.standard_normal(6), False)
        if a.updates > before:
            for k, v in a.actor.state_dict().items():
                expected[k] = expected[k] + 0.05 * (v - expected[k])
    assert a.updates > 30
    for k, v in a.actor_average.state_dict().items():
        assert torch.allclose(v, expected[k], atol=1e-6), k
    obs = np.ones(6, dtype=np.float32)

    def live_action(agent):
        with torch.no_grad():
            return agent.actor(torch.as_tensor(obs)[None])[0].numpy()

    live = live_action(a)
    assert not np.allclose(live, a.act(obs, explore=False))  # the average acts, not the actor
    # The shipped policy is the average; loaded to act, it acts as the average did.
    b = make_agent(algo, 6, 2, cfg, seed=9, device="cpu")
    b.load_policy_state(a.policy_state())
    assert np.array_equal(a.act(obs, explore=False), b.act(obs, explore=False))
    # A training checkpoint restores the live actor and the average each as they were.
    torch.save(a.state_dict(), tmp_path / "s.pt")
    c = make_agent(algo, 6, 2, cfg, seed=9, device="cpu")
    c.load_state_dict(torch.load(tmp_path / "s.pt", weights_only=True))
    assert np.array_equal(live_action(c), live)
    _fill(a, 20, seed=1)
    _fill(c, 20, seed=1)
    assert np.array_equal(a.act(obs, explore=False), c.act(obs, explore=False))
    # Averaging off: the checkpoint has no average to restore, and refuses one that has.
    with pytest.raises(ValueError, match="checkpoint modules"):
        make_agent(algo, 6, 2, SMALL).load_state_dict(a.state_dict())
    with pytest.raises(ValueError, match="policy_average must be in"):
        make_agent(algo, 6, 2, {**SMALL, "policy_average": 1.5})


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_hindsight_bc_regresses_the_actor_on_its_demonstrations(algo, tmp_path):
    # The reward is the same for every action, so the critic says nothing about which action
    # to take: what the actor learns of the demonstrated map obs -> action, it learns from them.
    def target(obs):
        return np.tanh(obs[:2])

    def trained(weight):
        cfg = {**SMALL, "actor_lr": 1e-3, "hindsight_bc": weight}
        agent = make_agent(algo, 4, 2, cfg, seed=1, device="cpu")
        rng = np.random.default_rng(0)
        for _ in range(400):
            obs = rng.standard_normal(4).astype(np.float32)
            if weight > 0:
                agent.store_demonstration(obs, target(obs))
            agent.observe(obs, rng.uniform(-1, 1, 2), 1.0, rng.standard_normal(4), True)
        test = rng.standard_normal((200, 4)).astype(np.float32)
        err = np.mean([np.sum((agent.act(o, explore=False) - target(o)) ** 2) for o in test])
        return agent, float(err)

    agent, with_bc = trained(1.0)
    _, without = trained(0.0)
    # Seeds 1-3 on this machine: 0.008-0.036 with it, 0.73-2.6 without.
    assert with_bc < 0.1 and with_bc < without / 5
    assert "imitation_loss" in agent.pop_losses()
    # The demonstrations are training state: a resumed agent goes on exactly as the original.
    torch.save(agent.state_dict(), tmp_path / "s.pt")
    other = make_agent(algo, 4, 2, {**SMALL, "actor_lr": 1e-3, "hindsight_bc": 1.0}, seed=5)
    other.load_state_dict(torch.load(tmp_path / "s.pt", weights_only=True))
    assert len(other.demonstrations) == len(agent.demonstrations) == 400
    small = make_agent(algo, 4, 2, {**SMALL, "hindsight_bc": 1.0, "demonstrations_size": 50})
    for _ in range(60):
        small.store_demonstration(np.zeros(4), np.zeros(2))
    assert len(small.demonstrations) == 50  # the oldest dropped
    _fill(agent, 10, seed=2)
    _fill(other, 10, seed=2)
    obs = np.ones(4, dtype=np.float32)
    assert np.array_equal(agent.act(obs, explore=False), other.act(obs, explore=False))
    with pytest.raises(ValueError, match="hindsight demonstrations"):
        make_agent(algo, 4, 2, SMALL).load_state_dict(agent.state_dict())
    with pytest.raises(RuntimeError, match="no demonstrations"):
        make_agent(algo, 4, 2, SMALL).store_demonstration(obs, obs[:2])
    with pytest.raises(ValueError, match="hindsight_bc must be"):
        make_agent(algo, 4, 2, {**SMALL, "hindsight_bc": float("nan")})


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_start_fraction_draws_that_share_of_each_batch_from_episode_starts(algo, tmp_path):
    cfg = {**SMALL, "batch_size": 8, "start_fraction": 0.25, "starts_size": 3}
    a = make_agent(algo, 3, 2, cfg, seed=3, device="cpu")
    rng = np.random.default_rng(0)
    firsts = []
    for episode in range(5):  # episodes of 10 steps; the first observation is marked 100 + ep
        a.start_episode(episode, 5)
        for step in range(10):
            obs = np.array([100.0 + episode if step == 0 else rng.random(), 0, 0], np.float32)
            a.observe(obs, rng.uniform(-1, 1, 2), 0.0, obs, step == 9)
            if step == 0:
                firsts.append(obs[0])
    # The store holds the last 3 episodes' first transitions, and nothing else.
    held = sorted(a.starts.obs[: len(a.starts), 0].tolist())
    assert held == firsts[-3:] == [102.0, 103.0, 104.0]
    batch = a.sample_batch()
    assert batch.obs.shape == (8, 3)
    assert set(batch.obs[-2:, 0].tolist()) <= set(held)  # 2 of 8 (0.25) from the starts
    # The starts are training state: a resumed agent draws the very same batches.
    torch.save(a.state_dict(), tmp_path / "s.pt")
    b = make_agent(algo, 3, 2, cfg, seed=9, device="cpu")
    b.load_state_dict(torch.load(tmp_path / "s.pt", weights_only=True))
    for _ in range(3):
        pairs = zip(a.sample_batch(), b.sample_batch(), strict=True)
        assert all(torch.equal(x, y) for x, y in pairs)
    with pytest.raises(ValueError, match="episode starts"):
        make_agent(algo, 3, 2, SMALL).load_state_dict(a.state_dict())
    for bad in (1.0, -0.1, float("nan")):
        with pytest.raises(ValueError, match="start_fraction must be"):
            make_agent(algo, 3, 2, {**SMALL, "start_fraction": bad})
    # Off (the default), a batch is the buffer's sample, as it always was.
    c, d = (make_agent(algo, 3, 2, SMALL, seed=3, device="cpu") for _ in range(2))
    _fill(c, 40)
    _fill(d, 40)
    assert all(
        torch.equal(x, y) for x, y in zip(c.sample_batch(), d.buffer.sample(16), strict=True)
    )


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_lr_end_anneals_every_optimiser_linearly_over_the_episodes(algo):
    a = make_agent(algo, 3, 2, {**SMALL, "lr_end": 0.1}, seed=0, device="cpu")
    names = ["actor_opt", "critic_opt"] + (["alpha_opt"] if algo == "sac" else [])
    optimisers = {n: getattr(a, n) for n in names}
    base = {n: o.param_groups[0]["lr"] for n, o in optimisers.items()}
    for episode, scale in ((0, 1.0), (5, 0.55), (10, 0.1), (3, 0.73)):
        a.start_episode(episode, 11)
        for n, o in optimisers.items():
            assert o.param_groups[0]["lr"] == pytest.approx(base[n] * scale)
    # At lr_end 0 the last episode's updates leave the networks as they were.
    frozen = make_agent(algo, 3, 2, {**SMALL, "lr_end": 0.0}, seed=0, device="cpu")
    frozen.start_episode(9, 10)
    _fill(frozen, 40)
    networks = [*frozen.actor.parameters(), *frozen.critic.parameters()]
    before = [p.clone() for p in networks]
    for _ in range(3):
        frozen.update(frozen.sample_batch())
    assert all(torch.equal(x, y) for x, y in zip(before, networks, strict=True))
    # The default (1) never touches them.
    plain = make_agent(algo, 3, 2, SMALL, seed=0, device="cpu")
    plain.start_episode(9, 10)
    assert plain.actor_opt.param_groups[0]["lr"] == plain.config.actor_lr
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="lr_end must be"):
            make_agent(algo, 3, 2, {**SMALL, "lr_end": bad})


def test_sac_std_max_end_narrows_the_policy_log_linearly_over_the_episodes():
    a = make_agent("sac", 3, 2, {**SMALL, "std_max_end": 0.05}, seed=0, device="cpu")
    with torch.no_grad():  # a policy as wide as the usual bound allows: std e^2 everywhere
        a.actor.log_std.weight.zero_()
        a.actor.log_std.bias.fill_(5.0)
    obs = torch.zeros(4000, 3)
    for episode, bound in ((0, math.exp(2.0)), (5, math.sqrt(math.exp(2.0) * 0.05)), (10, 0.05)):
        a.start_episode(episode, 11)
        _, log_std = a.actor.distribution(obs)
        assert torch.allclose(log_std.exp(), torch.full_like(log_std, bound), rtol=1e-5)
    # What the policy samples (and so what it explores with) has that spread before its tanh.
    actions, _ = a.actor.sample(obs, torch.Generator().manual_seed(0))
    mean, _ = a.actor.distribution(obs)
    pre_tanh = torch.atanh(actions.double().clamp(-1 + 1e-9, 1 - 1e-9))
    assert (pre_tanh - mean.double()).std().item() == pytest.approx(0.05, rel=0.05)
    # Off by default: the bound stays the usual one.
    plain = make_agent("sac", 3, 2, SMALL, seed=0, device="cpu")
    plain.start_episode(10, 11)
    assert plain.actor.log_std_max == 2.0
    for bad in (-0.1, 1e-4, 10.0, float("nan")):
        with pytest.raises(ValueError, match="std_max_end must be"):
            make_agent("sac", 3, 2, {**SMALL, "std_max_end": bad})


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
    # benchmarks/published_returns.py; this is its reduced form: 12,000 steps, and the return
    # must beat a random policy's (about -1,200) by a wide margin.
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[1] / "benchmarks" / "published_returns.py"
    spec = importlib.util.spec_from_file_location("published_returns", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.ZOO["ddpg"] = {**mod.ZOO["ddpg"], "learning_starts": 2000, "random_steps": 2000}
    r = mod.run("ddpg", 12_000, seed=0, eval_episodes=10)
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


def test_dagger_plays_the_expert_then_itself_and_learns_its_labels():
    from tennis2d.agents import DAgger

    agent = DAgger(4, 2, {"hidden": [64, 64], "expert_episodes": 1, "learning_starts": 64,
                          "batch_size": 64, "lr": 3e-3, "gradient_steps": 2}, seed=0)  # fmt: skip
    rng = np.random.default_rng(0)
    with pytest.raises(RuntimeError, match="expert"):
        agent.act(np.zeros(4, dtype=np.float32))
    agent.expert = _expert
    held_out = rng.standard_normal((500, 4)).astype(np.float32)
    labels = np.array([_expert(o) for o in held_out])
    before = agent.imitation_error(held_out, labels)
    played_expert = []
    for episode in range(2):
        agent.start_episode(episode, 2)
        for _ in range(1500):
            obs = rng.standard_normal(4).astype(np.float32)
            action = agent.act(obs)
            played_expert.append(np.allclose(action, _expert(obs), atol=1e-6))
            agent.observe(obs, action, 0.0, obs, False)
    assert all(played_expert[:1500])  # β = 1: the expert's action is played ...
    assert not any(played_expert[1600:])  # ... then the policy's, which is not exactly it
    after = agent.imitation_error(held_out, labels)
    # The buffer holds the expert's labels whoever played, so the policy converges to them.
    assert after < 0.01 and after < before / 10, (before, after)
    with pytest.raises(RuntimeError, match="did not label"):
        agent.observe(np.ones(4, dtype=np.float32), np.zeros(2), 0.0, np.ones(4), False)


def test_dagger_state_round_trips_through_a_safe_load(tmp_path):
    small = {k: v for k, v in SMALL.items() if k != "random_steps"}  # DAgger does not warm up
    a = make_agent("dagger", 4, 2, {**small, "expert_episodes": 0}, seed=3, device="cpu")
    b = make_agent("dagger", 4, 2, {**small, "expert_episodes": 0}, seed=4, device="cpu")
    a.expert = b.expert = _expert
    rng = np.random.default_rng(0)
    for _ in range(40):
        obs = rng.standard_normal(4).astype(np.float32)
        a.observe(obs, a.act(obs), 0.0, obs, False)
    torch.save(a.state_dict(), tmp_path / "s.pt")
    b.load_state_dict(torch.load(tmp_path / "s.pt", weights_only=True))
    for agent in (a, b):
        r = np.random.default_rng(1)
        for _ in range(20):
            obs = r.standard_normal(4).astype(np.float32)
            agent.observe(obs, agent.act(obs), 0.0, obs, False)
    obs = np.ones(4, dtype=np.float32)
    assert np.array_equal(a.act(obs, explore=False), b.act(obs, explore=False))
    assert a.updates == b.updates


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_outcome_steering_moves_the_action_onto_the_goal(algo, tmp_path):
    # Entry 0 of the observation holds the goal; each labelled step achieved 0.8·a₀. The reward
    # is constant, so the critic says nothing of where to aim: only the outcome model can
    # (its fit is m(s, a) = 0.8·a₀, and steering puts μ(s) at goal / 0.8).
    cfg = {**SMALL, "outcome_steer": 1.0, "actor_lr": 3e-3, "critic_lr": 3e-3}
    agent = make_agent(algo, 3, 2, cfg, seed=0, device="cpu")
    rng = np.random.default_rng(0)
    goals = np.array([-0.5, -0.2, 0.2, 0.5])

    def off_goal() -> float:
        obs = np.stack([np.array([g, 0.3, -0.3]) for g in goals]).astype(np.float32)
        actions = np.stack([agent.act(o, explore=False) for o in obs])
        return float(np.abs(actions[:, 0] - goals / 0.8).mean())

    before = off_goal()
    for _ in range(600):
        obs = np.array([rng.uniform(-0.6, 0.6), 0.3, -0.3])
        action = rng.uniform(-1, 1, 2)
        agent.store_outcome(obs, action, 0.8 * float(action[0]), goal_index=0)
        agent.observe(obs, action, 0.5, obs, True)
    assert {"outcome_loss", "steering_loss"} <= set(agent.pop_losses())
    probe_obs = torch.as_tensor(np.c_[rng.uniform(-0.6, 0.6, 256), np.full((256, 2), [0.3, -0.3])])
    probe_act = torch.as_tensor(rng.uniform(-1, 1, (256, 2)))
    with torch.no_grad():
        fitted = agent.outcome_model(probe_obs.float(), probe_act.float())
    assert float((fitted - 0.8 * probe_act[:, 0]).abs().mean()) < 0.05
    assert off_goal() < 0.1 < before  # untrained: ~0.45 off
    # The model, its optimiser and the labelled steps resume through a safe load.
    torch.save(agent.state_dict(), tmp_path / "s.pt")
    other = make_agent(algo, 3, 2, cfg, seed=5, device="cpu")
    other.load_state_dict(torch.load(tmp_path / "s.pt", weights_only=True))
    assert other.outcome_goal_index == 0 and len(other.outcomes) == len(agent.outcomes)
    x, a = torch.zeros(2, 3), torch.zeros(2, 2)
    assert torch.equal(agent.outcome_model(x, a), other.outcome_model(x, a))
    with pytest.raises(ValueError, match="outcome"):  # its modules and store are missing
        make_agent(algo, 3, 2, SMALL, device="cpu").load_state_dict(agent.state_dict())
    with pytest.raises(ValueError, match="goal_index"):
        agent.store_outcome(np.zeros(3), np.zeros(2), 0.1, goal_index=1)
    with pytest.raises(ValueError, match="finite"):
        agent.store_outcome(np.zeros(3), np.zeros(2), float("nan"), goal_index=0)
    for bad in ({"outcome_steer": -1.0}, {"outcome_steer": float("nan")}, {"outcomes_size": -5}):
        with pytest.raises(ValueError, match="outcome"):
            make_agent(algo, 3, 2, {**SMALL, **bad}, device="cpu")
    with pytest.raises(RuntimeError, match="outcome_steer"):
        make_agent(algo, 3, 2, SMALL, device="cpu").store_outcome(np.zeros(3), np.zeros(2), 0, 0)


def test_outcome_steering_waits_for_its_labelled_steps_and_stays_near_the_taken_actions():
    # As above, but guarded: no steering term before 400 labelled steps (the model is fitted
    # all along), and with a radius no actor action is near the taken one, so it never counts.
    rng = np.random.default_rng(0)
    base = {**SMALL, "outcome_steer": 1.0, "actor_lr": 3e-3, "critic_lr": 3e-3}
    waiting = make_agent("sac", 3, 2, {**base, "outcome_starts": 400}, seed=0, device="cpu")
    nowhere = make_agent("sac", 3, 2, {**base, "outcome_radius": 1e-9}, seed=0, device="cpu")
    for step in range(600):
        obs = np.array([rng.uniform(-0.6, 0.6), 0.3, -0.3])
        action = rng.uniform(-1, 1, 2)
        for agent in (waiting, nowhere):
            agent.store_outcome(obs, action, 0.8 * float(action[0]), goal_index=0)
            agent.observe(obs, action, 0.5, obs, True)
        if step == 350:
            assert "steering_loss" not in waiting.pop_losses()
    assert {"outcome_loss", "steering_loss"} <= set(waiting.pop_losses())
    assert nowhere.pop_losses()["steering_loss"] == 0.0
    obs = np.array([[g, 0.3, -0.3] for g in (-0.5, 0.5)], dtype=np.float32)
    actions = np.stack([nowhere.act(o, explore=False)[0] for o in obs])
    assert np.abs(actions - obs[:, 0] / 0.8).mean() > 0.3  # not steered onto the goal
    with pytest.raises(ValueError, match="outcome_radius"):
        make_agent("sac", 3, 2, {**SMALL, "outcome_radius": -0.1}, device="cpu")
    with pytest.raises(ValueError, match="outcome_starts"):
        make_agent("sac", 3, 2, {**SMALL, "outcome_starts": -1}, device="cpu")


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
            q = agent.critic.min(x, agent.actor(x)) if isinstance(agent.critic, TwinQ) else (
                agent.critic(x, agent.actor(x))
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


@pytest.mark.parametrize("algo", RL_ALGOS)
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
    if agent.actor_average is not None:
        agent.actor_average.load_state_dict(agent.actor.state_dict())
    d = agent.diagnostics(obs[:5], obs)
    assert d["saturated"] > 0.5 and d["preact_abs"] > 3.0
    with pytest.raises(ValueError, match="obs must be"):
        agent.diagnostics(obs[:5], obs[:, :3])
