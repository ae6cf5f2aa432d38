"""Paid at the release: a single-agent task whose episode ends once its ball is out of the
racket's reach for good, with the reward of where that free flight lands.

::

    from tennis2d.envs.release import ReleaseEnd
    from tennis2d.envs.single import Tennis2DEnv

    env = ReleaseEnd(Tennis2DEnv("serve"))

Beyond the thesis, for training only. In Serve, Counter and Smash the reward comes once, when
the ball lands, some 15-25 control steps after the agent's hit; nothing the agent does after
the ball has left its racket's reach can change where it lands. A critic learning by one-step
targets then has to carry the landing's value back through those steps before the actions
that decided it, the ones around the hit, see it. This wrapper ends the episode at the first
step, after a hit, when the ball is outside the racket's reach zone
(:func:`tennis2d.policies.reach_zone`, wherever the racket could stand) and its free flight
does not come back into it before the episode would end; it plays that flight out in a copy
of the world with no racket (:func:`tennis2d.policies.racketless_copy`) and the task's rules
(a copy of the task), and returns the step's own reward plus the flight's, as the episode's
last step: its observation is the release step's, its ``info`` that step's updated with the
flight's last events (``landing_x``, ``success``, ``outcome``, ``ever_net_pass``, ...) and
``info["released_after"]``, the control steps the copy played. So the returned episode pays
exactly what the unwrapped one would, minus the steps in which the agent could not matter;
the flight is the simulator's own (the racket's reach is tested at each control step's end).

The episode's time limit counts the copy's steps: a flight that would land after
``max_steps`` control steps in all is not released (the time limit will cut it, as it would
have). Dynamics that change within an episode (gusts) would make the copy's flight differ
from the world's: the wrapper refuses them. Put it right around the task env, inside the time
limit and every other wrapper (``tennis2d.experiments.stack.make_env`` does, for a run's
training environment when its config says ``release_end``).
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np

from tennis2d.envs.single import MAX_EPISODE_STEPS
from tennis2d.policies import racketless_copy, within_reach

__all__ = ["ReleaseEnd"]


class ReleaseEnd(gym.Wrapper):
    """See the module docstring. ``max_steps``: the episode's time limit (control steps)."""

    def __init__(self, env: gym.Env, max_steps: int = MAX_EPISODE_STEPS) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not hasattr(base, "task") or not hasattr(base, "landing_reward"):
            raise ValueError(f"ReleaseEnd wraps a single-agent task env, not {type(base).__name__}")
        if base.schedule.within_episodes:
            raise ValueError(
                "ReleaseEnd needs dynamics fixed within an episode: the free flight it plays "
                "out would not be the world's"
            )
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
        self.max_steps = max_steps
        # A flight that could not be released stays the world's own flight until the ball is
        # back within reach (or the time limit): no check before this step can release it.
        self._unreleasable_until = 0

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        self._unreleasable_until = 0
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated or not info["hits"]:
            return obs, reward, terminated, truncated, info
        if self.env.unwrapped.elapsed_steps < self._unreleasable_until:
            return obs, reward, terminated, truncated, info
        flight = self._free_flight()
        if flight is None:
            return obs, reward, terminated, truncated, info
        flight_reward, events, steps = flight
        return obs, reward + flight_reward, True, False, {**info, **events, "released_after": steps}

    def _free_flight(self) -> tuple[float, dict[str, Any], int] | None:
        """``(reward, the last step's events and counters, steps)`` of the rest of the episode
        if the racket can no longer touch the ball, else None."""
        base = self.env.unwrapped
        court = base.court
        x, y = base.physics.ball_values()[:2]
        if within_reach(court, 0, x, y):
            return None
        world = racketless_copy(base.physics)
        task = copy.deepcopy(base.task)
        total = 0.0
        for steps in range(1, self.max_steps - base.elapsed_steps + 1):
            contacts = world.step()
            ball = world.ball_values()
            ev = task.update(world, contacts, ball)
            if ev.landing_x is not None:
                total += base.landing_reward(ev.landing_x, task.target_x)
            if ev.terminated:
                return total, {**ev.as_info(), "ever_net_pass": task.passed_net}, steps
            if within_reach(court, 0, ball[0], ball[1]):
                # It may come back to the racket: not released before it is back within reach.
                self._unreleasable_until = base.elapsed_steps + steps
                return None
        self._unreleasable_until = self.max_steps  # the time limit ends the episode first
        return None
