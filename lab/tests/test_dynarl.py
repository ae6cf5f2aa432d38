"""DynARL: the augmentation wrapper, its predictors, every variant, online fine-tuning."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from tennis2d.physics import free_flight
from tennis2d_lab.agents.agent_training import AgentTrainingConfig, train_agents
from tennis2d_lab.dynamics.model_training import load_model
from tennis2d_lab.dynamics.online import FinetunedPredictor
from tennis2d_lab.experiments import rl, tables
from tennis2d_lab.experiments.runner import Run
from tennis2d_lab.experiments.specs import SPECS

TINY_AGENT = {"hidden": [32, 32], "batch_size": 16, "learning_starts": 16, "random_steps": 20}
REST = np.zeros(2, np.float32)


def _cfg(task="counter", **kw):
    return rl.resolve({"task": task, "agent": TINY_AGENT, **kw})


def _denormalise(v: np.ndarray, court) -> np.ndarray:
    f = v.reshape(-1, 4).astype(np.float64)
    return np.stack([(f[:, 0] + 1) * court.width / 2, (f[:, 1] + 1) * court.height / 2,
                     f[:, 2] * 1e3, f[:, 3] * 1e3], axis=1)  # fmt: skip


def test_true_predictions_are_the_simulators_free_flight():
    cfg = _cfg(augment={"predictor": "true"}, dynamics="extrapolation")
    env = rl.make_env(cfg)
    base = env.unwrapped
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        assert obs.shape == (56,) and env.observation_space.contains(obs)
        state = base.physics.ball_values()[:4]
        expected = np.array(free_flight(state, base.physics.params, base.court, 4))
        c = base.court
        norm = (expected * [2 / c.width, 2 / c.height, 1e-3, 1e-3] + [-1, -1, 0, 0]).ravel()
        assert np.array_equal(obs[40:], norm.astype(np.float32))  # the very same floats
        # ... and they are what the simulator then does, while the ball flies untouched.
        actual = []
        for _ in range(4):
            _, _, term, _, info = env.step(REST)
            actual.append(base.physics.ball_values()[:4])
            assert not (info["hit"] or info["bounces"] or info["net_contact"] or term)
        assert np.allclose(np.array(actual), expected, rtol=0, atol=1e-3)


def test_learnt_predictions_are_close_to_the_flight():
    cfg = _cfg(augment={"predictor": "l2cdm"})
    env = rl.make_env(cfg)
    base = env.unwrapped
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(REST)  # one step: the model's two-state history is real
    predicted = _denormalise(obs[40:], base.court)
    state = base.physics.ball_values()[:4]
    truth = np.array(free_flight(state, base.physics.params, base.court, 4))
    assert np.abs(predicted[:, :2] - truth[:, :2]).max() < 5.0  # px, over 4 steps


@pytest.mark.parametrize("row", sorted(SPECS["table-7.1"].rows))
def test_every_single_agent_variant_has_a_correct_space(row):
    spec = SPECS["table-7.1"]
    planning = ("profiles", "episodes_factor")  # how the planner schedules a row, not config
    cfg = _cfg(**{k: v for k, v in {**spec.fixed, **spec.rows[row]}.items() if k not in planning})
    env = rl.make_env(cfg)
    expected = 40 + (16 if cfg.augment else 0)
    assert env.observation_space.shape == (expected,)
    check_env(env, skip_render_check=True)


def test_the_augmented_rally_passes_pettingzoos_api_test():
    for predictor in ("true", "dm"):
        env = rl.make_env(_cfg("rally", augment={"predictor": predictor}, max_cycles=200))
        assert env.observation_space("player_0").shape == (52 + 16,)
        parallel_api_test(env, num_cycles=300)


def test_rally_gusts_change_the_wind_every_100_steps_only():
    cfg = _cfg("rally", augment={"predictor": "true"}, max_cycles=400)
    env = rl.make_env(cfg, dynamics="gusts:extrapolation")
    base = env.unwrapped
    env.reset(seed=5)
    params, changes, step = base.physics.params, [], 0
    while env.agents and step < 400:
        base.physics.set_ball_state(200.0, 450.0, 0.0, 0.0)  # keep the ball up, the rally on
        env.step({a: REST for a in env.agents})
        step += 1
        if base.physics.params != params:
            assert base.physics.params.ball_mass == params.ball_mass  # the mass is kept
            changes.append(step)
            params = base.physics.params
    assert step == 400, "the rally ended too soon"
    assert changes and all(s % 100 == 0 for s in changes)
    assert len(changes) >= 2  # three draws at 100, 200, 300: at most one may repeat the wind


def test_out_of_distribution_draws_new_parameters_each_episode():
    env = rl.make_env(_cfg(), dynamics="extrapolation")
    drawn = set()
    for seed in range(8):
        env.reset(seed=seed)
        drawn.add(env.unwrapped.physics.params)
    assert len(drawn) >= 5


@pytest.mark.parametrize("table", ["table-7.1", "table-7.3"])
def test_every_variant_trains_and_is_evaluated_both_ways(table, tmp_path):
    spec = SPECS[table]
    profile = {"seeds": 1, "episodes": 2, "eval_every": 1, "eval_episodes": 1,
               "final_eval_episodes": 2}  # fmt: skip
    if spec.protocol == "rally":
        profile["max_cycles"] = 60
    for run in tables.plan_runs(spec, profile):
        run = Run(run.id, {**run.config, "agent": TINY_AGENT})
        result = tables.execute(run, tmp_path / run.id)
        assert set(result["evaluations"]) == {"in", "out"}
        key = "average_hits" if spec.protocol == "rally" else "SR"
        assert all(key in e for e in result["evaluations"].values())


def test_finetuning_lowers_the_error_on_what_it_is_shown():
    model = load_model(rl.PRETRAINED / "dm.pt")
    pred = FinetunedPredictor(model, variant="dm", every=100, steps=50, lr=1e-3, seed=0)
    cfg = _cfg(augment={"predictor": "true"}, dynamics={"wind": 8.0, "ball_mass": 0.04})
    env = rl.make_env(cfg)
    base = env.unwrapped
    windows, nexts = [], []
    for seed in range(60):
        env.reset(seed=seed)
        window = np.array([base.physics.ball_values()[:4]] * 2)
        for _ in range(8):
            _, _, term, _, info = env.step(REST)
            state = np.array(base.physics.ball_values()[:4])
            if term or info["bounces"] or info["hit"] or info["net_contact"]:
                break
            windows.append(window.copy())
            nexts.append(state)
            window = np.stack([state, window[0]])
    w, n = np.array(windows), np.array(nexts)

    def error() -> float:
        return float(np.abs(pred.rollout(w, 1)[:, 0] - n)[:, 2:].mean())  # velocity, px/s

    before = error()
    for i in range(len(w)):
        pred.observe(w[i], n[i], label=i // 8)
    assert pred.updates > 0
    assert error() < 0.8 * before, (before, error())
    clone = FinetunedPredictor(load_model(rl.PRETRAINED / "dm.pt"), variant="dm", seed=1)
    clone.load_state_dict(pred.state_dict())
    assert np.array_equal(clone.rollout(w[:5], 4), pred.rollout(w[:5], 4))


def test_a_finetuning_run_resumes_bit_for_bit(tmp_path):
    cfg = _cfg(augment={"predictor": "l2cdm", "finetune": {"every": 40, "steps": 3}},
               episodes=6, eval_every=2, eval_episodes=1)  # fmt: skip

    def run(out, crash_at=None):
        predictor = rl.make_predictor(cfg)
        env = rl.make_env(cfg, predictor=predictor, learn=True)
        agents = rl.make_agents(cfg, env, "cpu")
        calls = []

        def evaluate_fn(policy, episode):
            calls.append(1)
            if crash_at is not None and len(calls) == crash_at:
                raise KeyboardInterrupt  # a crash between two checkpoints
            return {"AR": 0.0}

        tc = AgentTrainingConfig(episodes=6, eval_every=2, checkpoint_every=2, progress=False,
                         tensorboard=False)  # fmt: skip
        train_agents(
            env, agents, tc, out, evaluate_fn, meta=cfg.to_dict(), extras={"predictor": predictor}
        )
        return predictor

    ref = run(tmp_path / "ref")
    with pytest.raises(KeyboardInterrupt):
        run(tmp_path / "k", crash_at=3)  # dies at the evaluation after episode 4
    resumed = run(tmp_path / "k")
    assert ref.updates == resumed.updates > 0
    for a, b in zip(
        ref.model.state_dict().values(), resumed.model.state_dict().values(), strict=True
    ):
        assert torch.equal(a, b)
    assert (tmp_path / "k" / "episodes.csv").read_text() == (
        tmp_path / "ref" / "episodes.csv"
    ).read_text()


def test_bad_augment_configs_are_refused():
    with pytest.raises(ValueError, match="unknown augment key"):
        rl.resolve({"augment": {"predictor": "true", "horizon": 4}})
    with pytest.raises(ValueError, match="cannot be fine-tuned"):
        rl.resolve({"augment": {"predictor": "true", "finetune": True}})
    with pytest.raises(ValueError, match="no dynamics model"):
        rl.resolve({"augment": {"predictor": "/nonexistent/model.pt"}})
