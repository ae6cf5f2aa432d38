"""A single-agent task as a goal-conditioned environment (the target is the goal), for HER.

Stable-Baselines3's ``HerReplayBuffer`` (and other hindsight libraries) expect the convention
that Gymnasium-Robotics' ``GoalEnv`` set: a ``Dict`` observation with ``observation``,
``achieved_goal`` and ``desired_goal``, and a vectorised ``compute_reward(achieved_goal,
desired_goal, info)`` that gives the environment's reward. Registered as
``Tennis2D/ServeGoal-v1``, ``Tennis2D/CounterGoal-v1`` and ``Tennis2D/SmashGoal-v1``::

    import gymnasium as gym
    import tennis2d
    from stable_baselines3 import TD3, HerReplayBuffer

    env = gym.make("Tennis2D/CounterGoal-v1", distance_scale=100.0)
    model = TD3("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={"goal_selection_strategy": "final"})

**Observation** (all float32, in the observation units of :mod:`tennis2d.envs.single`):

=================== ======= ===================================================================
key                 shape   meaning
=================== ======= ===================================================================
``observation``     (9,)    the task's observation without its target entry
``desired_goal``    (2,)    ``(target x, 1)``
``achieved_goal``   (2,)    ``(landing x, 1)`` on the step the ball lands right of the net after
                            the agent's hit; ``(ball x, 0)`` on every other step
=================== ======= ===================================================================

The second entry says whether a landing happened: the task pays once, at the landing, so the
achieved goal of any other step is no goal at all. ``compute_reward`` pays the task's reward of
the two x's where both flags are 1 and 0 elsewhere; the step's reward *is* that value.

**Strategy**: our reward is paid on the last step only, so the goal an episode achieved is its
final one. Use HER's ``goal_selection_strategy="final"``: "future" and "episode" mostly pick
mid-flight steps, whose flag-0 goals teach nothing (they are refused no reward, just useless).
The library's own agents relabel without this wrapper (``--relabel``,
:mod:`tennis2d_lab.agents.relabel`), with every stacked frame's target replaced.

The goals are float32, so a reward recomputed from them differs from the underlying
:class:`~tennis2d.envs.single.Tennis2DEnv`'s float64 reward by float32 rounding (~1e-7).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tennis2d.envs.common import OBS_BOUND
from tennis2d.envs.single import TARGET_INDEX, Tennis2DEnv

__all__ = ["TargetGoalEnv"]

_OBS_KEEP = np.array([i for i in range(10) if i != TARGET_INDEX])


class TargetGoalEnv(gym.Env):
    """A :class:`Tennis2DEnv` whose target is a goal. Arguments are ``Tennis2DEnv``'s.

    ``unwrapped`` of this env has ``compute_reward``, which is how SB3 recognises a goal env, so
    it owns its task env rather than wrapping it.
    """

    metadata: ClassVar[dict[str, Any]] = Tennis2DEnv.metadata

    def __init__(self, task: str = "counter", **kwargs: Any) -> None:
        self.task_env = Tennis2DEnv(task, **kwargs)
        self.render_mode = self.task_env.render_mode
        goal = spaces.Box(
            np.array([-OBS_BOUND, 0.0], np.float32), np.array([OBS_BOUND, 1.0], np.float32)
        )
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.Box(-OBS_BOUND, OBS_BOUND, (len(_OBS_KEEP),), np.float32),
                "achieved_goal": goal,
                "desired_goal": goal,
            }
        )
        self.action_space = self.task_env.action_space

    def _goal_obs(self, obs: np.ndarray, landing_x: float | None) -> dict[str, np.ndarray]:
        landed = landing_x is not None
        achieved = (self.task_env.x_to_obs(landing_x), 1.0) if landed else (obs[0], 0.0)
        return {
            "observation": obs[_OBS_KEEP],
            "achieved_goal": np.array(achieved, dtype=np.float32),
            "desired_goal": np.array((obs[TARGET_INDEX], 1.0), dtype=np.float32),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        obs, info = self.task_env.reset(seed=seed, options=options)
        return self._goal_obs(obs, None), info

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        obs, _, terminated, truncated, info = self.task_env.step(action)
        goal_obs = self._goal_obs(obs, info["landing_x"])
        reward = float(
            self.compute_reward(goal_obs["achieved_goal"], goal_obs["desired_goal"], info)
        )
        return goal_obs, reward, terminated, truncated, info

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any
    ) -> np.ndarray | float:
        """The task's reward of each (achieved, desired) pair: ``(..., 2)`` arrays, broadcast.

        ``info`` is not used (the goals carry all the reward depends on)."""
        achieved = np.asarray(achieved_goal, dtype=np.float64)
        desired = np.asarray(desired_goal, dtype=np.float64)
        if achieved.shape[-1:] != (2,) or desired.shape[-1:] != (2,):
            raise ValueError(
                f"goals must have a last axis of 2 (x, flag); got {achieved.shape}, {desired.shape}"
            )
        achieved, desired = np.broadcast_arrays(achieved, desired)
        shape = achieved.shape[:-1]
        achieved, desired = achieved.reshape(-1, 2), desired.reshape(-1, 2)
        rewards = np.zeros(len(achieved))
        env = self.task_env
        for i in np.flatnonzero((achieved[:, 1] > 0.5) & (desired[:, 1] > 0.5)):
            landing, target = env.x_from_obs(achieved[i, 0]), env.x_from_obs(desired[i, 0])
            rewards[i] = env.landing_reward(landing, target)
        return rewards.reshape(shape) if shape else float(rewards[0])

    def render(self) -> np.ndarray | None:
        return self.task_env.render()

    def close(self) -> None:
        self.task_env.close()
