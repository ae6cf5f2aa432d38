"""Goal relabeling (hindsight experience replay, Andrychowicz et al., 2017) for goal-given tasks.

Some tasks put their goal in the observation and pay a known function of (the goal the episode
achieved, the goal it was given), once, on its last step. Then an episode that achieved ``g'``
while aiming at ``g`` is also a perfect episode for the goal ``g'``, and, with the reward
recomputed, an episode for any other goal. The relabeler turns each finished episode into such
extra transitions; the training loop stores them beside the real ones.

It knows nothing of the task: a :class:`GoalSpec` tells it which observation entries hold the
goal (every stacked frame's copy), how to read the achieved goal from the episode's last
``info``, how to reward an achieved goal against a desired one, and how to draw a goal from the
task's goal distribution. Strategies:

* ``final``: one copy, the goal replaced by the achieved one;
* ``future:K``: that copy and K more, with goals drawn from the task's goal distribution. (With
  one achieved goal per episode, HER's "future" strategy has nothing else to pick from.)

Only episodes that achieved a goal are relabeled; every step but the last keeps reward 0, so the
strategy suits sparse tasks whose whole return is paid at the end (ours: the landing).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["GoalRelabeler", "GoalSpec", "parse_strategy"]

Transition = tuple[np.ndarray, np.ndarray, float, np.ndarray, bool]


@dataclass(frozen=True)
class GoalSpec:
    """What the relabeler is told of a task (all goals in observation units)."""

    indices: tuple[int, ...]  # observation entries holding the goal (one per stacked frame)
    achieved: Callable[[dict[str, Any]], float | None]  # last info -> achieved goal, or None
    reward: Callable[[float, float], float]  # (achieved, desired) -> the last step's reward
    sample: Callable[[np.random.Generator], float]  # a goal from the task's distribution


def parse_strategy(strategy: str) -> int:
    """The number of drawn goals of ``final`` (0) or ``future:K`` (K ≥ 1); ValueError else."""
    if strategy == "final":
        return 0
    name, _, k = str(strategy).partition(":")
    if name == "future" and k.isdigit() and int(k) >= 1:
        return int(k)
    raise ValueError(f"unknown relabel strategy {strategy!r}; use 'final' or 'future:K' (K >= 1)")


class GoalRelabeler:
    """Extra transitions for each finished episode; seeded, checkpointable (``state_dict``)."""

    def __init__(self, spec: GoalSpec, strategy: str, seed: int = 0) -> None:
        if not spec.indices:
            raise ValueError("GoalSpec.indices is empty: which observation entries hold the goal?")
        self.spec = spec
        self.strategy = strategy
        self.drawn = parse_strategy(strategy)
        self.rng = np.random.default_rng(seed)
        self._index = np.asarray(spec.indices, dtype=np.int64)

    def relabel(self, episode: list[Transition], last_info: dict[str, Any]) -> list[Transition]:
        """The extra transitions of ``episode`` (its transitions in order, the last one the
        episode's end), or none when it achieved no goal. The copy relabeled with the achieved
        goal comes first (``len(episode)`` transitions), then one per drawn goal."""
        achieved = self.spec.achieved(last_info)
        if achieved is None or not episode or not episode[-1][4]:
            return []
        goals = [float(achieved)] + [float(self.spec.sample(self.rng)) for _ in range(self.drawn)]
        out: list[Transition] = []
        last = len(episode) - 1
        for goal in goals:
            final_reward = float(self.spec.reward(float(achieved), goal))
            for t, (obs, action, _, next_obs, done) in enumerate(episode):
                o, n = obs.copy(), next_obs.copy()
                o[self._index] = goal
                n[self._index] = goal
                out.append((o, action, final_reward if t == last else 0.0, n, done))
        return out

    def state_dict(self) -> dict[str, Any]:
        return {"strategy": self.strategy, "rng": json.dumps(self.rng.bit_generator.state)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state.get("strategy") != self.strategy:
            raise ValueError(
                f"relabeler state is for {state.get('strategy')!r}, not {self.strategy!r}"
            )
        self.rng.bit_generator.state = json.loads(state["rng"])
