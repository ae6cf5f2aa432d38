"""One swing per return: the rally as a turn-based, cooperative view of self-play.

::

    from tennis2d.envs.rally import RallyEnv
    from tennis2d.envs.swing import RallySwings

    env = RallySwings(RallyEnv(mirror=True))
    obs, info = env.reset(seed=0)
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            break

Beyond the thesis. The thesis's rally agents send a torque and a force at every control step
(15 per second) and learn, from a reward given once the other racket answers, which of some
forty steps' actions made a return. Here the agent's one decision per incoming ball is a
*swing*: the same parametric controller the heuristic oracle plans with
(:class:`~tennis2d.swings.SwingPlan`) — hold the pivot at ``x_ready`` and the angle at
``angle_ready`` until ``t_swing`` control steps after the decision, then rotate with torque
fraction ``torque`` in direction ``direction`` while pushing with force fraction ``force`` —
and the environment plays it out step by step. The rally's physics, rules and per-step
observations are unchanged; only the decisions are fewer.

* **Turns.** The environment is a Gymnasium env with one agent, who plays whichever racket
  the ball comes to: the receiver of the serve (a lob over the net) at reset, then the racket
  opposite the last hitter as soon as the ball has left the hitter's reach (a racket length,
  and the racket's and ball's half-widths, of the line its pivot slides on) on a flight that
  crosses the net before it could come back within that reach. If the racket not to move
  touches a ball the mover missed, the turn passes all the same, unrewarded. The inner rally
  must be mirrored (``RallyEnv(mirror=True)``), so each racket's observation and swing are
  in its own frame and one policy plays both sides. ``info["mover"]`` (0 left, 1 right)
  says whose turn the observation is.
* **Observation**: the mover's observation from the inner parallel stack at the decision
  (by default the 13 rally features; give it a :class:`~tennis2d.envs.wrappers.RallyFrameStack`
  and a :class:`~tennis2d.envs.wrappers.RallyDynamicsAugment` for stacked frames and DynARL's
  predicted flight).
* **Action** ``Box(-1, 1, (6,))``, mapped linearly onto the oracle's search box:
  ``x_ready`` over the racket's range (px from its own baseline), ``angle_ready`` over
  ±``angle_limit``, ``t_swing`` over 0..``latest_swing`` steps (rounded), ``direction`` the sign
  of entry 3 (+1 top-down), ``torque`` over [0.3, 1], ``force`` over [-1, 1].
* **Reward**, given when the turn passes: +1 if the ball, flying on free of both rackets
  (nothing but the other racket can touch it now), would first land on the other side — a
  return the other racket may play, whether or not it then does; the environment follows
  that flight, up to 6 s, in a copy of the world — else 0; 0 when the rally ends first.
  The rally is cooperative, so one value serves both sides: the return of an episode counts
  the good returns, and a discount < 1 makes a swing worth more when the ball it sends is
  returned in turn.
* Between turns the racket that is not to move plays on its last swing while the ball is on
  its side, then holds the oracle's ready pose. ``info`` is the inner rally's last step's
  (``hits``, ``outcome``, ...) plus ``mover`` and ``control_steps`` (steps this turn took).
  The episode ends when the rally does (``terminated``) or at its ``max_cycles``
  (``truncated``).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tennis2d.swings import (
    SwingPlan,
    own_frame_racket,
    racketless_copy,
    within_reach,
)
from tennis2d.tasks import LEFT, RIGHT

__all__ = ["LATEST_SWING", "RallySwings", "swing_action", "swing_plan"]

LATEST_SWING = 30  # control steps: the oracle's returns come 17-25 steps after the other's
FLIGHT_HORIZON = 90  # control steps a return's free flight is followed for (6 s)
_AGENTS = ("player_0", "player_1")


def swing_plan(action: Any, court: Any, latest_swing: int = LATEST_SWING) -> SwingPlan:
    """The :class:`SwingPlan` an action in ``[-1, 1]^6`` stands for on ``court``: each entry
    mapped linearly onto the oracle's search box (see the module doc), entries beyond ±1
    clipped. ``ValueError`` for a wrong shape or a non-finite entry."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != (6,):
        raise ValueError(f"action must have shape (6,), got shape {a.shape}: {action!r}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"action must be finite, got {action!r}")
    a = np.clip(a, -1.0, 1.0)
    lo, hi = court.left_range

    def between(v: float, low: float, high: float) -> float:
        return low + 0.5 * (v + 1.0) * (high - low)

    return SwingPlan(
        x_ready=between(a[0], lo, hi),
        angle_ready=between(a[1], -court.angle_limit, court.angle_limit),
        t_swing=round(between(a[2], 0.0, latest_swing)),
        direction=1 if a[3] >= 0.0 else -1,
        torque=between(a[4], 0.3, 1.0),
        force=float(a[5]),
    )


def swing_action(plan: SwingPlan, court: Any, latest_swing: int = LATEST_SWING) -> np.ndarray:
    """The action that stands for ``plan`` on ``court``: the inverse of :func:`swing_plan`,
    its swing step clipped to 0..``latest_swing``, its direction as ±0.5."""
    lo, hi = court.left_range
    lim = court.angle_limit

    def unit(v: float, low: float, high: float) -> float:
        return min(max(2.0 * (v - low) / (high - low) - 1.0, -1.0), 1.0)

    return np.array((
        unit(plan.x_ready, lo, hi), unit(plan.angle_ready, -lim, lim),
        unit(plan.t_swing, 0.0, latest_swing), 0.5 * plan.direction,
        unit(plan.torque, 0.3, 1.0), min(max(plan.force, -1.0), 1.0),
    ), dtype=np.float32)  # fmt: skip


class RallySwings(gym.Env):
    """One swing per return, both rackets played by one agent in turn. See the module doc."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 15}
    turn_based_rally = True  # what tennis2d.metrics.evaluate reads to score it as a rally

    def __init__(self, rally: Any, latest_swing: int = LATEST_SWING) -> None:
        base = rally.unwrapped
        if not getattr(base, "mirror", False):
            raise ValueError("RallySwings needs a mirrored rally: RallyEnv(mirror=True)")
        if int(latest_swing) != latest_swing or latest_swing < 1:
            raise ValueError(f"latest_swing must be a positive integer, got {latest_swing!r}")
        self.rally = rally
        self.base = base
        self.latest_swing = int(latest_swing)
        self.observation_space = rally.observation_space(_AGENTS[0])
        self.action_space = spaces.Box(-1.0, 1.0, (6,), np.float32)
        self.render_mode = getattr(base, "render_mode", None)
        self.on_control_step: Any = None  # called after every inner step (e.g. to record frames)
        self._plans: list[SwingPlan | None] = [None, None]
        self._plan_steps = [0, 0]
        self._mover = LEFT
        self._handed_over: int | None = None  # the last hitter whose ball began a new turn
        self._observations: dict[str, np.ndarray] = {}

    # -- the swing -------------------------------------------------------------------------
    def swing(self, action: Any) -> SwingPlan:
        """The :class:`SwingPlan` an action in ``[-1, 1]^6`` stands for (see the module doc)."""
        return swing_plan(action, self.base.court, self.latest_swing)

    def action_of(self, plan: SwingPlan) -> np.ndarray:
        """The action that stands for ``plan`` (see :func:`swing_action`)."""
        return swing_action(plan, self.base.court, self.latest_swing)

    @property
    def mover(self) -> int:
        """The racket whose turn it is (0 left, 1 right)."""
        return self._mover

    def _ready_pose(self) -> SwingPlan:
        lo, hi = self.base.court.left_range
        return SwingPlan(0.5 * (lo + hi) - 40.0, math.pi / 2, 10**9, 1, 0.0, 0.0)

    def _control(self, index: int) -> np.ndarray:
        """Racket ``index``'s action this step, in its own frame (the mirrored rally's)."""
        physics = self.base.physics
        plan = self._plans[index]
        ball_side = LEFT if physics.ball.position.x < self.base.court.net_x else RIGHT
        if plan is not None and index != self._mover and ball_side != index:
            self._plans[index] = plan = None  # its ball is over the net: back to ready
        if plan is None:
            plan, step = self._ready_pose(), 0
        else:
            step = self._plan_steps[index]
            self._plan_steps[index] += 1
        torque, force = plan.action(step, *own_frame_racket(physics, index))
        return np.array((torque, force), dtype=np.float32)

    def _new_ball_in_flight(self) -> tuple[int, bool] | None:
        """``(hitter, lands over)`` once the last hitter's return is out of its reach and,
        flying on free of both rackets (nothing else can touch it now), crosses the net
        before it could come back within that reach; None before (or with no return). The
        hitter is the mover, or the other racket if it touched a ball the mover missed;
        *lands over*: that free flight first lands on the other side."""
        physics, task = self.base.physics, self.base.task
        hitter = task.last_hitter
        if hitter is None or hitter == self._handed_over:
            return None
        court = physics.court
        x, y = physics.ball_values()[:2]
        if within_reach(court, hitter, x, y):
            return None
        world = racketless_copy(physics)
        r = court.ball_radius
        crossed = False
        for _ in range(FLIGHT_HORIZON):
            for c in world.step():
                if c.kind == "floor":
                    over = (c.x >= court.net_x) == (hitter == LEFT)
                    return (hitter, over) if crossed else None
            x, y = world.ball_values()[:2]
            crossed = crossed or (x >= court.net_x) == (hitter == LEFT)
            if not crossed and within_reach(court, hitter, x, y):
                return None  # it may come back to the hitter's racket: not yet
            if x < -r or x > court.width + r or y < -r:
                return (hitter, False) if crossed else None
        return (hitter, False) if crossed else None

    # -- Gymnasium API ---------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._observations, infos = self.rally.reset(seed=seed, options=options)
        self._plans, self._plan_steps = [None, None], [0, 0]
        # The serve is a lob launched from behind the server's racket over the net: the
        # receiver plays first.
        self._mover = 1 - self.base.task.server
        self._handed_over = None
        info = dict(infos[_AGENTS[0]], mover=self._mover, control_steps=0)
        return self._observations[_AGENTS[self._mover]], info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self.rally.agents:
            raise RuntimeError("step() called on a finished rally; call reset() first")
        mover = self._mover
        self._plans[mover], self._plan_steps[mover] = self.swing(action), 0
        steps = 0
        while True:
            actions = {agent: self._control(i) for i, agent in enumerate(_AGENTS)}
            self._observations, _, terms, truncs, infos = self.rally.step(actions)
            steps += 1
            if self.on_control_step is not None:
                self.on_control_step()
            info = dict(infos[_AGENTS[0]], control_steps=steps)
            terminated, truncated = any(terms.values()), any(truncs.values())
            if terminated or truncated:
                return self._observations[_AGENTS[mover]], 0.0, terminated, truncated, {
                    **info, "mover": mover,
                }  # fmt: skip
            ball = self._new_ball_in_flight()
            if ball is not None:
                hitter, lands_over = ball
                self._handed_over, self._mover = hitter, 1 - hitter
                info["mover"] = self._mover
                reward = 1.0 if hitter == mover and lands_over else 0.0
                return self._observations[_AGENTS[self._mover]], reward, False, False, info

    def render(self) -> np.ndarray | None:
        return self.rally.render()

    def close(self) -> None:
        self.rally.close()
