"""Tasks: start distributions and the rules of the game (thesis §4.2, §4.3).

A task knows how an episode starts and how to read the physics' contacts as game events; it
knows nothing of rewards (``rewards.py`` turns events into rewards) nor of the agent APIs.

Single-agent rules (the agent holds the left racket, the target lies on the right):

* the episode ends with a *landing* when the ball, after the agent has hit it, first touches
  the floor right of the net; the landing x decides reward and success;
* it fails on a hit before the first bounce (Counter only: the ball must bounce once on the
  agent's side first), on a second bounce on the agent's side before a hit, on the ball touching
  the agent's side of the floor after the agent's hit, on the ball landing right of the net
  without a hit, on the ball leaving the world (|x| past the walls), or at rest (slower than
  ``REST_SPEED`` for ``REST_STEPS`` control steps); a time limit truncates.

Rally rules (two rackets, like real tennis): a *return* is a hit by the racket other than the
last one to hit; both sides' bounce counts restart at every return, and the rally ends when the
ball bounces a second time on one side, leaves the world, comes to rest, or at the time limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tennis2d.physics import Contact, CourtConfig, Physics

__all__ = [
    "TASKS",
    "TASK_NAMES",
    "Counter",
    "RallyEvents",
    "RallyTask",
    "Serve",
    "SingleEvents",
    "SingleTask",
    "Smash",
    "Target",
    "make_task",
]

REST_SPEED = 10.0  # px/s
REST_STEPS = 15  # control steps (1 s)

LEFT, RIGHT = 0, 1  # sides of the court, also the rackets that own them


def _side(x: float, court: CourtConfig) -> int:
    return LEFT if x < court.net_x else RIGHT


def _flight_end(task: SingleTask | RallyTask, x: float, y: float, vx: float, vy: float) -> str:
    """ "out" when the ball has left the world, "rest" after REST_STEPS slow steps, else ""."""
    court = task.court
    r = court.ball_radius
    if x < -r or x > court.width + r or y < -r or y > court.height + r:
        return "out"
    if vx * vx + vy * vy < REST_SPEED * REST_SPEED:
        task.slow_steps += 1
        return "rest" if task.slow_steps >= REST_STEPS else ""
    task.slow_steps = 0
    return ""


@dataclass(frozen=True, slots=True)
class Target:
    """The red target: a rectangle standing on the floor right of the net.

    It spans ``[x - width/2, x + width/2]`` horizontally and ``[0, height]`` up from the floor,
    and the renderer draws exactly this rectangle. A landing is a success when the ball's disk
    (radius ``ball_radius``, centred where the ball was when it touched the floor) touches the
    rectangle, which is what a viewer sees: a ball landing with its centre up to
    ``width/2 + ball_radius`` from the target's centre touches it (30 px with the defaults: a
    40-px target, a ball of radius 10 px).
    """

    x: float
    width: float = 40.0  # px
    height: float = 12.0  # px

    def touches(self, ball_x: float, ball_y: float, ball_radius: float) -> bool:
        """Whether the disk at ``(ball_x, ball_y)`` of ``ball_radius`` meets the rectangle."""
        dx = max(abs(ball_x - self.x) - 0.5 * self.width, 0.0)
        dy = max(ball_y - self.height, -ball_y, 0.0)
        return dx * dx + dy * dy <= ball_radius * ball_radius


@dataclass(slots=True)
class SingleEvents:
    """What happened during one control step of a single-agent task."""

    hit: bool = False  # the racket began a contact with the ball
    bounces: list[tuple[int, float]] = field(default_factory=list)  # (side, x) floor contacts
    net_contact: bool = False
    ceiling_contact: bool = False
    net_pass: bool = False  # the agent's ball crossed the net to the right this step
    landing_x: float | None = None  # x of the landing right of the net (ends the episode)
    success: bool = False  # the landing ball touches the target (``Target.touches``)
    outcome: str = ""  # "" while playing; "landed" or the reason of failure

    @property
    def terminated(self) -> bool:
        return bool(self.outcome)

    def as_info(self) -> dict:
        return {
            "hit": self.hit,
            "bounces": [("left" if s == LEFT else "right", x) for s, x in self.bounces]
            if self.bounces
            else [],
            "net_contact": self.net_contact,
            "ceiling_contact": self.ceiling_contact,
            "net_pass": self.net_pass,
            "landing_x": self.landing_x,
            "success": self.success,
            "outcome": self.outcome,
        }


class SingleTask:
    """Base of the single-agent tasks; subclasses set the start and the bounce rule."""

    name = ""
    racket_start = (150.0, math.pi / 2)  # pivot x, angle (upright)
    must_bounce_first = False  # Counter: a hit before the first bounce fails
    target_width = 40.0  # px, as drawn
    target_height = 12.0  # px, as drawn
    target_range = (440.0, 760.0)  # target centre, px
    distance_scale = 400.0  # d = |x_target - x_drop| / distance_scale (the half-court width)

    def __init__(self, court: CourtConfig, distance_scale: float | None = None) -> None:
        self.court = court
        if distance_scale is not None:
            if not (isinstance(distance_scale, int | float) and math.isfinite(distance_scale)) or (
                distance_scale <= 0
            ):
                raise ValueError(
                    f"distance_scale must be a positive number, got {distance_scale!r}"
                )
            self.distance_scale = float(distance_scale)
        self.target_x = 0.5 * (self.target_range[0] + self.target_range[1])

    @property
    def target(self) -> Target:
        """The target of the current episode, as drawn and as success is judged."""
        return Target(self.target_x, self.target_width, self.target_height)

    # -- episode start ------------------------------------------------------------------
    def launch(self, rng: np.random.Generator) -> tuple[float, float, float, float]:
        """The ball's start ``(x, y, vx, vy)``."""
        raise NotImplementedError

    def reset(self, physics: Physics, rng: np.random.Generator) -> None:
        x, angle = self.racket_start
        physics.place_racket(0, x, angle)
        physics.place_ball(*self.launch(rng))
        self.target_x = float(rng.uniform(*self.target_range))
        self.hits = 0
        self.bounces_before_hit = 0
        self.passed_net = False
        self.slow_steps = 0
        self.prev_x = physics.ball.position.x

    def distance(self, landing_x: float, target_x: float | None = None) -> float:
        """Normalised distance of a landing from the target centre (0 on the centre);
        ``target_x``: another target's centre than this episode's (for relabeling)."""
        target = self.target_x if target_x is None else target_x
        return abs(landing_x - target) / self.distance_scale

    # -- rules --------------------------------------------------------------------------
    def update(
        self, physics: Physics, contacts: list[Contact], ball: tuple[float, ...]
    ) -> SingleEvents:
        """Apply the rules to one control step's contacts; ``ball`` is its final state."""
        ev = SingleEvents()
        court = self.court
        for c in contacts:  # usually empty: contacts are rare
            if c.kind == "racket":
                ev.hit = True
                if self.must_bounce_first and self.hits == 0 and self.bounces_before_hit == 0:
                    self.hits += 1
                    ev.outcome = "hit_before_bounce"
                    return ev
                self.hits += 1
            elif c.kind == "floor":
                side = _side(c.x, court)
                ev.bounces.append((side, c.x))
                if side == RIGHT:
                    if self.hits:
                        ev.landing_x = c.x
                        ev.success = self.target.touches(c.x, c.y, court.ball_radius)
                        ev.outcome = "landed"
                    else:
                        ev.outcome = "no_hit"
                    return ev
                if self.hits:
                    ev.outcome = "own_side"
                    return ev
                self.bounces_before_hit += 1
                if self.bounces_before_hit >= 2:
                    ev.outcome = "double_bounce"
                    return ev
            elif c.kind == "net":
                ev.net_contact = True
            elif c.kind == "ceiling":
                ev.ceiling_contact = True
        x, y, vx, vy, _ = ball
        if self.hits and not self.passed_net and self.prev_x < court.net_x <= x:
            self.passed_net = ev.net_pass = True
        self.prev_x = x
        ev.outcome = _flight_end(self, x, y, vx, vy)
        return ev


def _polar(speed: float, angle_deg: float) -> tuple[float, float]:
    a = math.radians(angle_deg)
    return speed * math.cos(a), speed * math.sin(a)


class Serve(SingleTask):
    """Serve: the ball is tossed up just ahead of the racket; hit it onto the target."""

    name = "serve"
    racket_start = (100.0, math.pi / 2)

    def launch(self, rng: np.random.Generator) -> tuple[float, float, float, float]:
        x = self.racket_start[0] + 30.0 + rng.uniform(-5.0, 5.0)
        y = 170.0 + rng.uniform(-10.0, 10.0)
        return x, y, 0.0, rng.uniform(150.0, 250.0)


class Counter(SingleTask):
    """Counter: a virtual opponent serves from the right; let it bounce once, then return it."""

    name = "counter"
    must_bounce_first = True

    def launch(self, rng: np.random.Generator) -> tuple[float, float, float, float]:
        x = rng.uniform(700.0, 760.0)
        y = rng.uniform(150.0, 200.0)
        vx, vy = _polar(rng.uniform(620.0, 720.0), 180.0 - rng.uniform(25.0, 40.0))
        return x, y, vx, vy


class Smash(SingleTask):
    """Smash: the ball is lobbed up from the right; smash it back onto the target."""

    name = "smash"

    def launch(self, rng: np.random.Generator) -> tuple[float, float, float, float]:
        x = rng.uniform(640.0, 700.0)
        y = rng.uniform(100.0, 140.0)
        vx, vy = _polar(rng.uniform(700.0, 800.0), 180.0 - rng.uniform(55.0, 62.0))
        return x, y, vx, vy


@dataclass(slots=True)
class RallyEvents:
    """What happened during one control step of the rally."""

    hits: list[int] = field(default_factory=list)  # rackets that began a contact, in order
    returns: list[int] = field(default_factory=list)  # rackets that made a return
    returned: list[int] = field(default_factory=list)  # whose ball was returned (counter-hit)
    drops: list[int] = field(default_factory=list)  # hitters whose ball dropped near the other
    bounces: list[tuple[int, float]] = field(default_factory=list)
    net_contact: bool = False
    ceiling_contact: bool = False
    net_pass: int = 0  # +1: the ball crossed the net to the right this step, -1: to the left
    outcome: str = ""  # "" while playing; "double_bounce", "out" or "rest"
    loser: int | None = None  # the side that let the ball bounce twice

    @property
    def terminated(self) -> bool:
        return bool(self.outcome)


class RallyTask:
    """The cooperative two-racket rally."""

    name = "rally"
    racket_starts = ((200.0, math.pi / 2), (600.0, -math.pi / 2))
    drop_radius = 120.0  # 1.5 racket lengths (thesis §4.3.1)

    def __init__(self, court: CourtConfig) -> None:
        self.court = court

    def launch(self, rng: np.random.Generator) -> tuple[int, tuple[float, float, float, float]]:
        """Which side serves and the ball's start: a lob from behind the server's racket."""
        side = int(rng.integers(2))
        x = rng.uniform(40.0, 80.0)
        y = rng.uniform(100.0, 140.0)
        vx, vy = _polar(rng.uniform(740.0, 820.0), rng.uniform(55.0, 62.0))
        if side == RIGHT:
            x, vx = self.court.width - x, -vx
        return side, (x, y, vx, vy)

    def reset(self, physics: Physics, rng: np.random.Generator) -> None:
        for i, (x, angle) in enumerate(self.racket_starts):
            physics.place_racket(i, x, angle)
        self.server, start = self.launch(rng)
        physics.place_ball(*start)
        self.last_hitter: int | None = None
        self.bounce_counts = [0, 0]
        self.drop_armed = False  # the last hit's first landing has not happened yet
        self.hits = 0
        self.slow_steps = 0
        self.prev_x = physics.ball.position.x

    def racket_centre_x(self, physics: Physics, index: int) -> float:
        (x0, _), (x1, _) = physics.racket_segment(index)
        return 0.5 * (x0 + x1)

    def update(
        self, physics: Physics, contacts: list[Contact], ball: tuple[float, ...]
    ) -> RallyEvents:
        """Apply the rules to one control step's contacts; ``ball`` is its final state."""
        ev = RallyEvents()
        court = self.court
        for c in contacts:
            if c.kind == "racket":
                ev.hits.append(c.racket)
                if c.racket != self.last_hitter:
                    if self.last_hitter is not None:
                        ev.returned.append(self.last_hitter)
                    ev.returns.append(c.racket)
                    self.hits += 1
                    self.last_hitter = c.racket
                    self.bounce_counts = [0, 0]
                    self.drop_armed = True
            elif c.kind == "floor":
                side = _side(c.x, court)
                ev.bounces.append((side, c.x))
                if self.drop_armed:
                    self.drop_armed = False
                    hitter = self.last_hitter
                    near = abs(c.x - self.racket_centre_x(physics, side)) <= self.drop_radius
                    if hitter is not None and side != hitter and near:
                        ev.drops.append(hitter)
                self.bounce_counts[side] += 1
                if self.bounce_counts[side] >= 2:
                    ev.outcome, ev.loser = "double_bounce", side
                    return ev
            elif c.kind == "net":
                ev.net_contact = True
            elif c.kind == "ceiling":
                ev.ceiling_contact = True
        x, y, vx, vy, _ = ball
        net_x = court.net_x
        if self.prev_x < net_x <= x:
            ev.net_pass = 1
        elif x < net_x <= self.prev_x:
            ev.net_pass = -1
        self.prev_x = x
        ev.outcome = _flight_end(self, x, y, vx, vy)
        return ev


TASKS: dict[str, type[SingleTask]] = {"serve": Serve, "counter": Counter, "smash": Smash}
TASK_NAMES = (*TASKS, "rally")  # every task: the three single-agent ones and the rally


def make_task(name: str, court: CourtConfig, distance_scale: float | None = None) -> SingleTask:
    """The single-agent task called ``name`` (serve, counter, smash); ``distance_scale``
    overrides the reward's distance normalisation (default 400 px, the half-court width)."""
    try:
        cls = TASKS[name.lower()]
    except (KeyError, AttributeError):
        raise ValueError(f"unknown task {name!r}; known: {sorted(TASKS)} (and 'rally')") from None
    return cls(court, distance_scale)
