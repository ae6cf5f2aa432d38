"""The rules, starts, target, rewards and parameter sets the thesis's numbers were made with.

Our own implementation of what the thesis author's code (github:maytusp/tennis2d_RL, commit
cce0741) does for the ``thesis`` preset; its world is :mod:`tennis2d.thesis_world`. Lines cited
are the author's ``tennis2d.py`` unless another file is named; docs/thesis-preset.md has the
whole table beside ``-v1``'s.

**Starts** (l. 57-59, 164-173, 195-218): the ball at a position uniform in a box, given an
impulse of a magnitude uniform in a range (×1e4 kg·px/s) at an angle uniform in a range; its
velocity is impulse / mass, so a heavier ball starts slower. Smash's start depends on the wind
(l. 164-173). The racket's pivot starts at x = 115, 120 or 125 (l. 50, 827).

**The target** (l. 258-272): a 40 × 10 box centred at y = 60, its x uniform in 600 ± 20.

**The tally** (l. 576-612): read at every substep before it steps. A racket contact counts a
hit, except in Counter before the ball's first bounce on the left, which ends the episode
uncounted. A floor contact counts a bounce on the side of the ball's x (≤ 400: left). The
episode ends at a second left bounce, a first right one, the first target contact, or the ball
leaving the screen (x outside [0, 800], y outside [0, 600]); after the 150th decision
(main_rl.py l. 88; l. 666). A contact lasting several substeps counts at each. The remaining
substeps of the decision in which the episode ended still run (the author's loop does not
stop), and their contacts still count.

**The reward** (l. 669-677): at the episode's end, if the ball is right of the net, of the
distance d between the ball and the target's centre (2-D, over the screen's diagonal, 1,000 px)
as it was before the last substep stepped: RBF ``exp(−½ (d / 0.06)²)``, linear ``1 − d``,
polynomial ``1 − 2.2 d^(3/4)``; else 0.

**Metrics** (l. 680-693; main_rl.py l. 572-575): a hit if the tally counted one; a net pass if
the ball touched the floor right of the net or the target; a success if it touched the target.

**Parameter sets** (ball mass, wind), as the author's code lists them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import product
from typing import Any

from tennis2d.thesis_world import NET_X, SCREEN, SCREEN_DIAGONAL, Substep, ThesisParams

__all__ = [
    "ANGLE_LIMITS",
    "MAX_DECISIONS",
    "PARAMETER_SETS",
    "RACKET_STARTS",
    "THESIS_REWARDS",
    "THESIS_TASKS",
    "Start",
    "Tally",
    "draw_start",
    "start_of",
    "target_reward",
]

THESIS_TASKS = ("serve", "counter", "smash")
MAX_DECISIONS = 150  # 600 // num_skip (main_rl.py l. 88)
RACKET_STARTS = (115.0, 120.0, 125.0)  # px (l. 50)
TARGET_CENTRE_X, TARGET_HALF_RANGE, TARGET_Y = 600.0, 20.0, 60.0  # px (l. 258-260)
IMPULSE_UNIT = 1e4  # kg·px/s (l. 53, ``force_const``)
# The racket's angle limits, degrees counter-clockwise from pointing right (l. 157-159).
ANGLE_LIMITS = {"serve": (30.0, 185.0), "counter": (60.0, 370.0), "smash": (30.0, 185.0)}


@dataclass(frozen=True)
class Start:
    """A start distribution: the ball's position box (px), its impulse's angle range (degrees)
    and magnitude range (× IMPULSE_UNIT), each uniform."""

    x: tuple[float, float]
    y: tuple[float, float]
    angle: tuple[float, float]
    impulse: tuple[float, float]


_STARTS = {
    "serve": Start((135.0, 140.0), (200.0, 200.0), (90.0, 91.0), (1.0, 1.2)),  # l. 57
    "counter": Start((600.0, 650.0), (260.0, 260.0), (190.0, 195.0), (3.0, 4.0)),  # l. 58
    "smash": Start((600.0, 650.0), (100.0, 100.0), (130.0, 140.0), (5.0, 6.0)),  # l. 59
}


def start_of(task: str, wind: float) -> Start:
    """The task's start; Smash's follows the wind (l. 164-173): against the net (wind < 0) a
    steeper, softer lob; a wind of 20-30 a harder one."""
    start = _STARTS[task]
    if task == "smash" and wind < 0:
        return Start(start.x, start.y, (120.0, 130.0), (3.0, 4.0))
    if task == "smash" and 20 <= wind <= 30:
        return Start(start.x, start.y, start.angle, (7.0, 8.0))
    return start


TARGET_RANGE = (TARGET_CENTRE_X - TARGET_HALF_RANGE, TARGET_CENTRE_X + TARGET_HALF_RANGE)


def draw_start(
    task: str, params: ThesisParams, rng: Any, target_range: tuple[float, float] = TARGET_RANGE
) -> dict[str, Any]:
    """One episode's start from ``rng`` (a NumPy Generator): the racket's x, the ball's
    position and impulse, the target's centre (its x uniform in ``target_range``)."""
    start = start_of(task, params.wind)
    racket_x = float(RACKET_STARTS[int(rng.integers(len(RACKET_STARTS)))])
    ball = (float(rng.uniform(*start.x)), float(rng.uniform(*start.y)))
    magnitude = float(rng.uniform(*start.impulse)) * IMPULSE_UNIT
    angle = math.radians(float(rng.uniform(*start.angle)))
    impulse = (magnitude * math.cos(angle), magnitude * math.sin(angle))
    low, high = target_range
    centre, half = (low + high) / 2, (high - low) / 2  # (600, 20): the author's, exactly
    target_x = centre + half * (2.0 * float(rng.random()) - 1.0)
    return {"racket_x": racket_x, "ball": ball, "impulse": impulse,
            "target": (target_x, TARGET_Y)}  # fmt: skip


def _rbf(d: float) -> float:
    return math.exp(-0.5 * (d / 0.06) ** 2)


THESIS_REWARDS = {
    "rbf": _rbf,  # l. 675
    "linear": lambda d: 1.0 - d,  # l. 673
    "polynomial": lambda d: 1.0 - 2.2 * d**0.75,  # l. 677 (``poly``)
}


def target_reward(name: str, distance_px: float) -> float:
    """The reward ``name`` of a ball ``distance_px`` from the target's centre."""
    return THESIS_REWARDS[name](distance_px / SCREEN_DIAGONAL)


# ``-v1``'s rewards (tennis2d.rewards, eqs. 4.5-4.7 as printed), of d = |landing x − target x| /
# 400 px: for the ablation that puts them in the author's system.
V1_REWARDS = {
    "rbf": lambda d: math.exp(-d * d),
    "linear": lambda d: max(1.0 - d, 0.0),
    "polynomial": lambda d: max(1.0 - d, 0.0) ** 0.75,
}
V1_DISTANCE_SCALE = 400.0  # px


@dataclass
class Tally:
    """The author's per-episode counts, updated substep by substep (see the module docstring)."""

    task: str
    hits: int = 0
    left: int = 0
    right: int = 0
    target: int = 0
    ended: bool = False
    outcome: str | None = None  # the first rule that ended the episode
    landing_x: float | None = None  # where the ball first met the floor right of the net
    last: Substep | None = field(default=None, repr=False)

    def _end(self, why: str) -> None:
        if not self.ended:
            self.ended, self.outcome = True, why

    def update(self, seen: Substep) -> None:
        self.last = seen
        if seen.racket:
            if self.task == "counter" and self.left == 0:
                self._end("hit_before_bounce")
            else:
                self.hits += 1
        if seen.floor:
            if seen.ball_x <= NET_X:
                self.left += 1
            else:
                self.right += 1
                if self.landing_x is None:
                    self.landing_x = seen.ball_x
        if self.left >= 2:
            self._end("second_bounce")
        if self.right >= 1:
            self._end("landed")
        if seen.target and self.target == 0:
            self.target = 1
            if self.landing_x is None:
                self.landing_x = seen.ball_x
            self._end("target")
        if not (0.0 <= seen.ball_x <= SCREEN[0] and 0.0 <= seen.ball_y <= SCREEN[1]):
            self._end("out")

    def end_by_time(self) -> None:
        self._end("time_limit")

    @property
    def net_pass(self) -> bool:
        return self.right >= 1 or self.target >= 1

    @property
    def success(self) -> bool:
        return self.target >= 1


def _grid(masses: tuple[float, ...], winds: tuple[float, ...]) -> tuple[ThesisParams, ...]:
    return tuple(ThesisParams(ball_mass=m, wind=w) for m, w in product(masses, winds))


# The author's lists. ``counter-ood``'s winds are written "-15-10" in main_rl.py (a missing
# comma): Python reads -25, so that list holds -25 twice and neither -15 nor -10; the set
# follows what ran.
PARAMETER_SETS: dict[str, tuple[ThesisParams, ...]] = {
    "nominal": (ThesisParams(),),
    # the dynamics models' data (collect_data.py l. 57-61; main_dynamics_model.py l. 65-76)
    "dm-training": _grid((9.0, 9.5, 10.0, 10.5, 11.0), (-7.5, -5.0, 0.0, 5.0, 7.5)),
    "dm-interpolation": _grid((9.75, 10.25), (-2.5, 2.5)),
    "dm-extrapolation": _grid((8.5, 11.5), (-10.0, 10.0)),
    # out of distribution / nonstationary training (main_rl.py l. 183-188, 196-203)
    "counter-ood": _grid(
        (12.0, 14.0, 16.0), (-25.0, -20.0, -25.0, -5.0, 5.0, 10.0, 15.0, 20.0, 25.0)
    ),
    "smash-ood": _grid((11.0, 12.0), (-30.0, -20.0, -10.0, 10.0, 15.0, 20.0, 25.0)),
    # the rally's (main_multi_agent.py l. 132-147)
    "rally-winds": _grid((10.0,), (-2.5, -1.5, 0.0, 1.5, 2.5)),
}


# -- the rally (tennis2d_multi.py, main_multi_agent.py) --------------------------------------------
RALLY_MAX_DECISIONS = 6000 // 4  # training (main_multi_agent.py l. 76)
RALLY_EVAL_DECISIONS = 600_000 // 4  # evaluation (main_multi_agent.py l. 150)
# Who is served is a coin toss, the ball coming from the other side of the net
# (tennis2d_multi.py l. 47-49, 308-310).
RALLY_STARTS = (
    Start((550.0, 700.0), (160.0, 160.0), (120.0, 140.0), (1.5, 2.2)),  # to player 1 (left)
    Start((100.0, 250.0), (160.0, 160.0), (30.0, 50.0), (1.5, 2.2)),  # to player 2 (right)
)
# px either side of the net where a ball crossing gives the turn (tennis2d_multi.py l. 573)
RALLY_NET_BAND = 10.0


def draw_rally_start(rng: Any) -> dict[str, Any]:
    """A rally's start: who is served (0 or 1), the ball's position and impulse."""
    served = int(rng.integers(2))
    start = RALLY_STARTS[served]
    ball = (float(rng.uniform(*start.x)), float(rng.uniform(*start.y)))
    magnitude = float(rng.uniform(*start.impulse)) * IMPULSE_UNIT
    angle = math.radians(float(rng.uniform(*start.angle)))
    return {"served": served, "ball": ball,
            "impulse": (magnitude * math.cos(angle), magnitude * math.sin(angle))}  # fmt: skip


@dataclass
class RallyTally:
    """The author's rally rules, read as its code reads them (tennis2d_multi.py l. 386-634).

    A racket acts only on its turn (``turns``); the served player's turn comes first. At each
    substep each racket whose turn it is sets its action and is checked for the ball; a touch
    passes the turn to the other player (if player 1's turn was on, whichever racket touched;
    the code's order), counts a hit for the player whose turn it was and clears both bounce
    counts. After each substep's step, a floor touch counts a bounce on the side of the ball's
    x; the third on one side ends the rally; the first on a side whose player has the turn
    marks the other player for a reward. After the decision, a ball within 10 px of the net
    gives the turn to the player it flies towards (clearing the other's hit count), and a
    marked player whose opponent has hit since is paid 1 (the counter-hit reward: the return
    of one's ball). The rally ends too with the ball off the screen, or at the time limit."""

    turns: list[bool] = field(default_factory=lambda: [False, False])
    hits: list[int] = field(default_factory=lambda: [0, 0])
    bounces: list[int] = field(default_factory=lambda: [0, 0])  # left, right
    owed: list[bool] = field(default_factory=lambda: [False, False])  # reward_after_bounce
    paid: list[int] = field(default_factory=lambda: [0, 0])  # cum_rewards
    ended: bool = False
    outcome: str | None = None

    def _end(self, why: str) -> None:
        if not self.ended:
            self.ended, self.outcome = True, why

    def touched(self, racket: int) -> None:
        """Racket ``racket`` (whose turn it is) touched the ball this substep."""
        if not self.turns[racket]:
            return
        turn = 0 if self.turns[0] else 1
        self.turns[turn], self.turns[1 - turn] = False, True
        self.hits[turn] += 1
        self.bounces = [0, 0]

    def floor(self, x: float) -> None:
        """The ball touched the floor at ``x`` after this substep's step."""
        side = 0 if x <= NET_X else 1
        self.bounces[side] += 1
        if self.bounces[side] == 3:
            self._end("third_bounce")
        if self.bounces[side] == 1 and self.turns[side]:
            self.owed[1 - side] = True

    def off_screen(self, x: float, y: float) -> None:
        if not (0.0 <= x <= SCREEN[0] and 0.0 <= y <= SCREEN[1]):
            self._end("out")

    def end_by_time(self) -> None:
        self._end("time_limit")

    def after_decision(self, x: float, vx: float) -> list[int]:
        """The turn at the net, then the rewards of this decision."""
        if NET_X - RALLY_NET_BAND <= x <= NET_X + RALLY_NET_BAND:
            towards = 1 if vx > 0 else 0
            self.turns[towards] = True
            self.hits[1 - towards] = 0
        rewards = [0, 0]
        for player in (1, 0):  # player 2's reward is read first (l. 597-616)
            other = 1 - player
            if self.owed[player] and self.hits[other] >= 1:
                self.owed[player] = False
                rewards[player] += 1
                self.paid[player] += 1
                self.hits[other] = 0
                break
        return rewards
