"""n-step returns: transitions whose reward sums the next n rewards and whose target bootstraps
from the state n steps on (Sutton, 1988; as in Rainbow, Hessel et al., 2018).

A one-step critic target ``r + γ Q(s')`` carries a reward back one step per update. Where the
whole return is paid once, at the episode's end (our single-agent tasks: the landing, 20–40
control steps after the first action, at γ = 1), the first actions learn from it only after
as many rounds of updates. An n-step transition ``(s_t, a_t, Σ_{i<k} γ^i r_{t+i}, s_{t+k},
done_{t+k-1}, k)``, k = n or fewer at the episode's end, carries it n steps per update. The
price is bias: the rewards after ``a_t`` are those of the exploring policy that collected them,
not of the current one; with SAC, the entropy bonus of the k − 1 skipped steps is not counted.

:func:`n_step_transitions` turns one episode's transitions, in order, into its n-step ones;
:class:`NStepQueue` does the same online, one transition at a time, so that a transition is
stored as soon as its n successors are known. Both know nothing of the task.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["NStepQueue", "check_n_step", "n_step_transitions"]

# (obs, action, reward, next_obs, terminated) in; the same plus the horizon k out.
Transition = tuple[np.ndarray, np.ndarray, float, np.ndarray, bool]
NStepTransition = tuple[np.ndarray, np.ndarray, float, np.ndarray, bool, int]


def check_n_step(n: int, gamma: float = 1.0) -> None:
    """ValueError unless ``n`` is an integer ≥ 1 and ``gamma`` in [0, 1]."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n_step must be an integer >= 1, got {n!r}")
    if not 0.0 <= gamma <= 1.0:
        raise ValueError(f"gamma must be in [0, 1], got {gamma}")


def _aggregate(window: list[Transition], gamma: float) -> NStepTransition:
    """The n-step transition of ``window[0]`` over the whole window (its successors in order)."""
    reward = 0.0
    for i, transition in enumerate(window):
        reward += gamma**i * float(transition[2])
    obs, action = window[0][0], window[0][1]
    _, _, _, next_obs, terminated = window[-1]
    return obs, action, reward, next_obs, bool(terminated), len(window)


def n_step_transitions(episode: list[Transition], n: int, gamma: float) -> list[NStepTransition]:
    """Each of ``episode``'s transitions as an n-step one, in the same order. A transition
    stops summing at a terminal one: the window never runs past an episode's end."""
    check_n_step(n, gamma)
    out: list[NStepTransition] = []
    for t in range(len(episode)):
        window: list[Transition] = []
        for transition in episode[t : t + n]:
            window.append(transition)
            if transition[4]:
                break
        out.append(_aggregate(window, gamma))
    return out


class NStepQueue:
    """The last transitions of one stream (one player's episode), each released as its n-step
    transition once its n successors have been seen, or at the episode's end (:meth:`flush`,
    or a terminal transition). Released in the order they were pushed, equal to
    :func:`n_step_transitions` of the whole episode."""

    def __init__(self, n: int, gamma: float) -> None:
        check_n_step(n, gamma)
        self.n, self.gamma = int(n), float(gamma)
        self.pending: deque[Transition] = deque()

    def __len__(self) -> int:
        return len(self.pending)

    def push(self, transition: Transition) -> list[NStepTransition]:
        """Add the stream's next transition; return those now complete."""
        self.pending.append(transition)
        if transition[4]:  # terminal: every pending window ends here
            return self.flush()
        if len(self.pending) == self.n:
            out = [_aggregate(list(self.pending), self.gamma)]
            self.pending.popleft()
            return out
        return []

    def flush(self) -> list[NStepTransition]:
        """Release every pending transition, its window cut at the last one seen (a truncated
        episode: the target bootstraps from the last state observed)."""
        out = n_step_transitions(list(self.pending), self.n, self.gamma)
        self.pending.clear()
        return out
