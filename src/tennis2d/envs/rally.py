"""The cooperative two-racket rally as a PettingZoo environment (thesis §4.3).

::

    from tennis2d import rally_v0

    env = rally_v0.parallel_env(reward="counter_hit", dynamics="gusts")
    observations, infos = env.reset(seed=0)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

``rally_v0.env(...)`` is the AEC version of the same game.

Agents ``player_0`` (left racket) and ``player_1`` (right racket) each send a
``Box(-1, 1, (2,))`` action ``(torque, force)`` with the single-agent conventions (positive
torque clockwise, positive force to the right, for both rackets). Each observes
``Box(-5, 5, (13,))``: the ball (x, y, vx, vy, spin), then its own racket (x, vx, angle,
angular velocity), then the other racket, scaled like the single-agent observation. A racket's
angle is 0 when it points at the net.

Rewards by name (``reward=``): ``counter_hit`` (default; +1 to a hitter once the other racket
returns its ball) or ``drop`` (+1 to a hitter whose ball lands within 120 px of the other
racket's centre). The rally ends like tennis (``tasks.RallyTask``); ``max_cycles`` (3000 control
steps = 200 s) truncates. ``infos[agent]`` carries the step's events, the rally's ``hits`` so far
and the ``params`` in force (one dict shared by both agents): ``hitters`` (rackets that touched
the ball, in order), ``returns``, ``bounces`` (side 0 = left, 1 = right, and x), ``net_contact``,
``net_pass`` (+1 / -1: crossed the net rightwards / leftwards), ``outcome``, ``loser``,
``server``. ``reset(options={"params": {...}})`` starts the rally with the given physical
parameters. The rally's out-of-distribution setting of the thesis is
``dynamics="gusts"``: the wind re-drawn every 100 control steps, the mass kept.

**Mirror** (``mirror=True``, beyond the thesis): the court is symmetric about the net, so
``player_1`` may see and act in ``player_0``'s frame — its observation reflected through the net
(x, horizontal velocities, angles and spins negated, :data:`~tennis2d.envs.common.BALL_MIRROR`)
and its action ``(torque, force)`` read in the reflected frame (both negated before they reach
the physics). Then a right player's situation looks exactly like the left player's reflected
one, and one policy can play both sides (self-play; ``RallyEnv.mirror`` says which frame).
"""

from __future__ import annotations

import functools
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils import parallel_to_aec, wrappers

from tennis2d.envs.common import (
    BALL_MIRROR,
    OBS_BOUND,
    RACKET_MIRROR,
    ObservationUnits,
    check_action,
    params_from_options,
)
from tennis2d.envs.rendering import Renderer, check_render_mode
from tennis2d.params import make_schedule
from tennis2d.physics import CourtConfig, Physics
from tennis2d.rewards import rally_reward
from tennis2d.tasks import RallyTask

__all__ = ["RallyEnv", "env", "parallel_env", "raw_env"]

MAX_CYCLES = 3000


class RallyEnv(ParallelEnv):
    """Two rackets keep one ball in play. See the module docstring."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["human", "rgb_array"],
        "name": "tennis2d_rally_v0",
        "render_fps": 15,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        reward: Any = "counter_hit",
        dynamics: Any = None,
        render_mode: str | None = None,
        max_cycles: int = MAX_CYCLES,
        court: CourtConfig | None = None,
        mirror: bool = False,
    ) -> None:
        check_render_mode(render_mode, self.metadata["render_modes"])
        if int(max_cycles) != max_cycles or max_cycles < 1:
            raise ValueError(f"max_cycles must be a positive integer, got {max_cycles!r}")
        self.court = court = court or CourtConfig()
        self.task = RallyTask(court)
        self.reward_fn = rally_reward(reward)
        self.schedule = make_schedule(dynamics)
        self.physics = Physics(court, n_rackets=2)
        self.render_mode = render_mode
        self.max_cycles = int(max_cycles)
        self.mirror = bool(mirror)
        self._mirror = np.array(BALL_MIRROR + RACKET_MIRROR + RACKET_MIRROR, dtype=np.float32)
        self.possible_agents = ["player_0", "player_1"]
        self.agents: list[str] = []
        self._obs_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (13,), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._renderer: Renderer | None = None
        self._steps = 0
        self.units = ObservationUnits(court, divide_racket=True)
        self.np_random, _ = gymnasium.utils.seeding.np_random(None)

    @property
    def elapsed_steps(self) -> int:
        """Control steps played in this rally."""
        return self._steps

    @functools.cache  # noqa: B019 - the spaces are fixed per agent
    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Box:
        return self._act_space

    def _observe(self, ball_state: tuple[float, ...]) -> dict[str, np.ndarray]:
        units = self.units
        ball = units.ball(ball_state)
        rackets = [units.racket(self.physics.racket_values(i)) for i in range(2)]
        obs = {
            agent: units.array(ball + rackets[i] + rackets[1 - i])
            for i, agent in enumerate(self.possible_agents)
        }
        if self.mirror:  # player_1 sees the court reflected through the net (an exact negation)
            obs["player_1"] *= self._mirror
        return obs

    def _infos(self, events: dict[str, Any]) -> dict[str, dict[str, Any]]:
        events["hits"] = self.task.hits
        events["params"] = self.physics.params
        # Both agents see the same events: one dict, shared (copy it before changing it).
        return dict.fromkeys(self.agents, events)

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self.np_random, _ = gymnasium.utils.seeding.np_random(seed)
        params = params_from_options(options)
        self.agents = list(self.possible_agents)
        # A fresh world per rally: nothing carries over from the last one but the RNG.
        drawn = self.schedule.reset(self.np_random)
        self.physics = Physics(self.court, params or drawn, n_rackets=2)
        self.task.reset(self.physics, self.np_random)
        self._steps = 0
        if self.render_mode == "human":
            self.render()
        empty = {
            "hitters": [], "returns": [], "bounces": [], "net_contact": False, "net_pass": 0,
            "outcome": "",
            "loser": None, "server": self.task.server,
        }  # fmt: skip
        return self._observe(self.physics.ball_values()), self._infos(empty)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("step() called on a finished rally; call reset() first")
        if set(actions) != set(self.agents):
            raise ValueError(
                f"actions must have exactly the keys {self.agents}, got {sorted(actions)}"
            )
        physics = self.physics
        for i, agent in enumerate(self.possible_agents):
            try:
                torque, force = check_action(actions[agent])
            except ValueError as e:
                raise ValueError(f"{agent}: {e}") from None
            if self.mirror and i == 1:  # an action in the reflected frame, back to the world's
                torque, force = -torque, -force
            physics.set_action(i, torque, force)
        contacts = physics.step()
        self._steps += 1
        ball = physics.ball_values()
        ev = self.task.update(physics, contacts, ball)
        rewards = {
            agent: float(self.reward_fn(i, ev.returns, ev.returned, ev.drops))
            for i, agent in enumerate(self.possible_agents)
        }
        if self.schedule.within_episodes:
            new = self.schedule.after_step(self._steps, physics.params, self.np_random)
            if new is not None:
                physics.set_params(new)
        terminated = ev.terminated
        truncated = not terminated and self._steps >= self.max_cycles
        observations = self._observe(ball)
        infos = self._infos({
            "hitters": ev.hits, "returns": ev.returns, "bounces": ev.bounces,
            "net_contact": ev.net_contact, "net_pass": ev.net_pass, "outcome": ev.outcome,
            "loser": ev.loser,
            "server": self.task.server,
        })  # fmt: skip
        terminations = {agent: terminated for agent in self.agents}
        truncations = {agent: truncated for agent in self.agents}
        if self.render_mode == "human":
            self.render()
        if terminated or truncated:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.court, self.render_mode, self.metadata["render_fps"])
        return self._renderer.render(self.physics, None, self._steps / self.max_cycles)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def parallel_env(preset: str | None = None, **kwargs: Any) -> Any:
    """The rally as a PettingZoo ParallelEnv (keywords as :class:`RallyEnv`); ``preset="thesis"``:
    the author's rally (:class:`~tennis2d.envs.thesis_rally.ThesisRallyEnv`)."""
    if preset == "thesis":
        from tennis2d.envs.thesis_rally import ThesisRallyEnv

        return ThesisRallyEnv(**kwargs)
    if preset not in (None, "v1"):
        raise ValueError(f"unknown preset {preset!r}; known: ['v1', 'thesis']")
    return RallyEnv(**kwargs)


def raw_env(**kwargs: Any) -> Any:
    """The rally as an AEC environment without PettingZoo's checking wrappers."""
    return parallel_to_aec(RallyEnv(**kwargs))


def env(**kwargs: Any) -> Any:
    """The rally as an AEC environment, with PettingZoo's standard wrappers."""
    return wrappers.OrderEnforcingWrapper(raw_env(**kwargs))
