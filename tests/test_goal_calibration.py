"""Goal calibration: the inverse of a policy's aim error, the policy that plays through it, the
phase that fits it after training, and its files."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from tennis2d.agents.goal_calibration import (
    MIN_EPISODES,
    CalibratedPolicy,
    GoalCalibrationConfig,
    GoalCalibrator,
)
from tennis2d.cli import main
from tennis2d.experiments import rl
from tennis2d.experiments.decisive import (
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
    with pytest.raises(ValueError, match="one or the other"):
        rl.resolve({"task": "serve", "goal_calibration": {}, "decisive_search": {}})
    with pytest.raises(ValueError, match="single-agent tasks"):
        rl.resolve({"task": "rally", "goal_calibration": {}})
    assert "goal_calibration" not in rl.resolve({"task": "serve"}).to_dict()  # old runs unchanged


SHIPPED_SERVE = rl.PRETRAINED / "agents" / "serve"


def test_the_phase_fits_saves_and_reloads_a_calibrator_of_real_serves(tmp_path):
    # The shipped Serve agent lands nearly every serve: real starts, shown and achieved goals.
    shipped = rl.read_run_config(SHIPPED_SERVE)
    cfg = replace(shipped, goal_calibration={"episodes": 48, "fit_steps": 50})
    policy, _ = rl.load_run(SHIPPED_SERVE, cfg=shipped)
    env = rl.make_env(cfg, "train")
    starts, achieved, shown = collect_starts(cfg, policy, 48, env=env)
    assert len(achieved) >= MIN_EPISODES and starts.shape == (len(achieved), 40)
    assert np.allclose(starts[:, 9], shown)  # the goal entry of the newest frame
    figures = fit_calibration(cfg, tmp_path, policy, env=env)
    assert figures["fitted"] == 1.0 and figures["landed"] == len(achieved)
    assert figures["policy_median_error_px"] > 0.0
    calibrator = load_calibration(cfg, tmp_path, 40)
    assert calibrator is not None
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
    ensemble = GoalCalibrator(6, GOALS, GoalCalibrationConfig(fit_steps=2000, ensemble=3))
    ensemble.fit(*_episodes(2000, 0), torch.Generator().manual_seed(0))
    for a, b in zip(lone.net.parameters(), ensemble.net.parameters(), strict=True):
        assert torch.equal(a, b)  # the same seed, split and batches as the lone one
    # each member as a lone calibrator (the ensemble's standardisation, the member's weights)
    state = ensemble.state_dict()
    alone = []
    for k in range(3):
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
