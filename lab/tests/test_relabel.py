"""Target relabeling: the copies carry the new goal in every frame and the env's own reward."""

import numpy as np
import pytest
import torch

from tennis2d.envs.single import TARGET_INDEX
from tennis2d.policies import HeuristicPolicy
from tennis2d_lab.agents.agent_training import store_relabeled
from tennis2d_lab.agents.relabel import GoalRelabeler, GoalSpec, parse_strategy
from tennis2d_lab.experiments import rl


def _play(env, policy, seed, step_infos=None):
    """One episode's transitions and last info; each step's info appended to ``step_infos``."""
    obs, _ = env.reset(seed=seed)
    episode, done, info = [], False, {}
    while not done:
        action = policy(obs)
        nxt, reward, term, trunc, info = env.step(action)
        episode.append((obs, np.asarray(action), float(reward), nxt, bool(term)))
        if step_infos is not None:
            step_infos.append(dict(info))
        obs, done = nxt, term or trunc
    return episode, info


def test_relabeled_episode_is_the_episode_for_its_landing_and_the_envs_reward_elsewhere():
    cfg = rl.resolve({"task": "serve", "relabel": "future:3", "distance_scale": 100.0})
    env = rl.make_env(cfg)
    relabeler = rl.make_relabelers(cfg, env)["agent"]
    base = env.unwrapped
    episode, info = _play(env, HeuristicPolicy(env, seed=0), seed=4)
    assert info["landing_x"] is not None
    extra = relabeler.relabel(episode, info)
    assert len(extra) == 4 * len(episode)
    frames = [TARGET_INDEX + 10 * k for k in range(cfg.frame_stack)]
    for copy in range(4):
        chunk = extra[copy * len(episode) : (copy + 1) * len(episode)]
        goal = chunk[0][0][frames[0]]
        for (o, a, _r, n, d), (o0, a0, _, n0, d0) in zip(chunk, episode, strict=True):
            assert np.all(o[frames] == goal) and np.all(n[frames] == goal)
            others = np.setdiff1d(np.arange(o.size), frames)
            assert np.array_equal(o[others], o0[others]) and np.array_equal(n[others], n0[others])
            assert np.array_equal(a, a0) and d == d0
        target_x = base.x_from_obs(float(goal))
        want = base.landing_reward(info["landing_x"], target_x)
        assert chunk[-1][2] == pytest.approx(want) and all(t[2] == 0.0 for t in chunk[:-1])
        if copy == 0:  # the final strategy's copy: the landing was the goal, a perfect reward
            assert target_x == pytest.approx(info["landing_x"], abs=1e-3)
            assert chunk[-1][2] == pytest.approx(1.0, abs=1e-6)
        else:
            assert 440.0 - 1e-3 <= target_x <= 760.0 + 1e-3


def test_no_goal_achieved_no_copies_and_bad_strategies_refused():
    spec = GoalSpec((0,), lambda info: None, lambda a, d: 1.0, lambda rng: 0.0)
    obs = np.zeros(3, dtype=np.float32)
    assert GoalRelabeler(spec, "final").relabel([(obs, obs[:2], 0.0, obs, True)], {}) == []
    assert parse_strategy("final") == 0 and parse_strategy("future:4") == 4
    for bad in ("future", "future:0", "future:x", "all"):
        with pytest.raises(ValueError, match="relabel strategy"):
            parse_strategy(bad)
    with pytest.raises(ValueError, match="rally"):
        rl.resolve({"task": "rally", "relabel": "final"})


def test_relabeler_state_round_trips():
    spec = GoalSpec((0,), lambda info: 0.5, lambda a, d: 1.0, lambda rng: float(rng.uniform()))
    a, b = GoalRelabeler(spec, "future:2", seed=3), GoalRelabeler(spec, "future:2", seed=9)
    b.load_state_dict(a.state_dict())
    obs = np.zeros(2, dtype=np.float32)
    ep = [(obs, obs, 0.0, obs, True)]
    assert [t[0][0] for t in a.relabel(ep, {})] == [t[0][0] for t in b.relabel(ep, {})]


def _served_agent(relabel: str, agent: dict, step_infos: list | None = None) -> tuple:
    """A Serve run's relabeler and agent (``agent`` its config) and one oracle serve that
    lands: ``(relabeler, agent, episode, last info)``; each step's info goes to
    ``step_infos`` if given."""
    cfg = rl.resolve({"task": "serve", "relabel": relabel, "distance_scale": 100.0,
                      "agent": agent})  # fmt: skip
    env = rl.make_env(cfg)
    relabeler = rl.make_relabelers(cfg, env)["agent"]
    learner = rl.make_agents(cfg, env, device="cpu")["agent"]
    episode, info = _play(env, HeuristicPolicy(env, seed=0), seed=4, step_infos=step_infos)
    return relabeler, learner, episode, info


def test_store_relabeled_stores_each_copy_of_a_landed_episode_and_none_of_a_miss():
    relabeler, agent, episode, info = _served_agent("future:2", {})
    assert info["landing_x"] is not None
    # the copies with the landing and 2 drawn targets as goals, each a whole episode
    assert store_relabeled(agent, relabeler, episode, info) == 3 * len(episode)
    assert len(agent.buffer) == 3 * len(episode)
    frames = list(relabeler.spec.indices)
    goal = relabeler.spec.achieved(info)
    for i, (_, action, *_) in enumerate(episode):  # the first copy: the achieved goal
        expected = torch.tensor(goal, dtype=torch.float32)
        assert torch.allclose(agent.buffer.obs[i, frames], expected)
        assert np.array_equal(agent.buffer.actions[i].numpy(), action)
    assert store_relabeled(agent, relabeler, episode, {"landing_x": None}) == 0
    assert len(agent.buffer) == 3 * len(episode)
