"""Reward functions (thesis §4.2.1 and §4.3.1), chosen by name.

Single agent: the reward is given once, when the ball lands right of the net after the agent's
hit, as a function of the normalised distance ``d = |x_target - x_drop| / 400`` (the half-court
width, so ``d`` lies in [0, 0.9] and every reward below is non-negative); every other step
gives 0.

=========== ============================ =====================
name        formula                      thesis
=========== ============================ =====================
linear      ``1 - d``                    eq. 4.5
polynomial  ``(1 - d) ** 0.75``          eq. 4.6
rbf         ``K * exp(-d**2)``, K = 1    eq. 4.7
=========== ============================ =====================

Rally: **drop** gives +1 to the hitter when its ball first lands within 120 px (1.5 racket
lengths) of the other racket's centre; **counter_hit** gives +1 to the hitter once the other
agent returns its ball.
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = [
    "RALLY_REWARDS",
    "SINGLE_REWARDS",
    "counter_hit",
    "drop",
    "linear",
    "polynomial",
    "rally_reward",
    "rbf",
    "single_reward",
]


def linear(d: float) -> float:
    """Thesis eq. 4.5."""
    return 1.0 - d


def polynomial(d: float, exponent: float = 0.75) -> float:
    """Thesis eq. 4.6 (exponent 3/4, after the thesis's reference [61])."""
    return max(1.0 - d, 0.0) ** exponent


def rbf(d: float, k: float = 1.0) -> float:
    """Thesis eq. 4.7."""
    return k * math.exp(-d * d)


SINGLE_REWARDS: dict[str, Callable[[float], float]] = {
    "linear": linear,
    "polynomial": polynomial,
    "rbf": rbf,
}


def single_reward(name: str | Callable[[float], float]) -> Callable[[float], float]:
    """The single-agent reward ``name`` (or a callable of ``d``, returned as is)."""
    if callable(name):
        return name
    try:
        return SINGLE_REWARDS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown reward {name!r}; known: {sorted(SINGLE_REWARDS)}") from None


def drop(agent: int, returns: list[int], returned: list[int], drops: list[int]) -> float:
    """+1 for each of ``agent``'s balls that dropped near the other racket this step."""
    return float(drops.count(agent))


def counter_hit(agent: int, returns: list[int], returned: list[int], drops: list[int]) -> float:
    """+1 for each of ``agent``'s balls that the other racket returned this step."""
    return float(returned.count(agent))


RallyReward = Callable[[int, list[int], list[int], list[int]], float]
RALLY_REWARDS: dict[str, RallyReward] = {"drop": drop, "counter_hit": counter_hit}


def rally_reward(name: str | RallyReward) -> RallyReward:
    """The rally reward ``name`` (``counter-hit`` is accepted for ``counter_hit``)."""
    if callable(name):
        return name
    key = name.replace("-", "_") if isinstance(name, str) else name
    try:
        return RALLY_REWARDS[key]
    except (KeyError, TypeError):
        raise ValueError(f"unknown rally reward {name!r}; known: {sorted(RALLY_REWARDS)}") from None
