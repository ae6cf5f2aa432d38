"""Goal calibration: the inverse of a policy's aim error, the policy that plays through it, the
phase that fits it after training, and its files."""

from __future__ import annotations

import functools
import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from tennis2d.cli import main
from tennis2d.files import load_checkpoint, save_atomic
from tennis2d_lab.agents.goal_calibration import (
    MIN_EPISODES,
    CalibratedPolicy,
    GaussianProcessCalibrator,
    GoalCalibrationConfig,
    GoalCalibrator,
    make_calibrator,
)
from tennis2d_lab.experiments import loading, rl
from tennis2d_lab.experiments.calibration import (
    CALIBRATION_FILE,
    collect_starts,
    fit_calibration,
    load_calibration,
)

GOALS = (2, 5)  # a goal entry in each of two stacked frames of 3 entries


def _aim(starts: np.ndarray, shown: np.ndarray) -> np.ndarray:
    """A policy's achieved goal: the shown one, off by an error that depends on the start."""
    return shown + 0.3 * starts[:, 0] - 0.2 * starts[:, 1] ** 2


def _episodes(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    starts = rng.uniform(-1.0, 1.0, (n, 6)).astype(np.float32)
    shown = rng.uniform(-0.5, 0.5, n)
    starts[:, list(GOALS)] = shown[:, None]  # every frame shows the same goal
    return starts, _aim(starts, shown), shown


@functools.cache  # one fit (about 6 s) shared by the tests that only read it
def _fitted(n: int = 2000) -> tuple[GoalCalibrator, dict[str, float]]:
    calibrator = GoalCalibrator(6, GOALS, GoalCalibrationConfig(fit_steps=2000))
    figures = calibrator.fit(*_episodes(n, 0), torch.Generator().manual_seed(0))
    return calibrator, figures


def test_the_calibrator_learns_to_show_the_goal_that_lands_on_the_wanted_one():
    calibrator, figures = _fitted()
    starts, _, _ = _episodes(500, 1)
    wanted = np.random.default_rng(2).uniform(-0.3, 0.3, 500)
    shown = calibrator.shown_goal(starts, wanted)
    plain_error = np.abs(_aim(starts, wanted) - wanted)  # showing the wanted goal itself
    calibrated_error = np.abs(_aim(starts, shown) - wanted)
    assert np.median(plain_error) > 0.1  # the aim error is there to undo
    assert np.median(calibrated_error) < 0.1 * np.median(plain_error)
    assert figures["held_out_median_error"] < 0.1 * figures["policy_median_error"]
    assert figures["fitted_episodes"] == 1800  # a tenth held out


def test_a_shown_goal_stays_within_the_goals_shown_while_fitting():
    calibrator, _ = _fitted()
    starts, _, _ = _episodes(4, 3)
    shown = calibrator.shown_goal(starts, np.array([-5.0, 5.0, 0.0, 0.0]))
    assert shown.min() >= -0.5 and shown.max() <= 0.5


def test_the_calibrated_policy_shows_one_goal_in_every_frame_until_reset():
    calibrator, _ = _fitted()
    seen: list[np.ndarray] = []

    def policy(obs):
        seen.append(obs.copy())
        return np.zeros(2, np.float32)

    calibrated = CalibratedPolicy(policy, calibrator)
    first, _, _ = _episodes(2, 4)
    first[:, list(GOALS)] = 0.1  # the wanted goal, as the env shows it
    calibrated.reset()
    calibrated(first[0])
    later = first[0].copy()
    later[0] += 0.5  # the ball moved; the wanted goal is still in the goal entries
    calibrated(later)
    expected = calibrator.shown_goal(first[0], 0.1)[0]
    for obs in seen:
        assert obs[list(GOALS)] == pytest.approx([expected] * 2, abs=1e-6)
    assert abs(expected - 0.1) > 1e-3  # it does show another goal than the wanted one
    calibrated.reset()  # a new episode: its own start decides
    calibrated(first[1])
    assert seen[-1][GOALS[0]] == pytest.approx(calibrator.shown_goal(first[1], 0.1)[0], abs=1e-6)


def test_bad_calibration_data_and_settings_are_refused():
    calibrator = GoalCalibrator(6, GOALS, GoalCalibrationConfig())
    starts, achieved, shown = _episodes(40, 5)
    gen = torch.Generator().manual_seed(0)
    with pytest.raises(ValueError, match=f">= {MIN_EPISODES} episodes"):
        calibrator.fit(starts[:10], achieved[:10], shown[:10], gen)
    with pytest.raises(ValueError, match="one achieved and one shown"):
        calibrator.fit(starts, achieved[:-1], shown, gen)
    achieved[3] = np.nan
    with pytest.raises(ValueError, match="finite"):
        calibrator.fit(starts, achieved, shown, gen)
    with pytest.raises(ValueError, match="outside an observation"):
        GoalCalibrator(6, (2, 6), GoalCalibrationConfig())
    with pytest.raises(ValueError, match="episodes must be"):
        GoalCalibrationConfig(episodes=5)
    with pytest.raises(ValueError, match="unknown GoalCalibrationConfig key"):
        rl.resolve({"task": "serve", "goal_calibration": {"epsiodes": 100}})
    with pytest.raises(ValueError, match="single-agent tasks"):
        rl.resolve({"task": "rally", "goal_calibration": {}})
    assert "goal_calibration" not in rl.resolve({"task": "serve"}).to_dict()  # old runs unchanged


SHIPPED_SERVE = rl.PRETRAINED / "agents" / "serve"


def test_the_phase_fits_saves_and_reloads_a_calibrator_of_real_serves(tmp_path):
    # The shipped Serve agent lands nearly every serve: real starts, shown and achieved goals.
    shipped = loading.read_run_config(SHIPPED_SERVE)
    cfg = replace(shipped, goal_calibration={"episodes": 48, "fit_steps": 50})
    policy, _ = loading.load_run(
        SHIPPED_SERVE, cfg=replace(shipped, goal_calibration=None)
    )  # plain
    env = rl.make_env(cfg, "train")
    starts, achieved, shown = collect_starts(cfg, policy, 48, env=env)
    assert len(achieved) >= MIN_EPISODES and starts.shape == (len(achieved), 40)
    assert np.allclose(starts[:, 9], shown)  # the goal entry of the newest frame
    figures = fit_calibration(cfg, tmp_path, policy, env=env)
    assert figures["fitted"] == 1.0 and figures["landed"] == len(achieved)
    assert figures["policy_median_error_px"] > 0.0
    calibrator = load_calibration(cfg, tmp_path, 40)
    assert isinstance(calibrator, GoalCalibrator)
    # an MLP's settings are saved as before the gp model existed, so older files still match
    assert "model" not in json.loads(load_checkpoint(tmp_path / CALIBRATION_FILE)["config"])
    again = fit_calibration(cfg, tmp_path / "again", policy, env=env)
    assert again["held_out_median_error_px"] == figures["held_out_median_error_px"]  # seeded
    other = rl.resolve({**cfg.to_dict(), "goal_calibration": {"episodes": 48, "fit_steps": 60}})
    with pytest.raises(ValueError, match="other goal_calibration settings"):
        load_calibration(other, tmp_path, 40)
    (tmp_path / CALIBRATION_FILE).write_bytes(b"\x00garbage")
    with pytest.raises(ValueError):
        load_calibration(cfg, tmp_path, 40)


def test_cli_calibrate_evaluates_a_finished_run_with_and_without(tmp_path, capsys):
    run = tmp_path / "run"
    tiny = {"hidden": [32, 32], "batch_size": 16, "learning_starts": 16, "random_steps": 20}
    assert main(["train", "serve", "--episodes", "2", "--eval-every", "2", "--eval-episodes", "1",
                 "--final-eval-episodes", "2", "--agent", json.dumps(tiny),
                 "--out", str(run)]) == 0  # fmt: skip
    capsys.readouterr()
    (run / "checkpoint.pt").unlink()  # the calibration plays the kept policy alone
    out = tmp_path / "calibrated"
    assert main(["calibrate", str(run), "--out", str(out), "--calibration-episodes", "32",
                 "--episodes", "3"]) == 0  # fmt: skip
    result = json.loads((out / "result.json").read_text())
    assert result["plain"]["episodes"] == 3 and result["calibration"]["episodes"] == 32
    # an untrained policy lands too rarely to calibrate: said, and nothing is pretended
    assert result["calibration"]["fitted"] == 0.0 and "calibrated" not in result
    assert "too few landed episodes" in capsys.readouterr().out
    assert not (run / CALIBRATION_FILE).exists()  # nothing written into the run


def test_an_ensemble_shows_its_members_mean_and_its_first_member_is_the_lone_calibrator():
    lone, _ = _fitted()
    ensemble = GoalCalibrator(6, GOALS, GoalCalibrationConfig(fit_steps=2000, ensemble=2))
    ensemble.fit(*_episodes(2000, 0), torch.Generator().manual_seed(0))
    for a, b in zip(lone.net.parameters(), ensemble.net.parameters(), strict=True):
        assert torch.equal(a, b)  # the same seed, split and batches as the lone one
    # each member as a lone calibrator (the ensemble's standardisation, the member's weights)
    state = ensemble.state_dict()
    alone = []
    for k in range(2):
        prefix = "net." if k == 0 else f"members.{k - 1}."
        member = GoalCalibrator(6, GOALS, GoalCalibrationConfig())
        member.load_state_dict(
            {name: v for name, v in state.items() if "." not in name}
            | {"net." + name[len(prefix):]: v for name, v in state.items()
               if name.startswith(prefix)}
        )  # fmt: skip
        alone.append(member)
    starts, _, _ = _episodes(50, 6)
    wanted = np.full(50, 0.1)
    goals = np.array([m.shown_goal(starts, wanted) for m in alone])
    low, high = ensemble.shown_range.tolist()
    free = ((goals > low + 1e-6) & (goals < high - 1e-6)).all(axis=0)  # no member clamped:
    assert free.sum() >= 40  # the mean of their goals is the goal of their mean
    together = ensemble.shown_goal(starts, wanted)
    assert together[free] == pytest.approx(goals.mean(axis=0)[free], abs=1e-5)
    assert not np.allclose(alone[1].shown_goal(starts, wanted), alone[0].shown_goal(starts, wanted))
    with pytest.raises(ValueError, match="ensemble must be"):
        GoalCalibrationConfig(ensemble=0)


def _gp(n: int = 300, seed: int = 0) -> tuple[GaussianProcessCalibrator, dict[str, float]]:
    calibrator = make_calibrator(6, GOALS, GoalCalibrationConfig(model="gp"), seed=seed)
    assert isinstance(calibrator, GaussianProcessCalibrator)
    figures = calibrator.fit(*_episodes(n, 0), torch.Generator().manual_seed(0))
    return calibrator, figures


def test_a_gp_calibrator_learns_the_inverse_from_a_few_hundred_episodes():
    calibrator, figures = _gp(300)
    starts, _, _ = _episodes(500, 1)
    wanted = np.random.default_rng(2).uniform(-0.3, 0.3, 500)
    shown = calibrator.shown_goal(starts, wanted)
    plain_error = np.abs(_aim(starts, wanted) - wanted)
    calibrated_error = np.abs(_aim(starts, shown) - wanted)
    assert np.median(plain_error) > 0.1
    assert np.median(calibrated_error) < 0.05 * np.median(plain_error)
    assert figures["fitted_episodes"] == 270  # a tenth held out
    assert figures["held_out_median_error"] < 0.05 * figures["policy_median_error"]
    # the repeated goal entries enter once; the inputs that vary all do
    assert calibrator.state_dict()["columns"].tolist() == [0, 1, 2, 3, 4]
    far = calibrator.shown_goal(starts[:2], np.array([-5.0, 5.0]))
    assert far.min() >= -0.5 and far.max() <= 0.5  # within the goals shown while fitting
    again, _ = _gp(300)
    assert np.array_equal(again.shown_goal(starts, wanted), shown)  # deterministic


def test_the_gp_calibrators_own_prediction_is_scikit_learns():
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern

    calibrator = make_calibrator(6, GOALS, GoalCalibrationConfig(model="gp", held_out=0.0))
    starts, achieved, shown = _episodes(200, 7)
    calibrator.fit(starts, achieved, shown, torch.Generator().manual_seed(0))
    s = {k: v.numpy() for k, v in calibrator.state_dict().items()}
    correction = shown - achieved
    y = (correction - correction.mean()) / correction.std()
    # scikit-learn given the fitted hyperparameters (the white noise as its alpha) and no
    # optimiser: the same posterior mean from its own code
    kernel = ConstantKernel(float(s["amplitude"])) * Matern(s["length_scale"], nu=2.5)
    reference = GaussianProcessRegressor(kernel, alpha=float(s["noise"]), optimizer=None)
    reference.fit(s["inputs"], y)
    probe, _, _ = _episodes(50, 8)
    wanted = np.random.default_rng(9).uniform(-0.2, 0.2, 50)
    x = probe.astype(np.float64)
    x[:, list(GOALS)] = wanted[:, None]
    z = (x[:, s["columns"]] - s["input_mean"]) / s["input_std"]
    expected = np.clip(wanted + reference.predict(z) * correction.std() + correction.mean(),
                       *s["shown_range"])  # fmt: skip
    assert calibrator.shown_goal(probe, wanted) == pytest.approx(expected, abs=1e-7)


def test_a_gp_calibrator_saves_and_reloads_and_refuses_what_is_not_its_state(tmp_path):
    calibrator, _ = _gp(120)
    save_atomic({"calibrator": calibrator.state_dict()}, tmp_path / "c.pt")
    loaded = GaussianProcessCalibrator(6, GOALS, GoalCalibrationConfig(model="gp"))
    loaded.load_state_dict(load_checkpoint(tmp_path / "c.pt")["calibrator"])
    starts, _, _ = _episodes(20, 3)
    assert np.array_equal(loaded.shown_goal(starts, 0.1), calibrator.shown_goal(starts, 0.1))
    with pytest.raises(RuntimeError, match="not been fitted"):
        GaussianProcessCalibrator(6, GOALS, GoalCalibrationConfig(model="gp")).shown_goal(
            starts, 0.1
        )
    state = calibrator.state_dict()
    with pytest.raises(RuntimeError, match="not a gp calibrator"):
        loaded.load_state_dict({k: v for k, v in state.items() if k != "alpha"})
    with pytest.raises(RuntimeError, match="does not fit"):
        loaded.load_state_dict({**state, "alpha": state["alpha"][:-1]})
    with pytest.raises(RuntimeError, match="does not fit"):  # another observation's goal
        GaussianProcessCalibrator(6, (1, 4), GoalCalibrationConfig(model="gp")).load_state_dict(
            state
        )
    with pytest.raises(RuntimeError, match="not finite"):
        loaded.load_state_dict({**state, "alpha": state["alpha"] * np.nan})
    with pytest.raises(RuntimeError, match="positive"):
        loaded.load_state_dict({**state, "length_scale": -state["length_scale"]})
    mlp = GoalCalibrator(6, GOALS, GoalCalibrationConfig())
    with pytest.raises(RuntimeError):  # an MLP's file is refused by the GP and back
        loaded.load_state_dict(mlp.state_dict())
    with pytest.raises(RuntimeError):
        mlp.load_state_dict(state)


def test_gp_settings_are_checked_and_old_mlp_files_keep_their_settings():
    with pytest.raises(ValueError, match="unknown goal_calibration model"):
        GoalCalibrationConfig(model="forest")
    with pytest.raises(ValueError, match="ensemble must be 1"):
        GoalCalibrationConfig(model="gp", ensemble=5)
    same = np.zeros((40, 6), np.float32)  # every episode alike: no input varies
    gp = make_calibrator(6, GOALS, GoalCalibrationConfig(model="gp"))
    with pytest.raises(ValueError, match="nothing to fit"):
        gp.fit(same, np.zeros(40), np.full(40, 0.1), torch.Generator().manual_seed(0))
    policy, _ = loading.load_run(SHIPPED_SERVE)  # the shipped Serve agent plays with a GP
    assert isinstance(policy, CalibratedPolicy)
    assert isinstance(policy.calibrator, GaussianProcessCalibrator)
    assert rl.resolve({"task": "serve", "goal_calibration": {"model": "gp"}}).goal_calibration == {
        "model": "gp"
    }
