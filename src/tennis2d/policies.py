"""Reference policies: random, a scripted oracle planner (the *heuristic*), and the keyboard.

The heuristic shows that every task is solvable and gives a reference row in the tables. It is
*privileged*: it reads the simulator's true state and physical parameters (not the
observation) and plans in a private copy of the world:

* a swing is a small parametric controller in the racket's own frame — a PD servo that holds
  the pivot at ``x_ready`` and the angle at ``angle_ready`` until control step ``t_swing``,
  then full-speed rotation in direction ``direction`` with torque fraction ``torque`` while
  pushing with force fraction ``force``;
* the planner searches those parameters with the cross-entropy method (CEM), simulating each
  candidate to the end of the point in a fresh :class:`~tennis2d.physics.Physics` restored from
  the real one, and scores where the ball lands against the aim (the target for single-agent
  tasks; the middle of the other racket's range in the rally);
* in a single-agent episode the plan is made once at reset. The planner's world is a fresh
  world placed exactly like the environment's, so the plan plays out exactly as simulated.
  In the rally each racket plans when the ball has left the other racket, and again when the
  physical parameters change.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from typing import Any

import numpy as np

from tennis2d.physics import Physics, free_flight_until_contact
from tennis2d.swings import (
    SwingPlan,
    free_flight_to_reach,
    own_frame_racket,
    reach_zone,
    swing_bounds,
    within_reach,
)
from tennis2d.tasks import LEFT, RIGHT

PLAN_HORIZON = 90  # control steps a candidate swing is simulated for (6 s)
_NO_TOUCH = 2000.0  # a rally candidate's cost when its swing never touches the ball

__all__ = [
    "CEMPlanner",
    "HeuristicPolicy",
    "KeyboardPolicy",
    "RallyHeuristic",
    "RandomPolicy",
]


class RandomPolicy:
    """Uniform random actions from a seeded generator."""

    def __init__(self, action_space: Any, seed: int | None = None) -> None:
        self.action_space = action_space
        self.rng = np.random.default_rng(seed)

    def __call__(self, observation: Any) -> np.ndarray:
        low, high = self.action_space.low, self.action_space.high
        return self.rng.uniform(low, high).astype(np.float32)

    def reset(self) -> None:
        pass


def _to_world(index: int, torque: float, force: float) -> tuple[float, float]:
    return (-torque, -force) if index == RIGHT else (torque, force)


_Best = tuple[float, SwingPlan | None]  # a search's best (cost, plan) so far


def _score_candidates(
    physics: Physics, snapshot: Any, score: Any, samples: np.ndarray, dirs: np.ndarray,
    best: _Best, stop_at: float,
) -> tuple[list[tuple[float, SwingPlan, np.ndarray, int]], _Best]:  # fmt: skip
    """Each candidate plan scored in a world restored from ``snapshot``, in order, until one
    costs at most ``stop_at``; ``(the scored candidates, the best so far)``."""
    results = []
    for row, d in zip(samples, dirs, strict=True):
        plan = SwingPlan(
            float(row[0]), float(row[1]), round(row[2]), int(d), float(row[3]), float(row[4])
        )
        # A fresh world per candidate: PyMunk's caches would otherwise carry over.
        world = Physics(physics.court, snapshot["params"], n_rackets=len(physics.rackets))
        world.restore(snapshot)
        cost = score(world, plan)
        results.append((cost, plan, row, d))
        if cost < best[0]:
            best = (cost, plan)
        if cost <= stop_at:
            break
    return results, best


class CEMPlanner:
    """CEM over :class:`SwingPlan` parameters, simulated in a private world."""

    def __init__(
        self, n_samples: int, n_elite: int, iterations: int, rng: np.random.Generator
    ) -> None:
        self.n_samples, self.n_elite, self.iterations = n_samples, n_elite, iterations
        self.rng = rng

    def plan(
        self,
        physics: Physics,
        score: Any,
        bounds: dict[str, tuple[float, float]],
        tolerance: float = 0.0,
        give_up_above: float = math.inf,
        start: SwingPlan | None = None,
        start_spread: float = 0.1,
        iterations: int | None = None,
    ) -> tuple[SwingPlan, float]:
        """The best plan found and its cost; ``score(world, plan) -> cost`` simulates one.

        Stops early once a plan costs at most ``tolerance``, or after the first iteration if
        no plan costs under ``give_up_above`` (nothing for the elite to refine). Given a
        ``start`` plan (say, the one that worked last time), it tries that plan first, stops at
        the first candidate within ``tolerance``, and samples its first iteration around it
        (``start_spread`` of each parameter's range) instead of uniformly over the box.
        ``iterations``: this search's (default: the planner's).
        """
        names = ("x_ready", "angle_ready", "t_swing", "torque", "force")
        lo = np.array([bounds[n][0] for n in names])
        hi = np.array([bounds[n][1] for n in names])
        mean, std = (lo + hi) / 2, (hi - lo) / 2
        p_cw = 0.5
        snapshot = physics.snapshot()
        best: tuple[float, SwingPlan | None] = (math.inf, None)
        if start is not None:
            mean = np.clip(
                [start.x_ready, start.angle_ready, start.t_swing, start.torque, start.force],
                lo, hi,
            )  # fmt: skip
            std = start_spread * (hi - lo)
            p_cw = 0.9 if start.direction == 1 else 0.1
        for it in range(self.iterations if iterations is None else iterations):
            if best[0] <= tolerance or (it > 0 and best[0] >= give_up_above):
                break
            if it == 0 and start is None:
                samples = self.rng.uniform(lo, hi, size=(self.n_samples, len(names)))
            else:
                samples = np.clip(
                    self.rng.normal(mean, std, size=(self.n_samples, len(names))), lo, hi
                )
            dirs = np.where(self.rng.random(self.n_samples) < p_cw, 1, -1)
            if it == 0 and start is not None:
                samples[0], dirs[0] = mean, start.direction
            stop_at = tolerance if start is not None else -math.inf
            results, best = _score_candidates(physics, snapshot, score, samples, dirs, best,
                                              stop_at)  # fmt: skip
            results.sort(key=lambda r: r[0])
            elite = results[: self.n_elite]
            rows = np.array([r[2] for r in elite])
            mean = rows.mean(axis=0)
            std = np.maximum(rows.std(axis=0), 0.02 * (hi - lo))
            p_cw = min(max(np.mean([r[3] == 1 for r in elite]), 0.1), 0.9)
        assert best[1] is not None
        return best[1], best[0]


class HeuristicPolicy:
    """The oracle planner for a single-agent task; call it with observations.

    ``env`` is the environment it plays in (any wrapper of :class:`Tennis2DEnv`). The search
    budget (at most ``n_samples`` × ``iterations`` simulated swings per search, stopping once a
    plan lands within ``tolerance`` px of the target centre; up to ``restarts`` more searches of
    ``restart_samples`` candidates per iteration while the best plan lands over
    ``restart_above`` px away) trades time for skill.
    """

    def __init__(
        self,
        env: Any,
        n_samples: int = 64,
        n_elite: int = 8,
        iterations: int = 8,
        tolerance: float = 4.0,
        seed: int = 0,
        restarts: int = 3,
        restart_above: float = 15.0,
        restart_samples: int = 256,
    ) -> None:
        self.env = env.unwrapped
        self.tolerance = tolerance
        self.restarts, self.restart_above = restarts, restart_above
        rng = np.random.default_rng(seed)
        self.planner = CEMPlanner(n_samples, n_elite, iterations, rng)
        # A restart samples wider: the far targets' good swings lie in a small region that 64
        # first samples often miss (Serve: 6 of 6 such misses found with 256).
        self.restart_planner = CEMPlanner(restart_samples, n_elite, iterations, rng)
        self._plan: SwingPlan | None = None
        self._step = 0
        self.expected_cost = math.nan

    def reset(self) -> None:
        self._plan = None

    def _score(self, world: Physics, plan: SwingPlan) -> float:
        task = copy.copy(self.env.task)
        for step in range(PLAN_HORIZON):
            world.set_action(0, *plan.action(step, *world.racket_values(0)))
            contacts = world.step()
            ev = task.update(world, contacts, world.ball_values())
            if ev.terminated:
                if ev.landing_x is not None:
                    return abs(ev.landing_x - task.target_x)
                return (
                    2000.0
                    if task.hits == 0
                    else 1000.0 + abs(world.ball.position.x - task.target_x)
                )
        return 3000.0

    def __call__(self, observation: Any) -> np.ndarray:
        env = self.env
        if env.elapsed_steps == 0 or self._plan is None:
            bounds = swing_bounds(env.court, 30)
            # CEM can settle on a poor basin: search afresh (up to ``restarts`` more times)
            # while the best plan lands over ``restart_above`` px from the target centre (a
            # likely miss: the ball touches the target up to 30 px away), keeping the best.
            self._plan, self.expected_cost = self.planner.plan(
                env.physics, self._score, bounds, self.tolerance
            )
            for _ in range(self.restarts):
                if self.expected_cost <= self.restart_above:
                    break
                plan, cost = self.restart_planner.plan(
                    env.physics, self._score, bounds, self.tolerance
                )
                if cost < self.expected_cost:
                    self._plan, self.expected_cost = plan, cost
            self._step = 0
        action = self._plan.action(self._step, *env.physics.racket_values(0))
        self._step += 1
        return np.array(action, dtype=np.float32)


class _SwingCost:
    """The cost of a swing plan of one racket of a rally, its call: simulated in a world
    without the other racket, to where the ball lands (1000: a fault; 3000: no landing)."""

    def __init__(self, heuristic: Any, index: int) -> None:
        self.heuristic, self.index, self.other = heuristic, index, 1 - index
        self.env, self.aim = heuristic.env, heuristic._aim(index)
        self.court, self.zone = self.env.court, reach_zone(self.env.court, index)

    def landing_cost(self, x: float, apex: float) -> float:
        if (LEFT if x < self.court.net_x else RIGHT) != self.other:
            return 1000.0
        # Cooperative play: land near the aim from a high, soft arc.
        return abs(x - self.aim) + 2.0 * max(0.0, self.heuristic.min_apex - apex)

    def free_flight_cost(
        self, world: Physics, task: Any, ball: Any, apex: float, steps: int
    ) -> float | None:
        """The cost of a hit ball's free flight to its landing, or None where it meets the net,
        the ceiling or the hitter's reach first (the world plays that out)."""
        states, contact = free_flight_until_contact(
            ball[:4], world.params, self.court, steps, (self.zone,)
        )
        if contact is not None and contact.kind != "floor":
            return None
        for state in states:  # the rules' checks of each step's end
            apex = max(apex, state[1])
            if task.update(world, [], (*state, 0.0)).terminated:
                return 1000.0
        return 3000.0 if contact is None else self.landing_cost(contact.x, apex)

    def __call__(self, world: Physics, plan: SwingPlan) -> float:
        index, court = self.index, self.court
        predict = self.heuristic.predict_flight
        # The other racket is taken out of the planner's world: a plan is judged by where
        # the ball lands, not by a lucky touch of a racket that is not being planned for.
        world.detach_racket(self.other)
        task = copy.copy(self.env.task)
        task.bounce_counts = list(task.bounce_counts)
        hit, apex = False, 0.0
        for step in range(PLAN_HORIZON):
            world.set_action(
                index, *_to_world(index, *plan.action(step, *own_frame_racket(world, index)))
            )
            contacts = world.step()
            for c in contacts:
                if c.kind == "racket" and c.racket == index:
                    hit = True
                elif c.kind == "floor" and hit:
                    return self.landing_cost(c.x, apex)
            ball = world.ball_values()
            if hit:
                apex = max(apex, ball[1])
            ev = task.update(world, contacts, ball)
            if ev.terminated:
                return 1000.0 if hit else _NO_TOUCH
            if (
                hit
                and predict
                and not world.ball_in_contact
                and not within_reach(court, index, ball[0], ball[1])
            ):
                # Out of the hitter's reach (and the other racket is out of this world): the
                # rest is free flight, integrated in Python to the same floats at a fraction of
                # a world step's cost, unless it meets the net, the ceiling or the hitter's
                # reach again, which the world then plays out.
                predict = False
                cost = self.free_flight_cost(world, task, ball, apex, PLAN_HORIZON - step - 1)
                if cost is not None:
                    return cost
        return 3000.0  # still in flight at the horizon: never touched, or a hit held on


class RallyHeuristic:
    """Oracle planners for both rackets of the rally; call it with the observations dict.

    Each racket plans a swing when the ball has left the other racket (or at the serve),
    aiming 60 px in front of the middle of the other racket's range on a high arc, and searches
    again at the next step while no returning swing is found; once the ball is on the other
    side it goes back to a ready pose.

    A search stops at the first plan whose cost (px from the aim, plus twice every px the
    arc's apex stays under 250 px) is at most ``tolerance``: the other racket reaches
    landings well beyond its range, so a return that is good enough is as good as a perfect
    one, and stopping early saves the rest of the search. At 200 (the default) four full
    rallies all lasted to the time limit with half the simulated swings per return of 60, and
    90 of 100 did (99 at 60); 300 needed more swings again (harder returns come back). Four
    savings, each on by default (``benchmarks/rally_heuristic.py`` measures them against the
    search without them):

    * ``wait_for_reach``: no search while the ball is within the other racket's reach (a
      racket length, plus the racket's half-thickness and the ball's radius, of the line its
      pivot slides on): that racket's plan runs on and may touch the ball again, which is no
      new return, so a plan made before was kept for a flight that no longer happened. Once
      the ball is out of both reaches, its free flight (one simulation with both rackets
      taken out of the world) is its flight until it enters one, and the first search waits
      until the ball is at most ``reach_lead`` steps from this racket's reach (searches of a
      ball still far away find no swing that touches it).
    * ``give_up`` ends a search after its first iteration when no candidate touched the ball
      (refining candidates that all miss finds nothing), and after ``n`` such searches in a
      row waits ``min(n, 3) - 1`` steps before the next.
    * ``warm_start`` begins a search from the racket's last returning plan, its ready x and
      swing time shifted by how much further along and how much later this ball arrives
      (``CEMPlanner.plan``'s ``start``; the arrival is ``wait_for_reach``'s prediction, so
      it needs that); if nothing near it returns the ball, a search of the whole box follows.
      A rally's returns resemble each other, so most such searches stop within a few dozen
      candidates.
    * ``predict_flight``: once a candidate's ball has left the hitter's reach, its flight to
      the floor is integrated in Python (:func:`tennis2d.physics.free_flight_until_contact`,
      the simulator's own floats) instead of stepping the world; this changes no plan.
    """

    def __init__(
        self,
        env: Any,
        n_samples: int = 48,
        n_elite: int = 8,
        iterations: int = 4,
        tolerance: float = 200.0,
        seed: int = 0,
        give_up: bool = True,
        wait_for_reach: bool = True,
        reach_lead: int = 30,
        warm_start: bool = True,
        predict_flight: bool = True,
    ) -> None:
        self.env = env.unwrapped if hasattr(env, "unwrapped") else env
        self.predict_flight = predict_flight
        self.tolerance = tolerance
        self.min_apex = 250.0  # px: returns below this apex are penalised
        self.give_up = give_up
        self.wait_for_reach = wait_for_reach
        self.warm_start = warm_start
        # A swing may start up to 25 steps into its plan and needs a few more to sweep round.
        self.reach_lead = reach_lead
        rng = np.random.default_rng(seed)
        self.planners = [CEMPlanner(n_samples, n_elite, iterations, rng) for _ in (LEFT, RIGHT)]
        self.reset()

    def reset(self) -> None:
        self._plans: list[SwingPlan | None] = [None, None]
        self._plan_keys: list[Any] = [None, None]
        self._steps = [0, 0]
        self._misses = [0, 0]  # searches in a row that found no swing touching the ball
        self._next_search = [0, 0]  # the env step before which no search is made
        self._reach_keys: list[Any] = [None, None]  # the ball flight last predicted for
        # The last plan that returned, and the ball's arrival it answered (see _warm_start).
        self._last_returns: list[tuple[SwingPlan, tuple[int, float]] | None] = [None, None]
        self._arrivals: list[tuple[int, float] | None] = [None, None]  # (env step, x) predicted

    def _act(self, index: int, own_action: tuple[float, float]) -> np.ndarray:
        """An action of racket ``index`` in its own frame, as the env reads it: the world's,
        or, for the right racket of a mirrored rally, its own (the env reflects it)."""
        mirrored = index == RIGHT and getattr(self.env, "mirror", False)
        action = own_action if mirrored else _to_world(index, *own_action)
        return np.array(action, dtype=np.float32)

    def _play(self, index: int, plan: SwingPlan) -> np.ndarray:
        """The plan's next action for racket ``index``."""
        own = own_frame_racket(self.env.physics, index)
        action = self._act(index, plan.action(self._steps[index], *own))
        self._steps[index] += 1
        return action

    def _aim(self, index: int) -> float:
        lo, hi = self.env.court.right_range if index == LEFT else self.env.court.left_range
        return 0.5 * (lo + hi) + (-60.0 if index == LEFT else 60.0)

    def _score_for(self, index: int) -> Any:
        """The cost of a swing plan for racket ``index`` (the lower, the better)."""
        return _SwingCost(self, index)

    def search_swing(
        self,
        index: int,
        latest_swing: int = 25,
        start: SwingPlan | None = None,
        near: tuple[float, ...] = (),
    ) -> tuple[SwingPlan, float]:
        """Search a swing for racket ``index`` from the world's state now: the best plan found
        (its steps counted from now, the swing starting by step ``latest_swing``) and its
        cost (under 1000: the ball lands on the other side; see the class doc). A ``start``
        plan is tried and sampled around first; if nothing near it returns the ball, a search
        of the whole box follows. ``near``: spreads (fractions of each parameter's range, in
        increasing order) of one-iteration searches around ``start``, tried in turn until one
        finds a plan within tolerance — the good plan nearest the start, roughly — before the
        whole box."""
        search = functools.partial(
            self.planners[index].plan, self.env.physics, self._score_for(index),
            swing_bounds(self.env.court, latest_swing), self.tolerance,
            give_up_above=_NO_TOUCH if self.give_up else math.inf,
        )  # fmt: skip
        if start is not None and near:
            for spread in near:
                plan, cost = search(start=start, start_spread=spread, iterations=1)
                if cost <= self.tolerance:
                    return plan, cost
            return search()
        plan, cost = search(start=start)
        if start is not None and cost >= 1000.0:
            plan, cost = search()  # not like the start: search the whole box
        return plan, cost

    def _in_reach(self, index: int, x: float, y: float) -> bool:
        return within_reach(self.env.court, index, x, y)

    def _flight_to_reach(self, index: int) -> tuple[int, bool, float]:
        """Control steps until the ball, flying free of both rackets, first comes within reach
        of a racket, whether that racket is ``index``, and the ball's x then ((0, False, nan)
        if it comes within reach of neither before the horizon: no prediction). Out of both
        reaches no racket can touch it, so the free flight is the ball's flight until then."""
        reached = free_flight_to_reach(self.env.physics, (index, 1 - index), PLAN_HORIZON)
        if reached is None:
            return 0, False, math.nan
        step, racket, x = reached
        return step, racket == index, x

    def _warm_start(self, index: int) -> SwingPlan | None:
        """The last returning plan, moved to meet this ball: its swing shifted by the change in
        the ball's predicted arrival (steps ahead, and x in the racket's own frame)."""
        last, arrival = self._last_returns[index], self._arrivals[index]
        if last is None or arrival is None:
            return None
        plan, (steps_then, x_then) = last
        steps_now = arrival[0] - self.env.elapsed_steps
        dx = arrival[1] - x_then
        return dataclasses.replace(
            plan,
            x_ready=plan.x_ready + (-dx if index == RIGHT else dx),
            t_swing=max(0, plan.t_swing + steps_now - steps_then),
        )

    def _ready(self, index: int) -> np.ndarray:
        lo, hi = self.env.court.left_range
        ready = SwingPlan(0.5 * (lo + hi) - 40.0, math.pi / 2, 10**9, 1, 0.0, 0.0)
        return self._act(index, ready.action(0, *own_frame_racket(self.env.physics, index)))

    def __call__(self, observations: dict[str, Any]) -> dict[str, np.ndarray]:
        env = self.env
        task, physics = env.task, env.physics
        actions = {}
        for index, agent in enumerate(env.possible_agents):
            if agent not in observations:
                continue
            serving = task.last_hitter is None and task.server == index
            ball_side = LEFT if physics.ball.position.x < env.court.net_x else RIGHT
            if serving or (task.last_hitter == index and ball_side != index):
                # Nothing to play: back to the ready pose.
                self._plans[index] = None
                actions[agent] = self._ready(index)
                continue
            if task.last_hitter == index and self._plans[index] is not None:
                # Just hit: the plan (which may touch the ball again) runs on as simulated.
                actions[agent] = self._play(index, self._plans[index])
                continue
            # The world itself (not its id, which a new world may reuse) marks the rally.
            key = (physics, task.hits, physics.params)
            near_other = False
            if self.wait_for_reach:
                if self._in_reach(1 - index, *physics.ball_values()[:2]):
                    # The other racket may touch the ball again: no flight to predict yet.
                    near_other, self._reach_keys[index] = True, None
                elif self._reach_keys[index] != key:
                    # A new free flight (or new physics): no search until it is nearly in reach.
                    self._reach_keys[index] = key
                    steps, ours, x = self._flight_to_reach(index)
                    self._arrivals[index] = (env.elapsed_steps + steps, x) if ours else None
                    # Coming to the other racket first: nothing to search before it gets there.
                    wait = steps - self.reach_lead if ours else steps
                    self._next_search[index] = max(
                        self._next_search[index], env.elapsed_steps + wait
                    )
            if (
                self._plan_keys[index] != key
                and not near_other
                and not physics.ball_in_contact
                and env.elapsed_steps >= self._next_search[index]
            ):
                start = self._warm_start(index) if self.warm_start else None
                self._plans[index], cost = self.search_swing(index, start=start)
                arrival = self._arrivals[index]
                if cost < 1000.0 and arrival is not None:
                    steps_ahead = arrival[0] - env.elapsed_steps
                    self._last_returns[index] = (self._plans[index], (steps_ahead, arrival[1]))
                # No good return found: search again next step from the ball's new state.
                self._plan_keys[index] = key if cost < 1000.0 else None
                untouched = self.give_up and cost >= _NO_TOUCH
                self._misses[index] = self._misses[index] + 1 if untouched else 0
                self._next_search[index] = env.elapsed_steps + min(self._misses[index], 3)
                self._steps[index] = 0
            plan = self._plans[index]
            if plan is None:
                actions[agent] = self._ready(index)
            else:
                actions[agent] = self._play(index, plan)
        return actions


class KeyboardPolicy:
    """A person at the keyboard: ←/→ push the racket, ↑/↓ turn it (↑ clockwise).

    Reads PyGame's key state, so the environment must render with ``render_mode="human"``.
    """

    def __call__(self, observation: Any) -> np.ndarray:
        import pygame

        keys = pygame.key.get_pressed()
        force = float(keys[pygame.K_RIGHT]) - float(keys[pygame.K_LEFT])
        torque = float(keys[pygame.K_UP]) - float(keys[pygame.K_DOWN])
        return np.array([torque, force], dtype=np.float32)

    def reset(self) -> None:
        pass
