"""The environments: Gymnasium (single agent) and PettingZoo (rally), and :func:`make_env`."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.single import MAX_EPISODE_STEPS, Tennis2DEnv

__all__ = ["RallyEnv", "Tennis2DEnv", "make_env"]


def make_env(
    task: str,
    reward: str | None = None,
    dynamics: Any = None,
    render_mode: str | None = None,
    max_cycles: int | None = None,
) -> Any:
    """A task's environment as a policy that sees one observation plays it: a single-agent task
    with its time limit (``MAX_EPISODE_STEPS``), or the rally (``max_cycles`` its length cap,
    the env's own by default). ``reward`` / ``dynamics`` None: the task's defaults."""
    options = {"reward": reward} if reward is not None else {}
    if task == "rally":
        if max_cycles is not None:
            options["max_cycles"] = max_cycles
        return RallyEnv(dynamics=dynamics, render_mode=render_mode, **options)
    if max_cycles is not None:
        raise ValueError("max_cycles is the rally's time limit; a single task has 150 steps")
    env = Tennis2DEnv(task, dynamics=dynamics, render_mode=render_mode, **options)
    return gym.wrappers.TimeLimit(env, MAX_EPISODE_STEPS)
