"""Goal calibration, the one phase that may follow a run's training (beyond the thesis).

:func:`goal_spec` is what the relabeler and the calibrator know of a task: the goal is the
target's x in every stacked frame, the achieved goal the landing's x, the reward the env's own.

When a run config asks for ``goal_calibration`` (:mod:`tennis2d_lab.agents.goal_calibration`),
the best policy plays ``goal_calibration.episodes`` more episodes after training, as it is
evaluated (no noise; the run's calibration episodes, :mod:`tennis2d_lab.experiments.seeds`);
each one that landed gives its first observation, the target it was shown and its landing.
The calibrator fitted on them is saved, atomically, as the run's ``calibration.pt``; the run's
policy is then the best policy shown the calibrated target (``CalibratedPolicy``). Those
episodes are counted in the result (``calibration.episodes``). A run killed during the phase
redoes it, the same way.

The phase has the protocol every post-training phase would have (:class:`Phase`): its run
config key, the file it saves, ``fit`` (play, fit, save; its figures) and ``wrap`` (the policy
with what was fitted, or as it is).
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from tennis2d.envs.single import MAX_EPISODE_STEPS, TARGET_INDEX, Tennis2DEnv
from tennis2d.files import load_checkpoint, save_atomic
from tennis2d_lab.agents.base import config_from_dict
from tennis2d_lab.agents.goal_calibration import (
    MIN_EPISODES,
    CalibratedPolicy,
    GaussianProcessCalibrator,
    GoalCalibrationConfig,
    GoalCalibrator,
    make_calibrator,
)
from tennis2d_lab.agents.relabel import GoalSpec
from tennis2d_lab.experiments.config import RunConfig
from tennis2d_lab.experiments.stack import make_env

__all__ = [
    "CALIBRATION_FILE",
    "GOAL_CALIBRATION",
    "PHASES",
    "Phase",
    "calibration_config",
    "collect_starts",
    "fit_calibration",
    "goal_spec",
    "load_calibration",
]

CALIBRATION_FILE = "calibration.pt"


def goal_spec(cfg: RunConfig, env: Any) -> GoalSpec:
    """What the agents are told of a single-agent task's goal (see the module docstring)."""
    base: Tennis2DEnv = env.unwrapped
    frame = base.observation_space.shape[0]
    return GoalSpec(
        indices=tuple(k * frame + TARGET_INDEX for k in range(cfg.frame_stack)),
        achieved=lambda info: (
            None if info.get("landing_x") is None else base.x_to_obs(info["landing_x"])
        ),
        reward=lambda achieved, desired: base.landing_reward(
            base.x_from_obs(achieved), base.x_from_obs(desired)
        ),
        sample=lambda rng: base.x_to_obs(base.sample_target_x(rng)),
    )


def _save_fitted(
    path: Path,
    key: str,
    fitted: torch.nn.Module | GaussianProcessCalibrator | None,
    figures: dict[str, float],
    config: GoalCalibrationConfig,
) -> None:
    """The phase's file, atomically: what it fitted (None: nothing), its figures, its settings."""
    state = {
        key: None if fitted is None else fitted.state_dict(),
        "figures": figures,
        "config": _settings(config),
    }
    save_atomic(state, path)


# Settings added after files were first saved, written only when they differ from these
# defaults, so that the files saved before still match.
_SETTINGS_OMITTED_WHEN_DEFAULT = {GoalCalibrationConfig: {"ensemble": 1, "model": "mlp"}}


def _settings(config: GoalCalibrationConfig) -> str:
    """The settings a calibrator was fitted with, as saved beside it (JSON)."""
    settings = dataclasses.asdict(config)
    for key, default in _SETTINGS_OMITTED_WHEN_DEFAULT.get(type(config), {}).items():
        if settings[key] == default:
            del settings[key]
    return json.dumps(settings, sort_keys=True)


def _fitted(run_dir: Path, name: str, key: str, settings: str, phase: str) -> dict[str, Any]:
    """The saved phase file ``name`` of a run, refused if fitted with other settings than
    ``settings`` (its ``key``: the run config key that names them)."""
    path = Path(run_dir) / name
    if not path.exists():
        raise FileNotFoundError(f"no {name} in {run_dir}: its {phase} phase has not run")
    blob = load_checkpoint(path)
    if blob.get("config", settings) != settings:
        raise ValueError(
            f"{path} was fitted with other {key} settings ({blob['config']}) than these "
            f"({settings}): fit it anew in another directory"
        )
    return blob


def calibration_config(cfg: RunConfig) -> GoalCalibrationConfig:
    """The run's ``goal_calibration`` as a config (ValueError on an unknown key or value)."""
    if cfg.goal_calibration is None:
        raise ValueError("this run has no goal_calibration")
    return config_from_dict(GoalCalibrationConfig, cfg.goal_calibration)


def collect_starts(
    cfg: RunConfig, policy: Any, episodes: int, progress: bool = False, env: Any = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The calibration phase's play (see the module): of each episode that achieved a goal,
    its first observation, the goal it achieved and the goal it was shown."""
    env = make_env(cfg, "train") if env is None else env
    spec = goal_spec(cfg, env)
    starts, achieved, shown = [], [], []
    bar = _bar(episodes, progress, "calibration phase")
    for episode in range(episodes):
        obs, info = env.reset(seed=cfg.seeds.first_calibration_episode + episode)
        if hasattr(policy, "reset"):
            policy.reset()
        first = np.array(obs, np.float32)
        for _ in range(MAX_EPISODE_STEPS):
            obs, _, terminated, truncated, info = env.step(np.asarray(policy(obs), np.float32))
            if terminated or truncated:
                break
        goal = spec.achieved(info)
        if goal is not None:
            starts.append(first)
            achieved.append(float(goal))
            shown.append(float(first[spec.indices[-1]]))
        bar.update(1)
    bar.close()
    dim = int(np.prod(env.observation_space.shape))
    return (
        np.array(starts, np.float32).reshape(-1, dim),
        np.array(achieved, np.float64),
        np.array(shown, np.float64),
    )


def fit_calibration(
    cfg: RunConfig, run_dir: Path, policy: Any, progress: bool = False, env: Any = None
) -> dict[str, float]:
    """Play (:func:`collect_starts`), fit and save the run's calibrator
    (``calibration.pt``); returns its figures (held-out errors in px)."""
    config = calibration_config(cfg)
    start = time.perf_counter()
    env = make_env(cfg, "train") if env is None else env
    starts, achieved, shown = collect_starts(cfg, policy, config.episodes, progress, env)
    calibrator: GoalCalibrator | GaussianProcessCalibrator | None = None
    figures: dict[str, float] = {"landed": float(len(achieved))}
    if len(achieved) < MIN_EPISODES:  # a policy that never lands: nothing to calibrate
        figures["fitted"] = 0.0
    else:
        indices = goal_spec(cfg, env).indices
        calibrator = make_calibrator(starts.shape[1], indices, config, cfg.seeds.calibrator)
        generator = torch.Generator().manual_seed(cfg.seeds.calibrator_batches)
        figures["fitted"] = 1.0
        base: Tennis2DEnv = env.unwrapped
        for key, value in calibrator.fit(starts, achieved, shown, generator).items():
            if key.endswith("median_error"):  # observation units → px
                figures[f"{key}_px"] = base.x_from_obs(value) - base.x_from_obs(0.0)
            else:
                figures[key] = value
    figures |= {"episodes": float(config.episodes), "seconds": time.perf_counter() - start}
    _save_fitted(run_dir / CALIBRATION_FILE, "calibrator", calibrator, figures, config)
    return figures


def load_calibration(
    cfg: RunConfig, run_dir: Path, obs_dim: int
) -> GoalCalibrator | GaussianProcessCalibrator | None:
    """The calibrator a run saved (``calibration.pt``); None where its policy landed too
    rarely to fit one (its figures say ``fitted`` 0)."""
    config = calibration_config(cfg)
    blob = _fitted(run_dir, CALIBRATION_FILE, "goal_calibration", _settings(config), "calibration")
    if blob.get("calibrator") is None:
        return None
    indices = goal_spec(cfg, make_env(cfg, "train")).indices
    calibrator = make_calibrator(obs_dim, indices, config, cfg.seeds.calibrator)
    try:
        calibrator.load_state_dict(blob["calibrator"])
    except (KeyError, RuntimeError) as e:
        path = Path(run_dir) / CALIBRATION_FILE
        raise ValueError(f"{path} does not hold this run's calibrator: {e}") from e
    return calibrator


def _bar(total: int, progress: bool, desc: str = "calibration phase") -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="ep", disable=not progress, leave=False)


def wrap_calibrated(cfg: RunConfig, phase_dir: Path, policy: Any, obs_dim: int) -> Any:
    """``policy`` shown the calibrated target (``phase_dir``'s ``calibration.pt``), or as it
    is where the phase fitted nothing."""
    calibrator = load_calibration(cfg, phase_dir, obs_dim)
    return policy if calibrator is None else CalibratedPolicy(policy, calibrator)


@dataclass(frozen=True)
class Phase:
    """A phase that follows training: its run config ``key``, the ``file`` it saves in the
    run's directory, where the result keeps its figures (``figures_key``) and the name of
    the policy it plays (``policy_name``); ``fit(cfg, out_dir, policy, progress, env)``
    plays, fits and saves, returning its figures; ``wrap(cfg, phase_dir, policy, obs_dim)``
    is the policy with what it fitted."""

    key: str
    file: str
    figures_key: str
    policy_name: str
    fit: Callable[..., dict[str, float]]
    wrap: Callable[[RunConfig, Path, Any, int], Any]


GOAL_CALIBRATION = Phase(
    "goal_calibration", CALIBRATION_FILE, "calibration", "calibrated", fit_calibration,
    wrap_calibrated,
)  # fmt: skip
PHASES: dict[str, Phase] = {GOAL_CALIBRATION.key: GOAL_CALIBRATION}
