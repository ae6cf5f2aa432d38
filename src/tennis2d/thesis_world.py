"""The world the thesis's numbers were made in: the author's PyMunk scene, rebuilt (no rules).

The thesis's author published the code behind its tables (github:maytusp/tennis2d_RL, commit
cce0741). This module is our own implementation of the physics that code simulates, for the
``thesis`` preset; the rules and rewards are :mod:`tennis2d.thesis_tasks`', the environment
:mod:`tennis2d.envs.thesis`. Every constant below cites the line of the author's
``tennis2d.py`` it comes from (docs/thesis-preset.md lists them all, beside ``-v1``'s).

* Units are the author's: pixels and seconds, y up, an 800 × 600 screen (l. 31); gravity
  1000 px/s² (l. 71); a ball of radius 10 and mass 10 (l. 63-64), elasticity 1.0 and
  friction 0.2 (l. 205-207). Its moment of inertia is the mass-10 ball's whatever its mass
  (l. 65, 200: the code passes the module's constant), which only matters for its spin.
* A decision is 4 substeps of 0.01 s (main_rl.py l. 87; tennis2d.py l. 636). At every substep,
  before PyMunk steps: the racket's force and torque are set, and the ball gets two impulses,
  drag ``−K·|v|²·v̂`` (K = 5e-4, l. 74, 616-623) and wind ``(w, 0)`` while it moves
  (l. 625-630). Both are impulses (kg·px/s), not forces: per second they weigh 100 times a force
  of the same number.
* The racket is a segment from its pivot, 80 px long and 10 px in radius (l. 43-46), of mass
  1e4 and the segment's moment about the pivot (l. 47), elasticity 1.0, friction 0.5 (l. 835-
  836). Its pivot slides in a groove at y = 150 from x = 80 to 160 (l. 42, 845-848) and starts at
  x = 115, 120 or 125 pointing left (angle π, l. 50, 830-831). Force ≤ 1e7 (horizontal) and
  torque ≤ 2.5e9 (l. 79-80, 502-503) act through the pivot. Each PyMunk velocity update caps its
  speed at 400 px/s and its angular speed at 12 rad/s and stops it at the task's angle limits
  (l. 224-244).
* Static lines of radius 4, elasticity 1.0, friction 0.2 (l. 785-810): the floor y = 50
  (x 0-800), the net x = 400 (y 50-130), a ceiling y = 550 (x 0-800) and two side walls at
  x = −100 and 900. The target is a static 40 × 10 box, elasticity 1 (l. 263-272).

Contacts are read as the author reads them: before each substep's PyMunk step, from the shapes'
overlap (``shapes_collide``, l. 556-561). The racket's is PyMunk's own query; the static shapes'
are computed geometrically (a circle against a capsule or a box, what Chipmunk's narrow phase
does for them; ``tests/test_thesis.py`` checks both against PyMunk's query).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import pymunk

from tennis2d.validation import check_finite

__all__ = [
    "DECISION_SUBSTEPS",
    "SCREEN",
    "SUBSTEP",
    "Substep",
    "ThesisParams",
    "ThesisRallyWorld",
    "ThesisWorld",
]

SCREEN = (800.0, 600.0)  # px (l. 31)
SCREEN_DIAGONAL = 1000.0  # px: the observations' and the rewards' distance unit (l. 32)
SUBSTEP = 0.01  # s: 0.6 / fps with fps = 60 (l. 33, 636)
DECISION_SUBSTEPS = 4  # main_rl.py l. 87 (num_skip)
GRAVITY = 1000.0  # px/s² (l. 71)
BALL_RADIUS = 10.0  # px (l. 63)
BALL_MOMENT_MASS = 10.0  # the mass the ball's moment is computed for, whatever its mass (l. 65)
RACKET_MASS = 1e4  # (l. 43)
RACKET_LENGTH = 80.0  # px (l. 44)
RACKET_RADIUS = 10.0  # px: the segment's radius (l. 45-46, ``bat_thick``)
RACKET_Y = 150.0  # px: the groove's height (l. 42)
GROOVE = (80.0, 160.0)  # px: 120 ± 40 (l. 42, 845-848)
MAX_FORCE = 1e7  # kg·px/s² (l. 79)
MAX_TORQUE = 2.5e9  # kg·px²/s² (l. 80)
MAX_RACKET_SPEED = 400.0  # px/s (l. 82)
MAX_RACKET_SPIN = 12.0  # rad/s (l. 83)
LINE_RADIUS = 4.0  # px: the floor, net, ceiling and walls (l. 787-793)
FLOOR_Y = 50.0
NET_X, NET_TOP = 400.0, 130.0
CEILING_Y = 550.0
WALL_XS = (-100.0, 900.0)
TARGET_SIZE = (40.0, 10.0)  # px (l. 268)
# The observation's scales (l. 348-361): positions by the diagonal, speeds by the racket's cap,
# spins by its spin cap, angles by a turn.
SPEED_SCALE, SPIN_SCALE, ANGLE_SCALE = MAX_RACKET_SPEED, MAX_RACKET_SPIN, 2 * math.pi


@dataclass(frozen=True)
class ThesisParams:
    """The physical parameters the author's experiments vary: the ball's mass (kg) and the wind
    (an impulse per substep, kg·px/s, positive to the right); drag is fixed (l. 74)."""

    ball_mass: float = 10.0
    wind: float = 0.0
    drag: float = 5e-4

    def __post_init__(self) -> None:
        check_finite("ThesisParams", ball_mass=self.ball_mass, wind=self.wind, drag=self.drag)
        if self.ball_mass <= 0:
            raise ValueError(f"ThesisParams.ball_mass must be > 0, got {self.ball_mass}")
        if self.drag < 0:
            raise ValueError(f"ThesisParams.drag must be >= 0, got {self.drag}")

    def replace(self, **changes: Any) -> ThesisParams:
        return replace(self, **changes)


@dataclass(frozen=True)
class Substep:
    """What one substep saw before its PyMunk step: the ball's position and which shapes it
    overlapped (the racket, the floor, the net, the target, a wall or the ceiling)."""

    ball_x: float
    ball_y: float
    racket: bool
    floor: bool
    net: bool
    target: bool
    wall: bool = False
    ceiling: bool = False


@dataclass
class _Bodies:
    space: pymunk.Space
    ball: pymunk.Body
    racket: pymunk.Body
    target: tuple[float, float]  # the target box's centre
    angle_limits: tuple[float, float]
    params: ThesisParams
    extras: dict[str, Any] = field(default_factory=dict)


def _segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Distance from (px, py) to the segment from (ax, ay) to (bx, by)."""
    dx, dy = bx - ax, by - ay
    length_sq = dx * dx + dy * dy
    t = 0.0 if length_sq == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / length_sq))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def _box_distance(
    px: float, py: float, cx: float, cy: float, half_w: float, half_h: float
) -> float:
    """Distance from (px, py) to an axis-aligned box (0 inside it)."""
    return math.hypot(max(abs(px - cx) - half_w, 0.0), max(abs(py - cy) - half_h, 0.0))


def _add_racket(
    space: pymunk.Space, position: tuple[float, float], groove: tuple[float, float],
    limits: tuple[float, float], angle: float, max_speed: float,
) -> pymunk.Body:  # fmt: skip
    """A racket (tennis2d.py l. 817-850; tennis2d_multi.py l. 234-267): its pivot at
    ``position`` sliding in ``groove`` (x range, at the pivot's height), starting at ``angle``;
    each velocity update caps its speed at ``max_speed`` and its spin, and stops it at
    ``limits``."""
    moment = pymunk.moment_for_segment(RACKET_MASS, (0, 0), (RACKET_LENGTH, 0), RACKET_RADIUS)
    body = pymunk.Body(RACKET_MASS, moment)
    body.position = position
    body.angle = angle
    low, high = limits

    def capped(b: pymunk.Body, gravity: Any, damping: float, dt: float) -> None:
        pymunk.Body.update_velocity(b, gravity, damping, dt)
        speed = b.velocity.length
        if speed > max_speed:
            b.velocity = b.velocity * (max_speed / speed)
        spin = b.angular_velocity
        if abs(spin) > MAX_RACKET_SPIN:
            b.angular_velocity = spin = spin * (MAX_RACKET_SPIN / abs(spin))
        # At a limit the racket stops there, turning no further (l. 237-244).
        angle = b.angle
        if (spin < 0 and angle < low) or (spin > 0 and angle > high):
            b.angle = low if spin < 0 else high
            b.torque = 0.0
            b.angular_velocity = 0.0

    body.velocity_func = capped
    shape = pymunk.Segment(body, (0, 0), (RACKET_LENGTH, 0), RACKET_RADIUS)
    shape.elasticity, shape.friction = 1.0, 0.5
    y = position[1]
    groove_joint = pymunk.GrooveJoint(
        space.static_body, body, (groove[0], y), (groove[1], y), (0, 0)
    )
    space.add(body, shape, groove_joint)
    return body


def _static_lines(space: pymunk.Space, floor: tuple[float, float]) -> list[pymunk.Segment]:
    """The walls, ceiling, floor (its x range ``floor``) and net (tennis2d.py l. 785-812)."""
    lines = [
        pymunk.Segment(space.static_body, (WALL_XS[0], FLOOR_Y), (WALL_XS[0], CEILING_Y),
                       LINE_RADIUS),
        pymunk.Segment(space.static_body, (0.0, CEILING_Y), (SCREEN[0], CEILING_Y), LINE_RADIUS),
        pymunk.Segment(space.static_body, (WALL_XS[1], CEILING_Y), (WALL_XS[1], FLOOR_Y),
                       LINE_RADIUS),
        pymunk.Segment(space.static_body, (floor[0], FLOOR_Y), (floor[1], FLOOR_Y), LINE_RADIUS),
        pymunk.Segment(space.static_body, (NET_X, FLOOR_Y), (NET_X, NET_TOP), LINE_RADIUS),
    ]  # fmt: skip
    for line in lines:
        line.elasticity, line.friction = 1.0, 0.2
    space.add(*lines)
    return lines


def _touching(a: pymunk.Shape, b: pymunk.Shape) -> bool:
    """PyMunk's own overlap query (the author's reading; pymunk 7 asserts where it finds no
    contact point)."""
    try:
        return bool(a.shapes_collide(b).points)
    except AssertionError:
        return False


class ThesisWorld:
    """One episode's world; :meth:`reset` builds a fresh one (no cache carries over)."""

    def __init__(self) -> None:
        self._b: _Bodies | None = None

    # -- building -----------------------------------------------------------------------------
    def reset(
        self,
        params: ThesisParams,
        angle_limits: tuple[float, float],
        racket_x: float,
        ball_position: tuple[float, float],
        ball_impulse: tuple[float, float],
        target: tuple[float, float],
    ) -> None:
        """A fresh world: the racket at ``racket_x`` pointing left, the ball at
        ``ball_position`` given ``ball_impulse`` (kg·px/s; its velocity is impulse / mass), the
        target box centred at ``target``; the racket's angle kept in ``angle_limits`` (rad)."""
        check_finite("ThesisWorld.reset", racket_x=racket_x, ball=ball_position,
                     impulse=ball_impulse, target=target)  # fmt: skip
        low, high = angle_limits
        if not (math.isfinite(low) and math.isfinite(high) and low < math.pi <= high):
            raise ValueError(f"angle limits {angle_limits} must hold the start angle π")
        if not GROOVE[0] <= racket_x <= GROOVE[1]:
            raise ValueError(f"racket_x {racket_x} is outside the groove {GROOVE}")
        space = pymunk.Space()
        space.gravity = (0.0, -GRAVITY)
        _static_lines(space, (0.0, SCREEN[0]))
        racket = _add_racket(space, (racket_x, RACKET_Y), GROOVE, angle_limits, math.pi,
                             MAX_RACKET_SPEED)  # fmt: skip
        moment = pymunk.moment_for_circle(BALL_MOMENT_MASS, 0, BALL_RADIUS)
        ball = pymunk.Body(params.ball_mass, moment)
        ball.position = ball_position
        shape = pymunk.Circle(ball, BALL_RADIUS)
        shape.elasticity, shape.friction = 1.0, 0.2
        ball.apply_impulse_at_local_point(ball_impulse)
        space.add(ball, shape)
        box_body = pymunk.Body(body_type=pymunk.Body.STATIC)
        box_body.position = target
        box = pymunk.Poly.create_box(box_body, TARGET_SIZE)
        box.elasticity = 1.0
        space.add(box_body, box)
        self._b = _Bodies(space, ball, racket, (float(target[0]), float(target[1])),
                          (float(low), float(high)), params)  # fmt: skip
        self._b.extras = {"ball_shape": shape, "racket_shape": next(iter(racket.shapes))}

    # -- stepping -----------------------------------------------------------------------------
    @property
    def bodies(self) -> _Bodies:
        if self._b is None:
            raise RuntimeError("ThesisWorld.reset() has not been called")
        return self._b

    def contacts(self) -> Substep:
        """Which shapes the ball overlaps now (the author's pre-step reading)."""
        b = self.bodies
        bx, by = b.ball.position
        line = BALL_RADIUS + LINE_RADIUS
        return Substep(
            ball_x=bx,
            ball_y=by,
            racket=self._touches_racket(),
            floor=_segment_distance(bx, by, 0.0, FLOOR_Y, SCREEN[0], FLOOR_Y) < line,
            net=_segment_distance(bx, by, NET_X, FLOOR_Y, NET_X, NET_TOP) < line,
            target=_box_distance(bx, by, *b.target, TARGET_SIZE[0] / 2, TARGET_SIZE[1] / 2)
            < BALL_RADIUS,
            wall=min(_segment_distance(bx, by, x, FLOOR_Y, x, CEILING_Y) for x in WALL_XS) < line,
            ceiling=_segment_distance(bx, by, 0.0, CEILING_Y, SCREEN[0], CEILING_Y) < line,
        )

    def _touches_racket(self) -> bool:
        # PyMunk's own query, as the author's (l. 556): it reads the racket where the last step
        # put it, before the angle limit moved its body back (l. 237-244), which a reading of the
        # body's angle would not. (PyMunk 7 asserts where it finds no contact point.)
        b = self.bodies
        return _touching(b.extras["ball_shape"], b.extras["racket_shape"])

    def step(self, force: float, torque: float) -> list[Substep]:
        """One decision: ``force`` (right +) and ``torque`` (counter-clockwise +) as fractions
        of their limits, held for 4 substeps; what each substep saw before it stepped."""
        check_finite("ThesisWorld.step", force=force, torque=torque)
        b = self.bodies
        f, t = MAX_FORCE * max(-1.0, min(1.0, force)), MAX_TORQUE * max(-1.0, min(1.0, torque))
        seen = []
        for _ in range(DECISION_SUBSTEPS):
            b.racket.force = (f, 0.0)
            b.racket.torque = t
            seen.append(self.contacts())
            self._air(b)
            b.space.step(SUBSTEP)
        return seen

    @staticmethod
    def _air(b: _Bodies) -> None:
        """The substep's drag and wind impulses on the ball (l. 616-630)."""
        vx, vy = b.ball.velocity
        speed = math.sqrt(vx * vx + vy * vy)
        if speed > 0.0:  # (a ball at rest feels neither)
            drag = speed * speed * b.params.drag
            b.ball.apply_impulse_at_world_point((drag * -(vx / speed), drag * -(vy / speed)),
                                                b.ball.position)  # fmt: skip
            if b.params.wind != 0.0:
                b.ball.apply_impulse_at_world_point((b.params.wind, 0.0), b.ball.position)

    # -- reading ------------------------------------------------------------------------------
    def ball_state(self) -> tuple[float, float, float, float, float]:
        """x, y (px), vx, vy (px/s), spin (rad/s)."""
        ball = self.bodies.ball
        (x, y), (vx, vy) = ball.position, ball.velocity
        return x, y, vx, vy, ball.angular_velocity

    def racket_state(self) -> tuple[float, float, float, float, float, float]:
        """x, y (px), angle (rad, counter-clockwise from pointing right), vx, vy, spin."""
        racket = self.bodies.racket
        (x, y), (vx, vy) = racket.position, racket.velocity
        return x, y, racket.angle, vx, vy, racket.angular_velocity

    def observation(self) -> list[float]:
        """The author's 13 observation values (l. 348-361): the racket's x, y, angle, vx, vy,
        spin; the ball's x, y, vx, vy, spin; the target's x, y — scaled as the author scales."""
        rx, ry, angle, rvx, rvy, rspin = self.racket_state()
        bx, by, bvx, bvy, bspin = self.ball_state()
        tx, ty = self.bodies.target
        d, v = SCREEN_DIAGONAL, SPEED_SCALE
        return [rx / d, ry / d, angle / ANGLE_SCALE, rvx / v, rvy / v, rspin / SPIN_SCALE,
                bx / d, by / d, bvx / v, bvy / v, bspin / SPIN_SCALE, tx / d, ty / d]  # fmt: skip

    @property
    def target(self) -> tuple[float, float]:
        return self.bodies.target

    @property
    def params(self) -> ThesisParams:
        return self.bodies.params


# -- the rally (tennis2d_multi.py) ----------------------------------------------------------------
# The rally's angles (limits, starts, the observation's unit) use the author's π, 3.141592653
# (tennis2d_multi.py l. 28): 6e-10 rad short, enough to part long rallies after some hundreds
# of decisions. (The single tasks' author's π is the same, tennis2d.py l. 30; their episodes,
# at most 150 decisions and mostly far fewer, end alike either way: results/author-reference/
# env-check.json. The preset keeps the exact π there, so runs made with it stay reproducible.)
AUTHOR_PI = 3.141592653


def _author_radians(degrees: float) -> float:
    return (degrees / 180) * AUTHOR_PI  # in the author's order of operations


RALLY_GRAVITY = 500.0  # px/s² (tennis2d_multi.py l. 55)
RALLY_BALL_ELASTICITY = 0.7  # (l. 217)
RALLY_MAX_BALL_SPEED = 400.0  # px/s: the ball's own cap, in its velocity update (l. 63, 151-157)
RALLY_MAX_RACKET_SPEED = 200.0  # px/s (l. 62): also the observation's speed unit
RALLY_FLOOR = (-1000.0, SCREEN[0] + 1000.0)  # the floor runs past the screen (l. 283)
# Each racket: its pivot, its groove's x range, its angle limits and start (degrees; l. 39,
# 68-73, 91, 255-265): player 1 on the left starts at its lower limit, player 2 at its upper.
RALLY_RACKETS = (
    {"pivot": (120.0, 150.0), "groove": (90.0, 190.0), "limits": (240.0, 330.0), "start": 240.0},
    {"pivot": (680.0, 150.0), "groove": (610.0, 710.0), "limits": (-150.0, -60.0),
     "start": -60.0},
)  # fmt: skip


@dataclass
class _RallyBodies:
    space: pymunk.Space
    ball: pymunk.Body
    ball_shape: pymunk.Shape
    rackets: list[pymunk.Body]
    racket_shapes: list[pymunk.Shape]
    floor: pymunk.Shape
    params: ThesisParams


class ThesisRallyWorld:
    """The author's rally scene (tennis2d_multi.py): two rackets, a softer ball capped at
    400 px/s, gravity 500 and no drag. Its rules drive it substep by substep
    (:class:`tennis2d.thesis_tasks.RallyTally`): a substep sets the forces of the rackets
    whose turn it is and reads their contacts, then the air's impulses, then PyMunk's step,
    then the floor's contact (tennis2d_multi.py l. 398-493)."""

    def __init__(self) -> None:
        self._b: _RallyBodies | None = None

    def reset(self, params: ThesisParams, ball_position: tuple[float, float],
              ball_impulse: tuple[float, float]) -> None:  # fmt: skip
        """A fresh world, the ball at ``ball_position`` given ``ball_impulse``."""
        check_finite("ThesisRallyWorld.reset", ball=ball_position, impulse=ball_impulse)
        space = pymunk.Space()
        space.gravity = (0.0, -RALLY_GRAVITY)
        lines = _static_lines(space, RALLY_FLOOR)
        moment = pymunk.moment_for_circle(BALL_MOMENT_MASS, 0, BALL_RADIUS)
        ball = pymunk.Body(params.ball_mass, moment)
        ball.position = ball_position

        def capped(b: pymunk.Body, gravity: Any, damping: float, dt: float) -> None:
            pymunk.Body.update_velocity(b, gravity, damping, dt)
            speed = b.velocity.length
            if speed > RALLY_MAX_BALL_SPEED:
                b.velocity = b.velocity * (RALLY_MAX_BALL_SPEED / speed)

        ball.velocity_func = capped
        shape = pymunk.Circle(ball, BALL_RADIUS)
        shape.friction, shape.elasticity = 0.2, RALLY_BALL_ELASTICITY
        ball.apply_impulse_at_local_point(ball_impulse)
        space.add(ball, shape)
        rackets = [
            _add_racket(space, r["pivot"], r["groove"],
                        (_author_radians(r["limits"][0]), _author_radians(r["limits"][1])),
                        _author_radians(r["start"]), RALLY_MAX_RACKET_SPEED)
            for r in RALLY_RACKETS
        ]  # fmt: skip
        shapes = [next(iter(r.shapes)) for r in rackets]
        self._b = _RallyBodies(space, ball, shape, rackets, shapes, lines[3], params)

    @property
    def bodies(self) -> _RallyBodies:
        if self._b is None:
            raise RuntimeError("ThesisRallyWorld.reset() has not been called")
        return self._b

    def act(self, racket: int, force: float, torque: float) -> None:
        """Racket ``racket``'s force (right +) and torque (counter-clockwise +) this substep, as
        fractions of their limits."""
        check_finite("ThesisRallyWorld.act", force=force, torque=torque)
        body = self.bodies.rackets[racket]
        body.force = (MAX_FORCE * max(-1.0, min(1.0, force)), 0.0)
        body.torque = MAX_TORQUE * max(-1.0, min(1.0, torque))

    def touches_racket(self, racket: int) -> bool:
        b = self.bodies
        return _touching(b.ball_shape, b.racket_shapes[racket])

    def touches_floor(self) -> bool:
        b = self.bodies
        return _touching(b.floor, b.ball_shape)

    def change_air(self, params: ThesisParams) -> None:
        """``params``'s wind and drag from the next substep on; the ball keeps its mass (a new
        mass comes with the next serve, as in the author's code: l. 209)."""
        b = self.bodies
        b.params = params.replace(ball_mass=b.params.ball_mass)

    def advance(self) -> None:
        """The air's impulses (drag, none by default, and wind: l. 450-464), then one step."""
        b = self.bodies
        ThesisWorld._air(b)
        b.space.step(SUBSTEP)

    def ball_state(self) -> tuple[float, float, float, float, float]:
        ball = self.bodies.ball
        (x, y), (vx, vy) = ball.position, ball.velocity
        return x, y, vx, vy, ball.angular_velocity

    def observation(self) -> list[float]:
        """The author's 16 rally values (l. 337-373): each racket's x, y (/1,000 px), angle
        (/2π), vx, vy (/200 px/s), spin (/12); the ball's x, y, vx, vy."""
        out: list[float] = []
        d, v = SCREEN_DIAGONAL, RALLY_MAX_RACKET_SPEED
        for r in self.bodies.rackets:
            (x, y), (vx, vy) = r.position, r.velocity
            out += [x / d, y / d, r.angle / (2 * AUTHOR_PI), vx / v, vy / v,
                    r.angular_velocity / SPIN_SCALE]  # fmt: skip
        bx, by, bvx, bvy, _ = self.ball_state()
        return [*out, bx / d, by / d, bvx / v, bvy / v]

    @property
    def params(self) -> ThesisParams:
        return self.bodies.params
