"""Runs of the rally played one swing per return: config, evaluation, training and reload."""

from __future__ import annotations

import numpy as np
import pytest

from tennis2d.envs.swing import RallySwings
from tennis2d.metrics import evaluate
from tennis2d_lab.experiments.config import RunConfig
from tennis2d_lab.experiments.stack import make_env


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


def test_a_swing_run_trains_evaluates_and_reloads(tmp_path):
    import torch

    from tennis2d_lab.experiments import loading, rl
    from tennis2d_lab.experiments.runner import Run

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
