"""n-step returns: the transitions, the online queue, the agents' buffers and targets."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tennis2d.agents import make_agent
from tennis2d.agents.agent_training import store_relabeled
from tennis2d.agents.nstep import NStepQueue, n_step_transitions
from tennis2d.agents.relabel import GoalRelabeler, GoalSpec

SMALL = {"hidden": [32, 32], "batch_size": 16, "learning_starts": 16, "random_steps": 0}
RL_ALGOS = ["ddpg", "sac", "td3"]


def _episode(length: int, terminal: bool, seed: int = 0) -> list:
    """Transitions whose obs / next_obs carry the step index in entry 0, rewards 1, 2, 3, ..."""
    rng = np.random.default_rng(seed)
    return [
        (np.array([t, rng.random()], np.float32), rng.uniform(-1, 1, 2).astype(np.float32),
         float(t + 1), np.array([t + 1, rng.random()], np.float32),
         terminal and t == length - 1)
        for t in range(length)
    ]  # fmt: skip


def test_n_step_transitions_sum_the_discounted_rewards_and_stop_at_the_end():
    out = n_step_transitions(_episode(5, terminal=True), 3, 0.5)
    # r_t + γ r_{t+1} + γ² r_{t+2}, cut at the terminal step.
    assert [o[2] for o in out] == [1 + 1 + 0.75, 2 + 1.5 + 1, 3 + 2 + 1.25, 4 + 2.5, 5]
    assert [int(o[3][0]) for o in out] == [3, 4, 5, 5, 5]  # bootstrapped from s_{t+k}
    assert [o[4] for o in out] == [False, False, True, True, True]
    assert [o[5] for o in out] == [3, 3, 3, 2, 1]
    assert [int(o[0][0]) for o in out] == [0, 1, 2, 3, 4]  # each keeps its own s_t and a_t
    # A window never runs past a terminal transition.
    first, second = _episode(2, terminal=False)
    cut = n_step_transitions([(*first[:4], True), second], 2, 1.0)
    assert cut[0][2] == 1.0 and cut[0][5] == 1 and cut[0][4]
    # n = 1 is the transitions themselves.
    one = n_step_transitions(_episode(4, terminal=True), 1, 0.9)
    assert [(o[2], o[5]) for o in one] == [(1.0, 1), (2.0, 1), (3.0, 1), (4.0, 1)]


@pytest.mark.parametrize("terminal", [True, False])
@pytest.mark.parametrize("n", [1, 3, 20])
def test_the_online_queue_releases_exactly_the_episodes_n_step_transitions(terminal, n):
    episode = _episode(11, terminal)
    queue = NStepQueue(n, 0.9)
    released = []
    for transition in episode:
        released += queue.push(transition)
        assert len(queue) < n  # nothing is held once its window is known
    if terminal:
        assert len(queue) == 0  # a terminal transition releases everything
    released += queue.flush()
    expected = n_step_transitions(episode, n, 0.9)
    assert len(released) == len(expected) == 11
    for got, want in zip(released, expected, strict=True):
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[3], want[3])
        assert got[2] == pytest.approx(want[2]) and got[4:] == want[4:]


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "3"])
def test_a_bad_n_step_is_refused(bad):
    with pytest.raises(ValueError, match="n_step must be an integer"):
        NStepQueue(bad, 0.9)
    with pytest.raises(ValueError, match="n_step must be an integer"):
        make_agent("ddpg", 3, 2, {**SMALL, "n_step": bad})
    with pytest.raises(ValueError, match="gamma must be in"):
        make_agent("sac", 3, 2, {**SMALL, "gamma": 1.5})


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_an_n_step_agent_stores_n_step_transitions_and_its_targets_use_their_horizon(
    algo, tmp_path
):
    agent = make_agent(algo, 2, 2, {**SMALL, "n_step": 3, "gamma": 0.5}, seed=0, device="cpu")
    agent.start_episode(0, 2)
    for transition in _episode(5, terminal=False):  # an episode cut by its time limit
        agent.observe(*transition)
    assert len(agent.buffer) == 3  # the last two still wait for successors
    with pytest.raises(RuntimeError, match="end_episode"):
        agent.state_dict()  # a checkpoint now would lose them
    agent.end_episode()
    assert len(agent.buffer) == 5
    assert agent.buffer.rewards[:5].tolist() == [2.75, 4.5, 6.25, 6.5, 5.0]
    assert agent.buffer.horizons[:5].tolist() == [3.0, 3.0, 3.0, 2.0, 1.0]
    assert agent.buffer.next_obs[:5, 0].tolist() == [3.0, 4.0, 5.0, 5.0, 5.0]
    batch = agent.sample_batch()
    assert torch.equal(agent.bootstrap_discount(batch), 0.5**batch.horizons)
    # The horizons are training state.
    torch.save(agent.state_dict(), tmp_path / "s.pt")
    other = make_agent(algo, 2, 2, {**SMALL, "n_step": 3, "gamma": 0.5}, seed=5, device="cpu")
    other.load_state_dict(torch.load(tmp_path / "s.pt", weights_only=True))
    assert torch.equal(other.buffer.horizons[:5], agent.buffer.horizons[:5])
    # A whole unexperienced episode (a relabeled copy) is stored as its n-step transitions.
    agent.store_episode(_episode(4, terminal=True, seed=1))
    assert agent.buffer.rewards[5:9].tolist() == [2.75, 4.5, 5.0, 4.0]
    assert agent.buffer.dones[5:9].tolist() == [0.0, 1.0, 1.0, 1.0]
    # One-step (the default): one transition stored per observation, the float γ as before.
    plain = make_agent(algo, 2, 2, {**SMALL, "gamma": 0.5}, device="cpu")
    for transition in _episode(5, terminal=False):
        plain.observe(*transition)
    assert len(plain.buffer) == 5 and plain.buffer.horizons[:5].tolist() == [1.0] * 5
    assert plain.bootstrap_discount(plain.sample_batch()) == 0.5


def test_a_checkpoint_from_before_n_step_loads_as_one_step():
    agent = make_agent("ddpg", 2, 2, SMALL, device="cpu")
    for transition in _episode(6, terminal=True):
        agent.observe(*transition)
    state = agent.state_dict()
    del state["buffer"]["horizons"]
    other = make_agent("ddpg", 2, 2, SMALL, seed=3, device="cpu")
    other.load_state_dict(state)
    assert torch.equal(other.buffer.rewards[:6], agent.buffer.rewards[:6])
    assert other.buffer.horizons[:6].tolist() == [1.0] * 6


@pytest.mark.parametrize("algo", RL_ALGOS)
def test_with_n_at_the_episode_length_the_first_step_learns_the_final_reward_directly(algo):
    # Episodes of 6 steps, reward 1 at the last only, γ = 1: every step's value is 1. With
    # n = 6 each transition's target is its reward sum (its window reaches the terminal step),
    # so the critic fits 1 at the first step without waiting for bootstrapping; with n = 1 the
    # first step's target is the critic's own estimate of the next state, and after the same
    # updates it is still far from 1.
    errors = {}
    for n in (1, 6):
        cfg = {**SMALL, "critic_lr": 3e-3, "actor_lr": 1e-4, "n_step": n, "tau": 0.005}
        agent = make_agent(algo, 7, 2, cfg, seed=0, device="cpu")
        rng = np.random.default_rng(0)
        for episode in range(100):
            agent.start_episode(episode, 100)
            for t in range(6):
                obs, next_obs = np.eye(7, dtype=np.float32)[t], np.eye(7, dtype=np.float32)[t + 1]
                agent.observe(obs, rng.uniform(-1, 1, 2), float(t == 5), next_obs, t == 5)
            agent.end_episode()
        critic = getattr(agent.critic, "q1", agent.critic)
        with torch.no_grad():
            x = torch.as_tensor(np.eye(7, dtype=np.float32)[:1].repeat(64, 0))
            a = torch.as_tensor(rng.uniform(-1, 1, (64, 2)), dtype=torch.float32)
            errors[n] = float((critic(x, a) - 1.0).abs().mean())
    assert errors[6] < 0.1
    assert errors[1] > 0.3  # 0.5-0.94 over seeds 0-3 of each algorithm; n = 6: below 0.01


def test_relabeled_copies_are_stored_as_n_step_episodes():
    spec = GoalSpec(indices=(1,), achieved=lambda info: info.get("x"),
                    reward=lambda achieved, goal: float(achieved == goal),
                    sample=lambda rng: 0.25)  # fmt: skip
    relabeler = GoalRelabeler(spec, "future:1", seed=0)
    agent = make_agent("sac", 2, 2, {**SMALL, "n_step": 2}, device="cpu")
    episode = [(*t[:2], 0.0, *t[3:]) for t in _episode(3, terminal=True)]
    assert store_relabeled(agent, relabeler, episode, {"x": 0.5}) == 6
    # Two copies of 3 steps: the achieved goal's (reward 1 at the end), then the drawn one's.
    assert agent.buffer.rewards[:6].tolist() == [0.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    assert agent.buffer.horizons[:6].tolist() == [2.0, 2.0, 1.0, 2.0, 2.0, 1.0]
    assert agent.buffer.obs[:3, 1].tolist() == [0.5] * 3  # the goal entry replaced


def test_the_trainer_refuses_one_n_step_agent_for_two_players(tmp_path):
    from tennis2d.agents.agent_training import AgentTrainingConfig, train_agents
    from tennis2d.experiments import rl

    env = rl.make_env(rl.resolve({"task": "rally", "max_cycles": 60}))
    shared = make_agent("sac", env.observation_space("player_0").shape[0], 2,
                        {**SMALL, "n_step": 2}, device="cpu")  # fmt: skip
    config = AgentTrainingConfig(episodes=1, eval_every=0, tensorboard=False, progress=False)
    with pytest.raises(ValueError, match="one stream of transitions per agent"):
        train_agents(env, {"player_0": shared, "player_1": shared}, config, tmp_path)
