"""Tennis2D single-agent tasks as a Gymnasium environment.

Registered ids: ``Tennis2D/Serve-v1``, ``Tennis2D/Counter-v1``, ``Tennis2D/Smash-v1`` (v1: success
is the ball touching the drawn target; v0 counted only centres within 20 px)::

    import gymnasium as gym
    import tennis2d  # registers the ids

    env = gym.make("Tennis2D/Counter-v1", reward="rbf", dynamics="extrapolation")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

**Action** ``Box(-1, 1, (2,), float32)``: ``(torque, force)`` as fractions of the racket's
limits; positive torque turns clockwise, positive force pushes right (thesis convention).
Values outside [-1, 1] are clipped; a wrong shape or a NaN/inf raises ``ValueError``.

**Observation** ``Box(-5, 5, (10,), float32)``, each entry scaled to about [-1, 1]:

===== ============================ ==========================================
index quantity                     scaling
===== ============================ ==========================================
0, 1  ball x, y                    ``x / 400 - 1``, ``y / 300 - 1``
2, 3  ball vx, vy                  ``/ 1000`` px/s
4     ball angular velocity        ``/ 50`` rad/s (counter-clockwise +)
5     racket pivot x               ``x / 400 - 1``
6     racket vx                    ``/ max_speed`` (300 px/s)
7     racket angle                 ``/ angle_limit`` (0 = pointing at the net)
8     racket angular velocity      ``/ max_angular_speed`` (8 rad/s)
9     target x                     ``x / 400 - 1``
===== ============================ ==========================================

**Reward**: ``reward=`` one of ``linear``, ``polynomial``, ``rbf`` (``rewards.py``) of
``d = |x_target - x_drop| / distance_scale``, given when the ball lands right of the net after
the agent's hit; 0 otherwise. ``distance_scale`` (px, > 0; default 400, the half-court width, as
in the thesis) sets how sharply the reward falls off around the target.

**Success**: the landing ball touches the drawn target, a 40 × 12 px rectangle on the floor
(:class:`tennis2d.tasks.Target`): its centre lands within 30 px of the target's centre.

**Episode end**: see ``tasks.py``. ``info["outcome"]`` says why (``landed``,
``hit_before_bounce``, ``double_bounce``, ``own_side``, ``no_hit``, ``out``, ``rest``);
``max_episode_steps`` (150 control steps = 10 s) truncates.

**Dynamics**: ``dynamics=`` anything :func:`tennis2d.params.make_schedule` accepts — a set name
such as ``"extrapolation"`` draws new parameters every episode; ``info["params"]`` holds the
:class:`~tennis2d.physics.PhysicalParams` in force.

**Reset options**: ``options={"params": {...}}`` plays that episode with the given physical
parameters (a dict of :class:`~tennis2d.physics.PhysicalParams` fields or an instance) in place
of the schedule's draw.

**Info** at every step: ``hit``, ``bounces``, ``net_contact``, ``ceiling_contact``, ``net_pass``,
``landing_x``, ``success``, ``outcome`` (this step's events), ``hits``, ``ever_net_pass``,
``target_x``, ``params``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tennis2d.envs.common import OBS_BOUND, ObservationUnits, check_action, params_from_options
from tennis2d.envs.rendering import Renderer, check_render_mode
from tennis2d.params import make_schedule
from tennis2d.physics import CourtConfig, Physics
from tennis2d.rewards import single_reward
from tennis2d.tasks import SingleEvents, make_task

__all__ = ["MAX_EPISODE_STEPS", "TARGET_INDEX", "Tennis2DEnv"]

MAX_EPISODE_STEPS = 150
TARGET_INDEX = 9  # the observation entry that holds the target's x (the task's goal)


class Tennis2DEnv(gym.Env):
    """One racket on the left against a task on the right. See the module docstring."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 15}

    def __init__(
        self,
        task: str = "serve",
        reward: Any = "rbf",
        dynamics: Any = None,
        render_mode: str | None = None,
        court: CourtConfig | None = None,
        distance_scale: float = 400.0,
    ) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.court = court = court or CourtConfig()
        self.task = make_task(task, court, distance_scale)
        self.reward_fn = single_reward(reward)
        self.schedule = make_schedule(dynamics)
        self.physics = Physics(court, n_rackets=1)
        self.render_mode = render_mode
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (10,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._renderer: Renderer | None = None
        self._steps = 0
        self._max_steps = MAX_EPISODE_STEPS
        self.units = ObservationUnits(court)

    @property
    def elapsed_steps(self) -> int:
        """Control steps played in this episode."""
        return self._steps

    # -- the goal, for relabeling (the target is the task's goal) ---------------------------
    def x_to_obs(self, x: float) -> float:
        """A court x (px) in observation units, as the target's entry shows it."""
        return self.units.x_to_obs(x)

    def x_from_obs(self, value: float) -> float:
        """The court x (px) of an observation-unit x."""
        return self.units.x_from_obs(value)

    def landing_reward(self, landing_x: float, target_x: float) -> float:
        """The reward this environment pays for a landing at ``landing_x`` on ``target_x``."""
        return float(self.reward_fn(self.task.distance(landing_x, target_x)))

    def sample_target_x(self, rng: np.random.Generator) -> float:
        """A target x drawn like the task draws it at reset."""
        return float(rng.uniform(*self.task.target_range))

    # -- observation --------------------------------------------------------------------
    def _observe(self, ball: tuple[float, ...]) -> np.ndarray:
        units = self.units
        racket = units.racket(self.physics.racket_values(0))
        return units.array((*units.ball(ball), *racket, units.x_to_obs(self.task.target_x)))

    def _info(self, ev: SingleEvents | None) -> dict[str, Any]:
        task = self.task
        info = ev.as_info() if ev is not None else SingleEvents().as_info()
        info["hits"] = task.hits
        info["ever_net_pass"] = task.passed_net
        info["target_x"] = task.target_x
        info["params"] = self.physics.params
        return info

    # -- Gymnasium API ------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        params = params_from_options(options)
        # A fresh world per episode: PyMunk's contact and joint caches carry nothing over, so an
        # episode depends on its seed alone, whatever ran before it.
        drawn = self.schedule.reset(self.np_random)  # drawn even when overridden: same RNG stream
        self.physics = Physics(self.court, params or drawn, n_rackets=1)
        self.task.reset(self.physics, self.np_random)
        self._steps = 0
        if self.render_mode == "human":
            self.render()
        return self._observe(self.physics.ball_values()), self._info(None)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        torque, force = check_action(action)
        physics = self.physics
        physics.set_action(0, torque, force)
        contacts = physics.step()
        self._steps += 1
        ball = physics.ball_values()
        ev = self.task.update(physics, contacts, ball)
        reward = 0.0
        if ev.landing_x is not None:
            reward = self.landing_reward(ev.landing_x, self.task.target_x)
        if self.schedule.within_episodes:
            new = self.schedule.after_step(self._steps, physics.params, self.np_random)
            if new is not None:
                physics.set_params(new)
        if self.render_mode == "human":
            self.render()
        # Gymnasium's TimeLimit (max_episode_steps at registration) truncates.
        return self._observe(ball), reward, ev.terminated, False, self._info(ev)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.court, self.render_mode, self.metadata["render_fps"])
        return self._renderer.render(self.physics, self.task.target, self._steps / self._max_steps)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
