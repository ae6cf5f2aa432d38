"""The environments: Gymnasium (single agent) and PettingZoo (rally), and :func:`make_env`."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.single import MAX_EPISODE_STEPS, Tennis2DEnv
from tennis2d.envs.thesis import ThesisEnv

__all__ = ["PRESETS", "RallyEnv", "Tennis2DEnv", "ThesisEnv", "make_env", "task_env"]

# ``v1``: our system (the default); ``thesis``: the system the thesis's numbers were made in,
# from its author's published code (docs/thesis-preset.md).
PRESETS = ("v1", "thesis")


def _check_preset(preset: str | None) -> str:
    preset = "v1" if preset is None else preset
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; known: {list(PRESETS)}")
    return preset


def task_env(task: str, preset: str | None = None, **kwargs: Any) -> gym.Env:
    """The single-agent task ``task`` of ``preset`` (what ``gym.make("Tennis2D/<Task>-v1",
    preset=...)`` builds): :class:`Tennis2DEnv` or :class:`ThesisEnv`, given ``kwargs``."""
    if _check_preset(preset) == "thesis":
        return ThesisEnv(task, **kwargs)
    return Tennis2DEnv(task, **kwargs)


def make_env(
    task: str,
    reward: str | None = None,
    dynamics: Any = None,
    render_mode: str | None = None,
    max_cycles: int | None = None,
    preset: str | None = None,
) -> Any:
    """A task's environment as a policy that sees one observation plays it: a single-agent task
    with its time limit (``MAX_EPISODE_STEPS``), or the rally (``max_cycles`` its length cap,
    the env's own by default). ``reward`` / ``dynamics`` None: the task's defaults; ``preset``
    ``"thesis"``: the author's system (its episodes end within 150 decisions by themselves)."""
    options = {"reward": reward} if reward is not None else {}
    if _check_preset(preset) == "thesis":
        if task == "rally" or max_cycles is not None:
            raise ValueError("the thesis preset has no rally yet: serve, counter or smash")
        return ThesisEnv(task, dynamics=dynamics, render_mode=render_mode, **options)
    if task == "rally":
        if max_cycles is not None:
            options["max_cycles"] = max_cycles
        return RallyEnv(dynamics=dynamics, render_mode=render_mode, **options)
    if max_cycles is not None:
        raise ValueError("max_cycles is the rally's time limit; a single task has 150 steps")
    env = Tennis2DEnv(task, dynamics=dynamics, render_mode=render_mode, **options)
    return gym.wrappers.TimeLimit(env, MAX_EPISODE_STEPS)
