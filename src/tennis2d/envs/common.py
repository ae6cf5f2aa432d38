"""What the two environments and their wrappers share: observation units, input checks.

Every observation entry is a physical quantity in *observation units*, about [-1, 1] on the
court, clipped to ``±OBS_BOUND``:

=========================== ==================================================
quantity                    observation unit
=========================== ==================================================
x (ball, racket, target)    ``x / (width / 2) - 1`` (0 at the net)
y (ball)                    ``y / (height / 2) - 1``
ball vx, vy                 ``/ 1000`` px/s
ball angular velocity       ``/ 50`` rad/s (counter-clockwise +)
racket vx                   ``/ max_speed``
racket angle                ``/ angle_limit`` (0 = pointing at the net)
racket angular velocity     ``/ max_angular_speed``
=========================== ==================================================

:class:`ObservationUnits` holds these scales for one court and converts; the envs, the goal env
and DynARL's predicted states all go through it, so the units are written once.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from tennis2d.physics import CourtConfig, PhysicalParams

__all__ = [
    "BALL_MIRROR",
    "OBS_BOUND",
    "RACKET_MIRROR",
    "ObservationUnits",
    "check_action",
    "params_from_options",
]

OBS_BOUND = 5.0  # observations are clipped to ±5 (a ball at 5000 px/s)

# The court is symmetric about the net (x = 0 in observation units). Reflected through it, an
# entry keeps or flips its sign: x, horizontal velocities, angles and rotation senses flip.
BALL_MIRROR = (-1.0, 1.0, -1.0, 1.0, -1.0)  # ball x, y, vx, vy, angular velocity
RACKET_MIRROR = (-1.0, -1.0, -1.0, -1.0)  # racket x, vx, angle, angular velocity


class ObservationUnits:
    """The observation units of one court (see the module docstring).

    ``divide_racket``: scale the racket's entries by dividing by the limits rather than by
    multiplying by their reciprocals. The rally (``tennis2d_rally_v0``) was built dividing and
    the single tasks multiplying; the two differ in the last bit now and then, which a trained
    agent can amplify, so each keeps its own until its id is bumped.
    """

    def __init__(self, court: CourtConfig, divide_racket: bool = False) -> None:
        self.court = court
        self.divide_racket = divide_racket
        self.x = 2.0 / court.width
        self.y = 2.0 / court.height
        self.velocity = 1e-3
        self.spin = 0.02
        self.racket_vx = 1.0 / court.max_speed
        self.angle = 1.0 / court.angle_limit
        self.racket_w = 1.0 / court.max_angular_speed
        # (x, y, vx, vy) of a ball state as ``state * scale + offset`` (vectorised form).
        self.ball_xyv_scale = np.array([self.x, self.y, self.velocity, self.velocity])
        self.ball_xyv_offset = np.array([-1.0, -1.0, 0.0, 0.0])

    def x_to_obs(self, x: float) -> float:
        """A court x (px) in observation units."""
        return x * self.x - 1.0

    def x_from_obs(self, value: float) -> float:
        """The court x (px) of an observation-unit x."""
        return (value + 1.0) / self.x

    def ball(self, ball: tuple[float, ...]) -> tuple[float, ...]:
        """``(x, y, vx, vy, angular velocity)`` of the ball (px, px/s, rad/s), scaled."""
        x, y, vx, vy, w = ball
        v = self.velocity
        return (x * self.x - 1.0, y * self.y - 1.0, vx * v, vy * v, w * self.spin)

    def racket(self, racket: tuple[float, ...]) -> tuple[float, ...]:
        """``(pivot x, vx, angle, angular velocity)`` of a racket, scaled."""
        x, vx, angle, w = racket
        if self.divide_racket:
            c = self.court
            return (x * self.x - 1.0, vx / c.max_speed, angle / c.angle_limit,
                    w / c.max_angular_speed)  # fmt: skip
        return (x * self.x - 1.0, vx * self.racket_vx, angle * self.angle, w * self.racket_w)

    @staticmethod
    def array(values: tuple[float, ...]) -> np.ndarray:
        """``values`` as a float32 observation, clipped to ``±OBS_BOUND``."""
        obs = np.array(values, dtype=np.float32)
        if max(values) > OBS_BOUND or min(values) < -OBS_BOUND:  # cheaper than always clipping
            obs.clip(-OBS_BOUND, OBS_BOUND, out=obs)
        return obs


def check_action(action: Any, shape: tuple[int, ...] = (2,)) -> tuple[float, float]:
    """Validate one racket action; return it as two floats (the physics clips them).

    Raises ``ValueError`` for a wrong shape or a non-finite entry, naming what was received.
    """
    if type(action) is np.ndarray and action.shape == shape:
        a0, a1 = action.tolist()
    else:
        try:
            arr = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be a sequence of 2 numbers, got {action!r}") from None
        if arr.shape != shape:
            raise ValueError(f"action must have shape {shape}, got shape {arr.shape}: {action!r}")
        a0, a1 = float(arr[0]), float(arr[1])
    if not (math.isfinite(a0) and math.isfinite(a1)):
        raise ValueError(f"action must be finite, got {action!r}")
    return a0, a1


def params_from_options(options: dict[str, Any] | None) -> PhysicalParams | None:
    """The ``params`` reset option (physical parameters for this episode), validated.

    Other option keys are ignored with a warning (PettingZoo's API test passes arbitrary ones).
    """
    if not options:
        return None
    unknown = sorted(set(options) - {"params"})
    if unknown:
        gym.logger.warn(f"ignoring unknown reset option(s) {unknown}; known: ['params']")
    spec = options.get("params")
    if spec is None:
        return None
    if isinstance(spec, PhysicalParams):
        return spec
    if isinstance(spec, dict):
        return PhysicalParams.from_dict(spec)
    raise ValueError(f"reset option 'params' must be a PhysicalParams or a dict, got {spec!r}")
