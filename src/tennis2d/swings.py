"""The racket's swing and reach: geometry that the environments and the reference policies
share (below both, so neither imports the other).

A swing (:class:`SwingPlan`) is a small parametric controller in the racket's own frame: a PD
servo holds the pivot at ``x_ready`` and the angle at ``angle_ready`` until control step
``t_swing``, then the racket rotates in ``direction`` with torque fraction ``torque`` while
pushing with force fraction ``force``. The heuristic planner searches those parameters; the
rally's one-swing view (:mod:`tennis2d.envs.swing`) lets an agent choose them. The reach
(:func:`reach_zone`) is where a ball can touch a racket wherever the racket stands.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tennis2d.physics import Physics
from tennis2d.tasks import LEFT, RIGHT

__all__ = [
    "SwingPlan",
    "free_flight_to_reach",
    "own_frame_racket",
    "racketless_copy",
    "reach_zone",
    "swing_bounds",
    "within_reach",
]


@dataclass(frozen=True)
class SwingPlan:
    """Parameters of one swing, in the racket's own frame (the left racket's frame)."""

    x_ready: float  # pivot x to hold before the swing, px from the own baseline
    angle_ready: float  # racket angle to hold before the swing, rad (0 = at the net)
    t_swing: int  # control step (from the plan's start) at which the swing starts
    direction: int  # +1 clockwise (a top-down swing), -1 counter-clockwise (bottom-up)
    torque: float  # torque fraction during the swing, (0, 1]
    force: float  # force fraction during the swing, [-1, 1] (+ towards the net)

    # PD gains for the ready pose, normalised by the action limits (see module doc).
    KP_X, KD_X = 0.018, 0.006  # ≈ 6 rad/s natural frequency at 2000 px/s² per unit force
    KP_A, KD_A = 0.68, 0.17  # ≈ 8 rad/s natural frequency at 93.75 rad/s² per unit torque

    def action(self, step: int, x: float, vx: float, angle: float, w: float) -> tuple[float, float]:
        """(torque, force) in the own frame at plan step ``step`` for the racket state given.

        Rounded to float32, the precision the action reaches the environment with, so a
        simulated plan and the executed one see the very same numbers.
        """
        if step >= self.t_swing:
            return _f32(self.direction * self.torque), _f32(self.force)
        force = self.KP_X * (self.x_ready - x) - self.KD_X * vx
        ccw = self.KP_A * (self.angle_ready - angle) - self.KD_A * w
        return _f32(_clip(-ccw)), _f32(_clip(force))


def _clip(v: float) -> float:
    return -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)


def _f32(v: float) -> float:
    return float(np.float32(v))


def swing_bounds(court: Any, last_swing_step: int) -> dict[str, tuple[float, float]]:
    """The search box of :class:`SwingPlan` parameters for a racket of ``court``."""
    lo, hi = court.left_range
    lim = court.angle_limit
    return {
        "x_ready": (lo, hi),
        "angle_ready": (-lim, lim),
        "t_swing": (0, last_swing_step),
        "torque": (0.3, 1.0),
        "force": (-1.0, 1.0),
    }


def own_frame_racket(physics: Physics, index: int) -> tuple[float, float, float, float]:
    """Racket ``index``'s state in its own frame (the right racket mirrored to the left)."""
    x, vx, angle, w = physics.racket_values(index)
    if index == RIGHT:
        # The right racket's angle is already measured from the net; mirroring x flips the
        # sense of rotation.
        return physics.court.width - x, -vx, -angle, -w
    return x, vx, angle, w


def reach_zone(court: Any, index: int) -> tuple[float, float, float, float]:
    """Where a ball centre can touch racket ``index`` of ``court`` wherever the racket stands,
    as ``(x0, x1, y, radius)``: within a racket length, plus its half-thickness and the ball's
    radius, of the line ``y`` its pivot slides on from ``x0`` to ``x1``."""
    lo, hi = court.left_range if index == LEFT else court.right_range
    reach = court.racket_length + court.racket_half_thickness + court.ball_radius
    return lo, hi, court.racket_line_y, reach


def within_reach(court: Any, index: int, x: float, y: float) -> bool:
    """Whether a ball centred at (x, y) lies in racket ``index``'s :func:`reach_zone`."""
    lo, hi, line_y, reach = reach_zone(court, index)
    dx = lo - x if x < lo else (x - hi if x > hi else 0.0)
    return dx * dx + (y - line_y) ** 2 <= reach * reach


def racketless_copy(physics: Physics) -> Physics:
    """A fresh world placed exactly like ``physics``, its rackets detached from it: the ball's
    free flight, which is its flight wherever no racket can reach it."""
    world = Physics(physics.court, physics.params, n_rackets=len(physics.rackets))
    world.restore(physics.snapshot())
    for index in range(len(world.rackets)):
        world.detach_racket(index)
    return world


def free_flight_to_reach(
    physics: Physics, rackets: tuple[int, ...], horizon: int
) -> tuple[int, int, float] | None:
    """``(steps, racket, x)``: control steps until the ball, flying free of both rackets, first
    comes within reach of one of ``rackets`` (checked in that order), that racket and the
    ball's x then; None if it reaches none within ``horizon`` steps."""
    court = physics.court
    world = racketless_copy(physics)
    for step in range(horizon):
        x, y = world.ball_values()[:2]
        for index in rackets:
            if within_reach(court, index, x, y):
                return step, index, x
        world.step()
    return None
