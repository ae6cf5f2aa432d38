"""Outcome steering: a regression of the goal an episode achieved on each of its (observation,
action) pairs, and an actor term that moves the policy's action toward the desired goal.

For a goal-given task whose episode achieves one goal (our single-agent tasks: where the ball
lands), every real episode that achieved one labels each of its steps with it, exactly and
without bootstrapping. An :class:`OutcomeModel` ``m(s, a)`` learns that label by least squares
(for the step that decides the outcome, the hit, a deterministic function of the state and the
action; for earlier steps, the outcome expected under the behaviour policy's later actions).
The actor then also minimises ``‖m(s, μ(s)) − g(s)‖² / σ²`` over the same observations, where
``g(s)`` is the desired goal written in ``s`` and ``σ²`` the variance of the achieved goals in
the batch (so the term reads about 1 for a policy that ignores its goal): its gradient through
``m`` says which way to change the action to land closer, the signal the critic lacks when it
is blind to one step's action (``scripts/critic_probe.py``).

It knows nothing of the task beyond which observation entry holds the desired goal. It models
only episodes that achieved a goal, so it says nothing of failures (a ball in the net): the
critic's value still does. An actor steered through a model fitted on few episodes, or far
from the actions it was fitted on, exploits its errors; ``outcome_starts`` (labelled steps
before the term is added) and ``outcome_radius`` (the term counts only where the actor's
action is that close, in max-norm, to the action taken) guard against both.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from tennis2d.agents.networks import mlp

__all__ = ["OUTCOME_STEPS", "OutcomeModel"]

# Which steps of an episode that achieved a goal are labelled with it: every one, or only the
# one that decided it (``GoalSpec.decisive``).
OUTCOME_STEPS = ("all", "decisive")


class OutcomeModel(nn.Module):
    """``m(s, a)``: the achieved goal of the episode a step ``(s, a)`` was taken in."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.net = mlp(obs_dim + act_dim, hidden, 1)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, action], dim=-1)).squeeze(-1)

    def loss(self, obs: torch.Tensor, action: torch.Tensor, achieved: torch.Tensor) -> torch.Tensor:
        """The regression's loss on a batch of labelled steps."""
        return ((self(obs, action) - achieved) ** 2).mean()

    def steering_loss(
        self,
        obs: torch.Tensor,
        action: torch.Tensor,
        desired: torch.Tensor,
        scale: torch.Tensor,
        weights: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """``mean ‖m(s, a) − g‖²`` divided by ``scale`` (the batch's goal variance), each row
        weighted by ``weights`` when given (a row of weight 0 does not count; the mean is over
        the batch): its gradient reaches ``action`` only when the model's own parameters are
        frozen."""
        errors = (self(obs, action) - desired) ** 2
        if weights is not None:
            errors = errors * weights
        return errors.mean() / scale
