"""The Tennis2D world: a PyMunk scene with a court, a ball and one or two rackets.

This module knows physics only: no tasks, rules or rewards. It advances the world by one
*control step* (1/15 s) made of a fixed number of PyMunk substeps and reports what touched
what during that step, in order, as :class:`Contact` records. The rules of the game
(``tasks.py``) interpret those records.

Units are pixels, seconds and kilograms; forces are kg·px/s². The world is y-up (PyMunk's
convention): the floor is ``y = 0``, the ceiling ``y = height``; the pictures flip it.

Ball (thesis eq. 4.1)::

    m·a = m·g − K_drag·|v|²·v̂ + w

gravity through PyMunk, quadratic drag and the constant horizontal wind ``w`` applied by us at
every substep. Rackets (thesis eqs. 4.3, 4.4)::

    ẍ = F / m_racket        θ̈ = T / I_racket

A racket is a dynamic rigid bar whose centre of mass sits on its pivot at the handle end
(so gravity and the horizontal force create no torque about the pivot and the two equations
decouple exactly). A groove joint keeps the pivot on a horizontal line inside the racket's own
half, a rotary limit joint bounds its angle, and the force and torque are applied through two
*force-limited velocity servos* — a motor driving the angular speed towards ±ω_max with at most
``|T|`` and a pivot joint to a kinematic carriage driving the speed towards ±v_max with at most
``|F|``. Below the caps this is exactly ``ẍ = F/m``, ``θ̈ = T/I``; at the caps the speed stays
put. Applying them this way costs four writes per control step instead of two per substep, and
the caps need no per-substep Python (see ``benchmarks/env_speed.py``).

Velocity staggering: PyMunk integrates positions first with the current velocity, then
velocities (forward Euler). We launch a ball with half a substep's acceleration added to its
velocity (the leapfrog start), which turns the same update into the second-order leapfrog
scheme: free flight without drag follows the closed-form parabola to rounding error, and with
drag stays within a fraction of a pixel of an accurate ODE solution (``tests/test_physics.py``).
The ball's velocity as read is therefore the velocity half a substep ahead (≤ 3.3 px/s from the
instantaneous value under gravity alone).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, NamedTuple

import pymunk

from tennis2d.validation import field_names, refuse_unknown

try:  # Chipmunk's C functions, as PyMunk's own properties call them (see _fast_api below)
    from pymunk._chipmunk_cffi import lib as _cp
except ImportError:  # pragma: no cover - a PyMunk without the cffi module: public API
    _cp = None

__all__ = [
    "BallState",
    "Contact",
    "CourtConfig",
    "FlightContact",
    "PhysicalParams",
    "Physics",
    "RacketState",
    "free_flight",
    "free_flight_until_contact",
]

# Collision types and filter categories.
_BALL, _FLOOR, _NET, _CEILING, _RACKET0 = 1, 2, 3, 4, 10
_CAT_BALL, _CAT_RACKET, _CAT_STATIC = 0b001, 0b010, 0b100


@dataclass(frozen=True)
class CourtConfig:
    """Fixed constants of the scene, engine and rackets (not shifted by dynamics schedules).

    All lengths in px, times in s, masses in kg, forces in kg·px/s², torques in kg·px²/s².
    One px is meant as one centimetre: gravity is 981 px/s², the court is 8 m × 6 m.
    """

    width: float = 800.0  # scene width
    height: float = 600.0  # ceiling height
    net_x: float = 400.0  # centre line of the net
    net_height: float = 100.0  # top of the net above the floor
    net_half_thickness: float = 3.0
    gravity: float = 981.0  # downward acceleration
    control_dt: float = 1.0 / 15.0  # one agent decision (thesis: 15 Hz)
    substeps: int = 10  # PyMunk steps per control step (1/150 s each)
    solver_iterations: int = 10
    ball_radius: float = 10.0
    racket_length: float = 80.0  # the rally's drop region is 1.5 racket lengths
    racket_half_thickness: float = 4.0
    racket_line_y: float = 90.0  # height of the horizontal line the pivots slide on
    racket_mass: float = 0.3
    max_force: float = 600.0  # |F| at action ±1 → 2000 px/s² on the racket
    max_torque: float = 60000.0  # |T| at action ±1 → 93.75 rad/s² with I = m L²/3
    max_speed: float = 300.0  # racket speed cap (px/s)
    max_angular_speed: float = 8.0  # racket angular-speed cap (rad/s): tip ≤ 640 px/s
    angle_limit: float = math.radians(150.0)  # |angle| ≤ this, 0 = pointing at the net
    left_range: tuple[float, float] = (20.0, 300.0)  # pivot x range of the left racket
    right_range: tuple[float, float] = (500.0, 780.0)  # pivot x range of the right racket

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, tuple) else (value,)
            for v in values:
                if not math.isfinite(v):
                    raise ValueError(f"CourtConfig.{f.name} must be finite, got {value!r}")
        positive = [
            "width", "height", "net_height", "gravity", "control_dt", "ball_radius",
            "racket_length", "racket_half_thickness", "racket_mass", "max_force",
            "max_torque", "max_speed", "max_angular_speed", "angle_limit",
        ]  # fmt: skip
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"CourtConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if self.substeps < 1 or self.solver_iterations < 1:
            raise ValueError("CourtConfig.substeps and solver_iterations must be >= 1")
        if not 0 < self.net_x < self.width:
            raise ValueError(f"CourtConfig.net_x must lie in (0, {self.width}), got {self.net_x}")
        for name in ("left_range", "right_range"):
            lo, hi = getattr(self, name)
            if not 0 <= lo < hi <= self.width:
                raise ValueError(f"CourtConfig.{name} must satisfy 0 <= lo < hi <= width")

    @property
    def dt(self) -> float:
        """Length of one PyMunk substep (s)."""
        return self.control_dt / self.substeps

    @property
    def racket_moment(self) -> float:
        """Moment of inertia of the racket (a thin rod) about its pivot, kg·px²."""
        return self.racket_mass * self.racket_length**2 / 3.0


def _param(default: float, low: float, high: float, low_open: bool, doc: str) -> Any:
    return field(default=default, metadata={"range": (low, high, low_open), "doc": doc})


@dataclass(frozen=True)
class PhysicalParams:
    """The physical parameters that dynamics schedules may shift.

    Every field is validated on construction: a NaN, an out-of-range value or an unknown field
    (through :meth:`from_dict`) raises :class:`ValueError` naming the field and its range.
    Combined contact coefficients are products (PyMunk's rule): e.g. a ball-floor bounce keeps
    ``ball_elasticity * floor_elasticity`` of the normal speed.
    """

    ball_mass: float = _param(0.057, 0.0, 10.0, True, "ball mass, kg")
    wind: float = _param(0.0, -100.0, 100.0, False, "horizontal wind force, kg·px/s², + = right")
    drag: float = _param(4e-5, 0.0, 1e-2, False, "quadratic drag constant K_drag, kg/px")
    ball_elasticity: float = _param(0.9, 0.0, 1.0, False, "ball elasticity")
    floor_elasticity: float = _param(0.85, 0.0, 1.0, False, "floor elasticity")
    net_elasticity: float = _param(0.3, 0.0, 1.0, False, "net elasticity")
    ceiling_elasticity: float = _param(0.9, 0.0, 1.0, False, "ceiling elasticity")
    racket_elasticity: float = _param(0.9, 0.0, 1.0, False, "racket elasticity")
    ball_friction: float = _param(0.6, 0.0, 10.0, False, "ball friction coefficient")
    floor_friction: float = _param(0.5, 0.0, 10.0, False, "floor friction coefficient")
    net_friction: float = _param(0.5, 0.0, 10.0, False, "net friction coefficient")
    ceiling_friction: float = _param(0.5, 0.0, 10.0, False, "ceiling friction coefficient")
    racket_friction: float = _param(0.8, 0.0, 10.0, False, "racket friction coefficient")

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            low, high, low_open = f.metadata["range"]
            interval = f"{'(' if low_open else '['}{low:g}, {high:g}]"
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise ValueError(
                    f"{f.name} must be a number in {interval} ({f.metadata['doc']}), got {value!r}"
                ) from None
            if not math.isfinite(v) or v < low or v > high or (low_open and v == low):
                raise ValueError(
                    f"{f.name} must be a finite number in {interval} ({f.metadata['doc']}), "
                    f"got {value!r}"
                )
            object.__setattr__(self, f.name, v)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> PhysicalParams:
        """Build from a mapping, rejecting unknown keys with the list of known ones."""
        refuse_unknown(values, field_names(cls), "physical parameter(s)")
        return cls(**values)

    def replace(self, **changes: Any) -> PhysicalParams:
        """A copy with some fields changed (validated; unknown names raise ValueError)."""
        return PhysicalParams.from_dict({**self.as_dict(), **changes})

    def as_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


class BallState(NamedTuple):
    x: float
    y: float
    vx: float
    vy: float
    angular_velocity: float  # rad/s, counter-clockwise positive


class RacketState(NamedTuple):
    x: float  # pivot x (px)
    vx: float  # px/s
    angle: float  # rad, 0 = pointing at the net, counter-clockwise positive (y-up)
    angular_velocity: float  # rad/s, counter-clockwise positive


class Contact(NamedTuple):
    """A contact that began during a control step."""

    kind: str  # "floor", "net", "ceiling" or "racket"
    substep: int  # index of the substep (0-based) inside the control step
    x: float  # ball position when the contact began
    y: float
    racket: int  # racket index for kind == "racket", else -1


# -- fast accessors --------------------------------------------------------------------
# PyMunk's property setters and getters cost ≈ 0.5 µs each, as much as half a bare
# ``space.step``; the C functions they wrap cost ≈ 0.15-0.23 µs. The hot loop (ten substeps per
# control step) goes through these; everything else uses the public API. Both paths give the
# same numbers (tests/test_physics.py runs a rollout both ways).
if _cp is not None:

    def _handle(obj: Any) -> Any:
        return obj._body if isinstance(obj, pymunk.Body) else obj._constraint

    _set_force = _cp.cpBodySetForce
    _get_position = _cp.cpBodyGetPosition
    _get_velocity = _cp.cpBodyGetVelocity
    _get_angle = _cp.cpBodyGetAngle
    _get_angular_velocity = _cp.cpBodyGetAngularVelocity
    _set_velocity = _cp.cpBodySetVelocity
    _set_angular_velocity = _cp.cpBodySetAngularVelocity
    _set_max_force = _cp.cpConstraintSetMaxForce
    _set_rate = _cp.cpSimpleMotorSetRate
else:  # pragma: no cover

    def _handle(obj: Any) -> Any:
        return obj

    def _set_force(b: Any, f: Any) -> None:
        b.force = f

    def _get_position(b: Any) -> Any:
        return b.position

    def _get_velocity(b: Any) -> Any:
        return b.velocity

    def _get_angle(b: Any) -> float:
        return b.angle

    def _get_angular_velocity(b: Any) -> float:
        return b.angular_velocity

    def _set_velocity(b: Any, v: Any) -> None:
        b.velocity = v

    def _set_angular_velocity(b: Any, w: float) -> None:
        b.angular_velocity = w

    def _set_max_force(c: Any, f: float) -> None:
        c.max_force = f

    def _set_rate(c: Any, r: float) -> None:
        c.rate = r


def ball_moment(mass: float, radius: float) -> float:
    """Moment of inertia of a hollow ball (a tennis ball), 2/3·m·r²."""
    return 2.0 / 3.0 * mass * radius * radius


def _walls(court: CourtConfig) -> list[tuple[str, tuple[float, float], tuple[float, float], float]]:
    """The static segments ``(kind, a, b, radius)`` the ball can touch: floor, ceiling, net.

    The floor reaches a court's width past either end, so a ball rolling out is seen."""
    wide, top, r_net = court.width, court.height, court.net_half_thickness
    return [
        ("floor", (-wide, -10.0), (2 * wide, -10.0), 10.0),
        ("ceiling", (-wide, top + 10.0), (2 * wide, top + 10.0), 10.0),
        ("net", (court.net_x, 0.0), (court.net_x, court.net_height - r_net), r_net),
    ]


def free_flight(
    state: tuple[float, float, float, float],
    params: PhysicalParams,
    court: CourtConfig,
    n_control_steps: int,
) -> list[tuple[float, float, float, float]]:
    """The ball's free flight (no contacts) exactly as :class:`Physics` integrates it.

    ``state`` is ``(x, y, vx, vy)`` at a control-step boundary as read from the simulator;
    returns the states at the next ``n_control_steps`` boundaries. The float operations are
    those of Chipmunk's integrator in the same order, so the result equals the simulator's
    flight bit for bit while nothing is touched (tested).
    """
    return _integrate(state, params, court, n_control_steps, (), ())[0]


class FlightContact(NamedTuple):
    """Where a free flight first touches something (:func:`free_flight_until_contact`)."""

    kind: str  # "floor", "net", "ceiling" or "keep_out"
    step: int  # the control step (0-based) during which it began
    substep: int  # and its substep
    x: float  # ball position then
    y: float


def _distance_sq(x: float, y: float, a: tuple[float, float], b: tuple[float, float]) -> float:
    """The squared distance from (x, y) to the segment a-b, as Chipmunk's circle-segment test
    takes it (the closest point by the clamped projection)."""
    (ax, ay), (bx, by) = a, b
    sx, sy = bx - ax, by - ay
    length_sq = sx * sx + sy * sy
    t = 0.0 if length_sq == 0.0 else min(max(((x - ax) * sx + (y - ay) * sy) / length_sq, 0.0), 1.0)
    dx, dy = x - (ax * (1.0 - t) + bx * t), y - (ay * (1.0 - t) + by * t)
    return dx * dx + dy * dy


def free_flight_until_contact(
    state: tuple[float, float, float, float],
    params: PhysicalParams,
    court: CourtConfig,
    n_control_steps: int,
    keep_out: tuple[tuple[float, float, float, float], ...] = (),
) -> tuple[list[tuple[float, float, float, float]], FlightContact | None]:
    """The ball's flight as :class:`Physics` integrates it with no racket in the world, up to
    its first contact with the floor, the net or the ceiling.

    ``state`` is ``(x, y, vx, vy)`` at a control-step boundary as read from the simulator.
    Returns the states at the boundaries of the control steps completed before the contact
    and the contact (None if the ball touches nothing within ``n_control_steps`` steps: then
    every step's state). The floats are those of :func:`free_flight`, and a contact is
    detected as Chipmunk does, after each substep's position update, so the contact and
    every state equal the simulator's (tested; a ball grazing a wall to the last bit may
    differ). ``keep_out``: regions ``(x0, x1, y, radius)``, the points within ``radius`` of
    the horizontal segment from ``(x0, y)`` to ``(x1, y)``; the flight also stops, with kind
    ``"keep_out"``, where the ball's centre enters one (say, wherever a racket could reach it).
    """
    r = court.ball_radius
    # Each wall's bounding box grown by the ball's radius: only a ball centre inside one can
    # touch that wall (Chipmunk's broad phase), and the exact test follows.
    walls = []
    for kind, a, b, radius in _walls(court):
        reach = r + radius
        box = (min(a[0], b[0]) - reach, max(a[0], b[0]) + reach,
               min(a[1], b[1]) - reach, max(a[1], b[1]) + reach)  # fmt: skip
        walls.append((kind, box, a, b, reach * reach))
    zones = [((x0, y0), (x1, y0), radius * radius) for x0, x1, y0, radius in keep_out]
    return _integrate(state, params, court, n_control_steps, tuple(walls), tuple(zones))


def _integrate(
    state: tuple[float, float, float, float],
    params: PhysicalParams,
    court: CourtConfig,
    n_control_steps: int,
    walls: tuple[Any, ...],
    zones: tuple[Any, ...],
) -> tuple[list[tuple[float, float, float, float]], FlightContact | None]:
    """Physics.step's forces, then Chipmunk's position-first update, substep by substep; after
    each position update, the contact tests of ``walls`` (``(kind, box, a, b, reach²)``) and
    ``zones`` (``(a, b, radius²)``)."""
    x, y, vx, vy = (float(v) for v in state)
    dt = court.dt
    minv = 1.0 / params.ball_mass
    k, w, gy = params.drag, params.wind, -court.gravity
    half = 0.5 * dt
    sqrt = math.sqrt
    checks = bool(walls or zones)
    out: list[tuple[float, float, float, float]] = []
    for step in range(n_control_steps):
        ks = k * sqrt(vx * vx + vy * vy)
        ax, ay = (w - ks * vx) * minv, gy - ks * vy * minv
        for sub in range(court.substeps):
            ux = vx + ax * half
            uy = vy + ay * half
            ks = k * sqrt(ux * ux + uy * uy)
            fx = w - ks * ux
            fy = -ks * uy
            x = x + vx * dt
            y = y + vy * dt
            if checks:  # (free_flight has none: DynARL's true predictor, a hot path)
                for kind, (left, right, bottom, top), a, b, reach_sq in walls:
                    if (
                        left <= x <= right
                        and bottom <= y <= top
                        and _distance_sq(x, y, a, b) < reach_sq
                    ):
                        return out, FlightContact(kind, step, sub, x, y)
                for a, b, radius_sq in zones:
                    if _distance_sq(x, y, a, b) <= radius_sq:  # closed, like a racket's reach
                        return out, FlightContact("keep_out", step, sub, x, y)
            ax = fx * minv
            ay = gy + fy * minv
            vx = vx + ax * dt
            vy = vy + ay * dt
        out.append((x, y, vx, vy))
    return out, None


class _Racket:
    """One racket: its body, shape, joints and servos."""

    def __init__(self, space: pymunk.Space, court: CourtConfig, index: int) -> None:
        self.index = index
        self.lo, self.hi = court.left_range if index == 0 else court.right_range
        self.forward = 1.0 if index == 0 else -1.0  # direction of the net along x
        y = court.racket_line_y
        body = pymunk.Body(court.racket_mass, court.racket_moment)
        body.center_of_gravity = (0.0, 0.0)  # the pivot (see module docstring)
        shape = pymunk.Segment(
            body, (0.0, 0.0), (self.forward * court.racket_length, 0.0),
            court.racket_half_thickness,
        )  # fmt: skip
        shape.collision_type = _RACKET0 + index
        shape.filter = pymunk.ShapeFilter(categories=_CAT_RACKET, mask=_CAT_BALL)
        static = space.static_body
        groove = pymunk.GrooveJoint(static, body, (self.lo, y), (self.hi, y), (0.0, 0.0))
        limit = pymunk.RotaryLimitJoint(static, body, -court.angle_limit, court.angle_limit)
        # Correct most of an overshoot within one substep (PyMunk's default takes many), so a
        # racket swung into its limit stops there instead of sinking a few degrees past it.
        limit.error_bias = 0.1 ** (1.0 / court.dt)
        motor = pymunk.SimpleMotor(static, body, 0.0)
        motor.max_force = 0.0
        carriage = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        drive = pymunk.PivotJoint(carriage, body, (0.0, 0.0), (0.0, 0.0))
        drive.max_bias = 0.0  # match velocity only, never pull towards the carriage
        drive.max_force = 0.0
        space.add(body, shape, groove, limit, motor, carriage, drive)
        self.body, self.shape, self.motor, self.carriage, self.drive = (
            body, shape, motor, carriage, drive,
        )  # fmt: skip
        self.groove, self.limit = groove, limit
        self.detached = False  # taken out of the space (Physics.detach_racket)
        self.y = y
        self.h_body, self.h_motor, self.h_drive, self.h_carriage = (
            _handle(body), _handle(motor), _handle(drive), _handle(carriage),
        )  # fmt: skip
        self.action = (0.0, 0.0)  # the (torque, force) the servos are set to

    def place(self, x: float, angle: float, vx: float, angular_velocity: float) -> None:
        self.body.position = (x, self.y)
        self.body.angle = angle
        self.body.velocity = (vx, 0.0)
        self.body.angular_velocity = angular_velocity
        self.carriage.position = (x, self.y)
        self.carriage.velocity = (0.0, 0.0)
        self.motor.max_force = 0.0
        self.drive.max_force = 0.0
        self.action = (0.0, 0.0)


class Physics:
    """The PyMunk world of one rally or single-agent episode.

    ``n_rackets`` is 1 (left racket only) or 2 (left and right). Use :meth:`place_ball` and
    :meth:`place_racket` to set a start state, :meth:`step` to advance one control step.
    """

    # Step Chipmunk directly rather than through ``pymunk.Space.step`` (same numbers; False:
    # the wrapper, for benchmarks/env_speed.py's comparison). Read when a world is built.
    direct_step: ClassVar[bool] = True

    def __init__(
        self,
        court: CourtConfig | None = None,
        params: PhysicalParams | None = None,
        n_rackets: int = 1,
    ) -> None:
        if n_rackets not in (1, 2):
            raise ValueError(f"n_rackets must be 1 or 2, got {n_rackets!r}")
        self.court = court = court or CourtConfig()
        space = pymunk.Space(threaded=False)
        space.threads = 1
        space.iterations = court.solver_iterations
        space.gravity = (0.0, -court.gravity)
        self.space = space
        # Space.step is cpSpaceStep inside checks of bodies added since the last step and of
        # adds / removes queued by callbacks. This world adds nothing once built (its masses
        # are validated by PhysicalParams) and its callbacks only record contacts, so the C
        # function is called directly: the same numbers, less time per control step (the
        # benchmarks/env_speed.py ratio "via Space.step / direct").
        direct = _cp is not None and Physics.direct_step
        self._space_step = (
            functools.partial(_cp.cpSpaceStep, space._space) if direct else space.step
        )
        self._dt = court.dt
        self._gy = -court.gravity

        self._build_walls()
        self._build_ball()
        self.rackets = [_Racket(space, court, i) for i in range(n_rackets)]
        self._watch_contacts()
        self.substep_hook: Any = None  # tests: called after every substep with (physics, k)
        self.set_params(params or PhysicalParams())  # sets self.params
        self.time = 0.0

    # -- construction -------------------------------------------------------------------
    def _build_walls(self) -> None:
        """Floor, ceiling and net: static segments that only the ball collides with."""
        space = self.space
        ctypes = {"floor": _FLOOR, "net": _NET, "ceiling": _CEILING}
        shapes = {}
        for kind, a, b, radius in _walls(self.court):
            shape = pymunk.Segment(space.static_body, a, b, radius)
            shape.collision_type = ctypes[kind]
            shape.filter = pymunk.ShapeFilter(categories=_CAT_STATIC, mask=_CAT_BALL)
            space.add(shape)
            shapes[kind] = shape
        self._floor, self._ceiling, self._net = shapes["floor"], shapes["ceiling"], shapes["net"]

    def _build_ball(self) -> None:
        """The ball: its mass and moment are set by :meth:`set_params`."""
        ball = pymunk.Body(1.0, 1.0)
        ball_shape = pymunk.Circle(ball, self.court.ball_radius)
        ball_shape.collision_type = _BALL
        ball_shape.filter = pymunk.ShapeFilter(categories=_CAT_BALL)
        self.space.add(ball, ball_shape)
        self.ball, self._ball_shape = ball, ball_shape
        self._h_ball = _handle(ball)

    def _watch_contacts(self) -> None:
        """Contact bookkeeping: begin/separate callbacks run only when contacts change, so a
        ball in free flight costs no Python callback at all."""
        self.contacts: list[Contact] = []
        self._touching = 0  # shapes currently touching the ball
        self._dirty = False  # a contact began, goes on or ended during the last substep
        space = self.space
        for ctype, kind in ((_FLOOR, "floor"), (_NET, "net"), (_CEILING, "ceiling")):
            space.on_collision(
                _BALL, ctype, begin=self._on_begin, separate=self._on_separate, data=(kind, -1)
            )
        for racket in self.rackets:
            space.on_collision(
                _BALL,
                _RACKET0 + racket.index,
                begin=self._on_begin,
                separate=self._on_separate,
                data=("racket", racket.index),
            )

    # -- parameters ---------------------------------------------------------------------
    def set_params(self, params: PhysicalParams) -> None:
        """Apply new physical parameters (takes effect from the next substep)."""
        if not isinstance(params, PhysicalParams):
            raise TypeError(f"params must be a PhysicalParams, got {type(params).__name__}")
        self.params = params
        r = self.court.ball_radius
        self.ball.mass = params.ball_mass
        self.ball.moment = ball_moment(params.ball_mass, r)
        self._minv = 1.0 / params.ball_mass  # Chipmunk stores m_inv = 1/m the same way
        self._ball_shape.elasticity = params.ball_elasticity
        self._ball_shape.friction = params.ball_friction
        self._floor.elasticity, self._floor.friction = (
            params.floor_elasticity, params.floor_friction,
        )  # fmt: skip
        self._net.elasticity, self._net.friction = params.net_elasticity, params.net_friction
        self._ceiling.elasticity, self._ceiling.friction = (
            params.ceiling_elasticity, params.ceiling_friction,
        )  # fmt: skip
        for racket in self.rackets:
            racket.shape.elasticity = params.racket_elasticity
            racket.shape.friction = params.racket_friction

    # -- state --------------------------------------------------------------------------
    def place_ball(
        self, x: float, y: float, vx: float, vy: float, angular_velocity: float = 0.0
    ) -> None:
        """Put the ball at ``(x, y)`` launched with velocity ``(vx, vy)``.

        Adds half a substep of acceleration to the velocity (leapfrog start, see module doc).
        """
        p = self.params
        s = math.hypot(vx, vy)
        ax = (p.wind - p.drag * s * vx) / p.ball_mass
        ay = self._gy - p.drag * s * vy / p.ball_mass
        half = 0.5 * self._dt
        self.ball.position = (x, y)
        self.ball.velocity = (vx + ax * half, vy + ay * half)
        self.ball.angular_velocity = angular_velocity
        self.ball.angle = 0.0
        self.ball.force = (0.0, 0.0)

    def set_ball_state(
        self, x: float, y: float, vx: float, vy: float, angular_velocity: float = 0.0
    ) -> None:
        """Set the ball's state exactly as read (no leapfrog correction): for snapshots."""
        self.ball.position = (x, y)
        self.ball.velocity = (vx, vy)
        self.ball.angular_velocity = angular_velocity

    def place_racket(
        self,
        index: int,
        x: float,
        angle: float = 0.0,
        vx: float = 0.0,
        angular_velocity: float = 0.0,
    ) -> None:
        """Put racket ``index``'s pivot at ``x`` (clipped to its range) with the given state."""
        racket = self.rackets[index]
        lim = self.court.angle_limit
        racket.place(
            min(max(x, racket.lo), racket.hi), min(max(angle, -lim), lim), vx, angular_velocity
        )

    # -- the read API: what the envs, wrappers and planners may know of the world --------
    @property
    def ball_in_contact(self) -> bool:
        """Whether the ball touches any shape now (a planner waits for free flight)."""
        return self._touching > 0

    def ball_state(self) -> BallState:
        """The ball, named: position (px), velocity (px/s), spin (rad/s)."""
        return BallState(*self.ball_values())

    def racket_state(self, index: int) -> RacketState:
        """Racket ``index``, named: pivot x (px), vx (px/s), angle (rad), angular velocity."""
        return RacketState(*self.racket_values(index))

    def ball_values(self) -> tuple[float, float, float, float, float]:
        """:meth:`ball_state` as a plain tuple (the hot path: no NamedTuple built)."""
        h = self._h_ball
        p, v = _get_position(h), _get_velocity(h)
        return p.x, p.y, v.x, v.y, _get_angular_velocity(h)

    def racket_values(self, index: int) -> tuple[float, float, float, float]:
        """:meth:`racket_state` as a plain tuple (the hot path)."""
        h = self.rackets[index].h_body
        return _get_position(h).x, _get_velocity(h).x, _get_angle(h), _get_angular_velocity(h)

    def snapshot(self) -> dict[str, Any]:
        """The state of the bodies and servos, for :meth:`restore` (e.g. in a planner's copy).

        Restoring into a fresh world reproduces a fresh world exactly; mid-contact, PyMunk's
        contact and joint caches are not part of the snapshot, so a copy may drift slightly.
        """
        b = self.ball
        return {
            "params": self.params,
            "time": self.time,
            "ball": (*b.position, *b.velocity, b.angle, b.angular_velocity),
            "rackets": [(*self.racket_values(i), r.action) for i, r in enumerate(self.rackets)],
        }

    def restore(self, state: dict[str, Any]) -> None:
        """Set the bodies and servos from a :meth:`snapshot` of a world with as many rackets."""
        if len(state["rackets"]) != len(self.rackets):
            raise ValueError("snapshot has a different number of rackets")
        self.set_params(state["params"])
        self.time = state["time"]
        x, y, vx, vy, angle, w = state["ball"]
        self.set_ball_state(x, y, vx, vy, w)
        self.ball.angle = angle
        for i, (rx, rvx, ra, rw, action) in enumerate(state["rackets"]):
            self.rackets[i].place(rx, ra, rvx, rw)
            self.set_action(i, *action)

    def detach_racket(self, index: int) -> None:
        """Take racket ``index`` out of the world: nothing touches it any more and the solver
        no longer spends time on its joints (a planner's copy in which one racket plays). Its
        state stays as it was, and its servos ignore :meth:`set_action`. The rest of the world
        moves exactly as it would beside the racket untouched, since no joint links the two."""
        racket = self.rackets[index]
        if racket.detached:
            return
        self.space.remove(
            racket.body, racket.shape, racket.groove, racket.limit, racket.motor,
            racket.carriage, racket.drive,
        )  # fmt: skip
        racket.detached = True

    def racket_segment(self, index: int) -> tuple[tuple[float, float], tuple[float, float]]:
        """World coordinates of the racket's two ends (pivot first)."""
        r = self.rackets[index]
        (px, py), a = r.body.position, r.body.angle
        length = r.forward * self.court.racket_length
        return (px, py), (px + length * math.cos(a), py + length * math.sin(a))

    # -- contacts -----------------------------------------------------------------------
    def _on_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        kind, racket = data
        x, y = self.ball.position
        self.contacts.append(Contact(kind, -1, x, y, racket))  # substep filled in by step()
        self._touching += 1
        self._dirty = True  # read the velocity back after this substep

    def _on_separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self._touching -= 1
        self._dirty = True

    # -- stepping -----------------------------------------------------------------------
    def set_action(self, index: int, torque: float, force: float) -> None:
        """Drive racket ``index`` with a normalised action in [-1, 1]² for the next step.

        ``torque`` > 0 is clockwise and ``force`` > 0 points right (thesis convention).
        Validation of shapes and finiteness happens in the environments; here the values
        are clipped so the physics can never be driven past its limits.
        """
        racket = self.rackets[index]
        torque = min(max(torque, -1.0), 1.0)
        force = min(max(force, -1.0), 1.0)
        last_torque, last_force = racket.action
        court = self.court
        if torque != last_torque:
            # SimpleMotor drives body_b's angular velocity towards -rate; clockwise is < 0.
            w = court.max_angular_speed
            _set_rate(racket.h_motor, w if torque > 0 else -w)
            _set_max_force(racket.h_motor, abs(torque) * court.max_torque)
        if force != last_force:
            # The carriage's position does not matter: the drive's anchors sit on both
            # centres of gravity and its position correction is off (max_bias = 0).
            v = court.max_speed
            _set_velocity(racket.h_carriage, (v if force > 0 else -v, 0.0))
            _set_max_force(racket.h_drive, abs(force) * court.max_force)
        racket.action = (torque, force)

    def step(self) -> list[Contact]:
        """Advance one control step; return the contacts that began during it, in order."""
        self.contacts = contacts = []
        space_step = self._space_step
        h = self._h_ball
        set_force = _set_force
        dt, minv, gy = self._dt, self._minv, self._gy
        p = self.params
        k, w = p.drag, p.wind
        hook = self.substep_hook
        v = _get_velocity(h)
        vx, vy = v.x, v.y
        sqrt = math.sqrt
        half = 0.5 * dt
        # The stored velocity is half a substep behind the end of the coming position update
        # (see the module doc); the drag is taken at the velocity predicted for that moment
        # with the last substep's acceleration, which keeps the scheme second order.
        ks = k * sqrt(vx * vx + vy * vy)
        ax, ay = (w - ks * vx) * minv, gy - ks * vy * minv
        for sub in range(self.court.substeps):
            ux = vx + ax * half
            uy = vy + ay * half
            ks = k * sqrt(ux * ux + uy * uy)
            fx = w - ks * ux
            fy = -ks * uy
            set_force(h, (fx, fy))
            space_step(dt)
            ax = fx * minv
            ay = gy + fy * minv
            if self._dirty:
                # A contact began, goes on or ended: the solver changed the velocity.
                self._dirty = self._touching > 0
                i = len(contacts) - 1
                while i >= 0 and contacts[i].substep < 0:
                    contacts[i] = contacts[i]._replace(substep=sub)
                    i -= 1
                v = _get_velocity(h)
                vx, vy = v.x, v.y
            else:
                # Free flight: Chipmunk's v·damping + (g + f/m)·dt with damping 1 and g_x 0.
                vx = vx + ax * dt
                vy = vy + ay * dt
            if hook is not None:
                hook(self, sub)
        self.time += self.court.control_dt
        if contacts or self._touching:
            # Only a ball's push can take a racket past its caps (see _clamp_rackets).
            self._clamp_rackets()
        return contacts

    def _clamp_rackets(self) -> None:
        # The servos never drive a racket past its caps and the joints only stop it; a hard
        # clamp catches the rare overshoot from the ball's impulse.
        court = self.court
        vmax, wmax = court.max_speed, court.max_angular_speed
        for racket in self.rackets:
            h = racket.h_body
            vx = _get_velocity(h).x
            if vx > vmax or vx < -vmax:
                _set_velocity(h, (math.copysign(vmax, vx), 0.0))
            w = _get_angular_velocity(h)
            if w > wmax or w < -wmax:
                _set_angular_velocity(h, math.copysign(wmax, w))
