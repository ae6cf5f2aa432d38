"""One swing per return (tennis2d.envs.swing): the rally's turns (RallySwings) and the
single-agent tasks' one swing per episode (TaskSwing)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.swing import LATEST_SWING, RallySwings, TaskSwing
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
    with pytest.raises(ValueError, match="dagger"):  # its expert is the rally's oracle
        RunConfig.from_dict({"task": "counter", "style": "swing", "algo": "dagger"})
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


def test_swing_oracle_rallies_and_resumes_exactly():
    from tennis2d.envs.swing import SwingOracle

    env = RallySwings(RallyEnv(mirror=True, max_cycles=300))
    oracle = SwingOracle(env, seed=0)
    hits = []
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        oracle.reset()
        while True:
            obs, reward, terminated, truncated, info = env.step(oracle(obs))
            if terminated or truncated:
                break
        hits.append(info["hits"])
    # Random swings return about one ball in two rallies; the oracle keeps 20 s rallies going
    # (the search's float rounding may differ between CPUs, hence a margin, not a count).
    assert sum(hits) >= 10, hits
    # Its state (the search's random stream, the last swings) resumes it exactly.
    env.reset(seed=7)
    oracle.reset()
    oracle(None)
    state = oracle.state_dict()
    other = SwingOracle(env, seed=99)
    other.load_state_dict(state)
    assert other.plan() == oracle.plan()


def test_a_recording_has_a_frame_per_control_step(tmp_path):
    from tennis2d.video import record_episode

    env = RallySwings(RallyEnv(mirror=True, max_cycles=60, render_mode="rgb_array"))
    rng = np.random.default_rng(0)
    out = record_episode(env, lambda obs: rng.uniform(-1, 1, 6), tmp_path / "r.gif", scale=4)
    steps = env.base.elapsed_steps
    assert out["frames"] == 1 + steps + 8  # the reset, every control step, the held outcome


@pytest.mark.parametrize("algo", ["sac", "dagger"])
def test_a_swing_run_trains_evaluates_and_reloads(algo, tmp_path):
    import torch

    from tennis2d.experiments import rl
    from tennis2d.experiments.runner import Run

    agent = {"hidden": [16, 16], "batch_size": 4, "learning_starts": 4}
    agent |= {"expert_episodes": 1} if algo == "dagger" else {"random_steps": 2}
    cfg = {"task": "rally", "style": "swing", "self_play": True, "algo": algo, "episodes": 2,
           "eval_every": 1, "eval_episodes": 1, "final_eval_episodes": 2, "max_cycles": 80,
           "agent": agent}  # fmt: skip
    result = rl.execute(Run("r", cfg), tmp_path)
    m = result["evaluations"]["in"]
    assert m["episodes"] == 2 and m["min_hits"] <= m["average_hits"] <= m["max_hits"]
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert list(state["agents"]) == ["agent"]  # one learner for both rackets
    assert state["agents"]["agent"]["buffer"]["size"] > 0
    if algo == "dagger":  # the oracle's search stream travels with the run
        assert "expert" in state["extras"]
    policy, _ = rl.load_run(tmp_path)
    env = make_env(rl.read_run_config(tmp_path))
    obs, _ = env.reset(seed=0)
    action = policy(obs)
    assert action.shape == (6,) and np.all(np.abs(action) <= 1)


# -- one swing per episode in the single-agent tasks -------------------------------------------
def _task_swing(task: str, render_mode: str | None = None) -> TaskSwing:
    import gymnasium as gym

    from tennis2d.envs.single import MAX_EPISODE_STEPS, Tennis2DEnv

    base = Tennis2DEnv(task, render_mode=render_mode)
    return TaskSwing(gym.wrappers.TimeLimit(base, MAX_EPISODE_STEPS))


@pytest.mark.parametrize(("task", "seed"), [("serve", 0), ("serve", 2), ("smash", 1)])
def test_task_swing_plays_the_heuristic_plan_as_one_step(task, seed):
    """The heuristic's plan, given as an action, lands where the heuristic's own episode does:
    the same controller and search box, played out in one agent step."""
    from tennis2d.policies import HeuristicPolicy

    env = _task_swing(task)
    plain = env.env  # the task with its time limit, played step by step by the heuristic
    obs, _ = plain.reset(seed=seed)
    heuristic = HeuristicPolicy(plain, seed=seed)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = plain.step(heuristic(obs))
        total += reward
        if terminated or truncated:
            break
    plan, steps = heuristic._plan, plain.unwrapped.elapsed_steps
    landing, success = info["landing_x"], info["success"]
    obs, _ = env.reset(seed=seed)
    obs, reward, terminated, truncated, info = env.step(env.action_of(plan))
    assert (terminated, truncated) == (True, False)
    assert info["control_steps"] == steps and info["success"] == success
    # The action is float32: the plan's x and angle differ by ~1e-5, the landing by < 0.01 px.
    # (Whether the heuristic's search lands this serve may differ between CPUs; that the swing
    # replays its episode does not.)
    assert (info["landing_x"] is None) == (landing is None)
    if landing is not None:
        assert info["landing_x"] == pytest.approx(landing, abs=0.01)
    assert reward == pytest.approx(total, abs=1e-4)


@pytest.mark.filterwarnings("ignore:.*different from the unwrapped version")  # it is a wrapper
def test_task_swing_api_and_bad_actions():
    from gymnasium.utils.env_checker import check_env

    env = _task_swing("counter")
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    for bad in (np.zeros(5), [0, 0, math.nan, 0, 0, 0]):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    obs, reward, terminated, truncated, info = env.step(np.zeros(6))  # still playable
    assert terminated and obs.shape == env.observation_space.shape
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6))
    # Random swings mostly miss: the reward is the task's, 0 unless the ball lands over.
    rng = np.random.default_rng(0)
    rewards = []
    for seed in range(30):
        env.reset(seed=seed)
        rewards.append(env.step(rng.uniform(-1, 1, 6))[1])
    assert all(0.0 <= r <= 1.0 for r in rewards) and min(rewards) == 0.0


def test_a_task_swing_run_relabels_trains_and_records(tmp_path):
    import torch

    from tennis2d.experiments import rl
    from tennis2d.experiments.runner import Run
    from tennis2d.video import record_episode

    cfg = {"task": "serve", "style": "swing", "algo": "sac", "episodes": 6, "relabel": "final",
           "eval_every": 3, "eval_episodes": 2, "final_eval_episodes": 3,
           "agent": {"hidden": [16, 16], "batch_size": 4, "learning_starts": 4}}  # fmt: skip
    run_cfg = RunConfig.from_dict(cfg)
    assert run_cfg.agent["random_steps"] == 40  # one agent step per episode: warm up in episodes
    env = make_env(run_cfg)
    assert env.action_space.shape == (6,)
    result = rl.execute(Run("s", cfg), tmp_path)
    assert result["evaluations"]["in"]["episodes"] == 3
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    # One transition per episode, and its relabeled copy where the ball landed over the net.
    assert 6 <= state["agents"]["agent"]["buffer"]["size"] <= 12
    policy, _ = rl.load_run(tmp_path)
    env = make_env(rl.read_run_config(tmp_path), render_mode="rgb_array")
    out = record_episode(env, policy, tmp_path / "s.gif", scale=4)
    # The reset, every control step of the swing, the held outcome.
    assert out["frames"] == 1 + env.unwrapped.elapsed_steps + 8
