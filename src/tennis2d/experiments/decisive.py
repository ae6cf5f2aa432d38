"""The single-agent tasks' goal as the agents are told it, and the search phase that follows a
run's training when its config asks for ``decisive_search``.

:func:`goal_spec` is what the relabeler, the outcome model and the search know of a task: the
goal is the target's x in every stacked frame, the achieved goal the landing's x, the reward
the env's own, the deciding step the first hit.

The search phase (beyond the thesis; :mod:`tennis2d.agents.decisive_search`): after training,
the best policy plays ``decisive_search.episodes`` more episodes (seeds
``2·10**9 + seed·10**6 + i``, the training dynamics, the stack the policy is evaluated in),
even ones with uniform noise of ``noise`` on its actions and odd ones with the trained agent's
own exploration; every step up to each episode's first hit is recorded, the hit labelled with
its landing. The two models are fitted on that and saved, atomically, as the run's
``search.pt``; the run's policy is then the best policy with the search at the hit
(``SearchedPolicy``). Those episodes are counted in the result (``search.episodes``): a row
with a search has played its training budget plus them. A run killed during the phase redoes
it, the same way.

The calibration phase (beyond the thesis; :mod:`tennis2d.agents.goal_calibration`), when the
config asks for ``goal_calibration``: after training, the best policy plays
``goal_calibration.episodes`` more episodes as it is evaluated (no noise; seeds
``3·10**9 + seed·10**6 + i``); each one that landed gives its first observation, the target it
was shown and its landing. The calibrator fitted on them is saved, atomically, as the run's
``calibration.pt``; the run's policy is then the best policy shown the calibrated target
(``CalibratedPolicy``). Those episodes are counted in the result (``calibration.episodes``),
as the search's are.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from tennis2d.agents.base import OffPolicyAgent, config_from_dict
from tennis2d.agents.decisive_search import MIN_LABELLED, DecisiveSearch, DecisiveSearchConfig
from tennis2d.agents.goal_calibration import (
    MIN_EPISODES,
    GaussianProcessCalibrator,
    GoalCalibrationConfig,
    GoalCalibrator,
    make_calibrator,
)
from tennis2d.agents.relabel import GoalSpec
from tennis2d.envs.single import MAX_EPISODE_STEPS, TARGET_INDEX, Tennis2DEnv
from tennis2d.experiments.config import RunConfig
from tennis2d.experiments.stack import make_env
from tennis2d.files import load_checkpoint, save_atomic

__all__ = [
    "CALIBRATION_FILE",
    "SEARCH_FILE",
    "calibration_config",
    "fit_calibration",
    "fit_search",
    "goal_spec",
    "load_calibration",
    "load_search",
    "search_config",
]

SEARCH_FILE = "search.pt"
SEARCH_EPISODE_SEED = 2 * 10**9
CALIBRATION_FILE = "calibration.pt"
CALIBRATION_EPISODE_SEED = 3 * 10**9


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
        # the step of the first hit, after which no action moves the ball (the counter, not
        # this step's ``hit``, which an action repeat's last inner step may not show)
        decisive=lambda info: int(info.get("hits", 0)) >= 1,
    )


def search_config(cfg: RunConfig) -> DecisiveSearchConfig:
    """The run's ``decisive_search`` as a config (ValueError on an unknown key or value)."""
    if cfg.decisive_search is None:
        raise ValueError("this run has no decisive_search")
    return config_from_dict(DecisiveSearchConfig, cfg.decisive_search)


def collect(
    cfg: RunConfig,
    policy: Any,
    explorer: OffPolicyAgent,
    episodes: int,
    noise: float,
    progress: bool = False,
    env: Any = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The search phase's play (see the module): observations, actions, whether each step is
    its episode's first hit, and the goal it achieved (NaN for every other step, and for a
    hit whose ball did not land). ``env``: the stack to play in (default: the run's, as it is
    evaluated), for a ``policy`` bound to one."""
    env = make_env(cfg, "train") if env is None else env
    spec = goal_spec(cfg, env)
    rng = np.random.default_rng(cfg.seed + 7_000)
    observations, actions, deciding, achieved = [], [], [], []
    bar = _bar(episodes, progress)
    for episode in range(episodes):
        obs, info = env.reset(seed=SEARCH_EPISODE_SEED + cfg.seed * 10**6 + episode)
        if hasattr(policy, "reset"):
            policy.reset()
        played: list[tuple[np.ndarray, np.ndarray]] = []
        decided = False
        for _ in range(MAX_EPISODE_STEPS):
            if episode % 2 == 0:
                action = np.asarray(policy(obs), np.float32)
                action = action + rng.uniform(-noise, noise, action.shape).astype(np.float32)
            else:
                action = explorer.act(obs, explore=True)
            action = np.clip(action, -1.0, 1.0).astype(np.float32)
            if not decided:
                played.append((np.array(obs, np.float32), action))
            obs, _, terminated, truncated, info = env.step(action)
            decided = decided or bool(spec.decisive(info))
            if terminated or truncated:
                break
        goal = spec.achieved(info)
        hit = decided and len(played) > 0
        for t, (o, a) in enumerate(played):
            last = hit and t == len(played) - 1
            observations.append(o)
            actions.append(a)
            deciding.append(last)
            achieved.append(float(goal) if last and goal is not None else np.nan)
        bar.update(1)
    bar.close()
    return (
        np.array(observations, np.float32).reshape(-1, explorer.obs_dim),
        np.array(actions, np.float32).reshape(-1, explorer.act_dim),
        np.array(deciding, bool),
        np.array(achieved, np.float64),
    )


def fit_search(
    cfg: RunConfig,
    run_dir: Path,
    policy: Any,
    explorer: OffPolicyAgent,
    progress: bool = False,
    env: Any = None,
) -> dict[str, float]:
    """Play (:func:`collect`), fit and save the run's search (``search.pt``); returns its
    figures (the held-out landing error in px)."""
    config = search_config(cfg)
    start = time.perf_counter()
    env = make_env(cfg, "train") if env is None else env
    observations, actions, deciding, achieved = collect(
        cfg, policy, explorer, config.episodes, config.noise, progress, env
    )
    labelled = int(np.isfinite(achieved).sum())
    searcher: DecisiveSearch | None = None
    if labelled < MIN_LABELLED or deciding.all():  # a policy that never hits: nothing to aim
        figures = {"fitted": 0.0, "labelled": float(labelled), "steps": float(len(deciding))}
    else:
        goal_index = goal_spec(cfg, env).indices[-1]
        searcher = DecisiveSearch(explorer.obs_dim, explorer.act_dim, goal_index, config, cfg.seed)
        generator = torch.Generator().manual_seed(cfg.seed + 7_001)
        figures = {"fitted": 1.0} | searcher.fit(
            observations, actions, deciding, achieved, generator
        )
        if "held_out_median_error" in figures:  # observation units → px
            base: Tennis2DEnv = env.unwrapped
            error = figures.pop("held_out_median_error")
            figures["held_out_median_error_px"] = base.x_from_obs(error) - base.x_from_obs(0.0)
    figures |= {"episodes": float(config.episodes), "seconds": time.perf_counter() - start}
    _save_fitted(run_dir / SEARCH_FILE, "search", searcher, figures, config)
    return figures


def _save_fitted(
    path: Path,
    key: str,
    fitted: torch.nn.Module | GaussianProcessCalibrator | None,
    figures: dict[str, float],
    config: DecisiveSearchConfig | GoalCalibrationConfig,
) -> None:
    """A phase's file, atomically: what it fitted (None: nothing), its figures, its settings."""
    state = {
        key: None if fitted is None else fitted.state_dict(),
        "figures": figures,
        "config": _settings(config),
    }
    save_atomic(state, path)


# Settings added after files were first saved, written only when they differ from these
# defaults, so that the files saved before still match.
_SETTINGS_OMITTED_WHEN_DEFAULT = {GoalCalibrationConfig: {"ensemble": 1, "model": "mlp"}}


def _settings(config: DecisiveSearchConfig | GoalCalibrationConfig) -> str:
    """The settings a search or calibrator was fitted with, as saved beside it (JSON)."""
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
    if blob.get("config", settings) != settings:  # (the first search files had no settings)
        raise ValueError(
            f"{path} was fitted with other {key} settings ({blob['config']}) than these "
            f"({settings}): fit it anew in another directory"
        )
    return blob


def load_search(cfg: RunConfig, run_dir: Path, obs_dim: int, act_dim: int) -> DecisiveSearch | None:
    """The fitted search a run saved (``search.pt``); None where its policy never hit the ball
    often enough to fit one (its figures say ``fitted`` 0)."""
    config = search_config(cfg)
    blob = _fitted(run_dir, SEARCH_FILE, "decisive_search", _settings(config), "search")
    if blob.get("search") is None:
        return None
    goal_index = goal_spec(cfg, make_env(cfg, "train")).indices[-1]
    searcher = DecisiveSearch(obs_dim, act_dim, goal_index, config, cfg.seed)
    try:
        searcher.load_state_dict(blob["search"])
    except (KeyError, RuntimeError) as e:
        raise ValueError(
            f"{Path(run_dir) / SEARCH_FILE} does not hold this run's search: {e}"
        ) from e
    return searcher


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
        obs, info = env.reset(seed=CALIBRATION_EPISODE_SEED + cfg.seed * 10**6 + episode)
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
        calibrator = make_calibrator(starts.shape[1], indices, config, cfg.seed)
        generator = torch.Generator().manual_seed(cfg.seed + 7_002)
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
    calibrator = make_calibrator(obs_dim, indices, config, cfg.seed)
    try:
        calibrator.load_state_dict(blob["calibrator"])
    except (KeyError, RuntimeError) as e:
        path = Path(run_dir) / CALIBRATION_FILE
        raise ValueError(f"{path} does not hold this run's calibrator: {e}") from e
    return calibrator


def _bar(total: int, progress: bool, desc: str = "search phase") -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="ep", disable=not progress, leave=False)
