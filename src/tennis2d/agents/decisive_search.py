"""A decision-time search at the step that decides a goal-given episode's outcome.

Some tasks decide their outcome in one step: after it no action changes the goal the episode
achieves (our single-agent tasks: the hit; the ball then flies where the hit sent it). A
learner whose critic is blind to that one step's action (``scripts/critic_probe.py``) aims
it only as well as its actor has happened to settle. Yet the map from that step's
(observation, action) to the achieved goal is a plain regression, learnable from the
policy's own episodes. :class:`DecisiveSearch` fits two models on standardised
(observation, action):

* a classifier of "this is the deciding step" (logistic loss, every step up to it);
* a regression of the achieved goal on the deciding steps (least squares).

Acting, wherever the classifier reads the policy's own action as the deciding one, it draws
``candidates`` actions uniformly within ``radius`` (max-norm) of it, the policy's own among
them, and plays the one the regression predicts to achieve the goal nearest the desired one,
among those still read as deciding (an action that would miss the step is never picked).
Elsewhere the policy's action is played unchanged. It knows nothing of the task beyond which
observation entry holds the desired goal; goals are in observation units.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from tennis2d.agents.networks import mlp

__all__ = ["MIN_LABELLED", "DecisiveSearch", "DecisiveSearchConfig", "SearchedPolicy"]

MIN_LABELLED = 10  # labelled deciding steps below which there is too little to fit on


@dataclass(frozen=True)
class DecisiveSearchConfig:
    """The search and the play that feeds it (a run config's ``decisive_search``)."""

    # Episodes played with the trained policy to fit the models on, after training: even
    # ones with the deterministic policy plus uniform noise of ``noise``, odd ones with the
    # agent's own exploration (SAC: its sampled actions), so that the data cover the policy's
    # states and the actions around its own.
    episodes: int = 1000
    noise: float = 0.05
    radius: float = 0.5  # max-norm distance of the candidates from the policy's action
    candidates: int = 256
    fit_steps: int = 4000  # Adam steps (batches of 256) of each model
    # What the classifier reads: "hit", the deciding step; or "landed", the deciding step of
    # an episode that achieved a goal. The regression knows only achieved goals, so with
    # "hit" a candidate that sends the ball into the net is scored as if it landed
    # somewhere; "landed" keeps such candidates out.
    gate: str = "hit"
    # Regressions fitted (1: one). With more, each on its own bootstrap resample of the
    # labelled steps and from its own initial weights, and a candidate is scored by the worst
    # of their errors: a search that doubts its model picks less of the model's own errors.
    ensemble: int = 1
    hidden: tuple[int, ...] = (512, 256, 128)  # the regression's (the critic's default size)
    classifier_hidden: tuple[int, ...] = (256, 256)

    def __post_init__(self) -> None:
        for name in ("episodes", "candidates", "fit_steps", "ensemble"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"decisive_search {name} must be an integer >= 1, got {value!r}")
        if self.candidates < 2:
            raise ValueError("decisive_search candidates must be >= 2 (the policy's and others)")
        for name, high in (("noise", 1.0), ("radius", 2.0)):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and 0 < value <= high):
                raise ValueError(f"decisive_search {name} must be in (0, {high}], got {value!r}")
        if self.gate not in ("hit", "landed"):
            raise ValueError(f"decisive_search gate must be 'hit' or 'landed', got {self.gate!r}")
        for name in ("hidden", "classifier_hidden"):
            sizes = tuple(int(h) for h in getattr(self, name))
            if not sizes or min(sizes) < 1:
                raise ValueError(f"decisive_search {name} must be positive layer sizes")
            object.__setattr__(self, name, sizes)


class DecisiveSearch(nn.Module):
    """The two models and the search; an ``nn.Module`` so that its state saves as tensors."""

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        goal_index: int,
        config: DecisiveSearchConfig,
        seed: int = 0,
    ) -> None:
        super().__init__()
        if not 0 <= goal_index < obs_dim:
            raise ValueError(f"goal_index {goal_index} is outside the observation's {obs_dim}")
        self.obs_dim, self.act_dim, self.goal_index, self.config = (
            obs_dim, act_dim, goal_index, config
        )  # fmt: skip
        width = obs_dim + act_dim
        with torch.random.fork_rng(devices=[]):  # its initial weights, not the caller's stream
            torch.manual_seed(seed)
            self.classifier = mlp(width, config.classifier_hidden, 1)
            self.regression = mlp(width, config.hidden, 1)
            # (an empty list adds no state: a one-model search saves as it always has)
            self.more_regressions = nn.ModuleList(
                mlp(width, config.hidden, 1) for _ in range(config.ensemble - 1)
            )
        for name, size in (("mean", width), ("std", width), ("goal_mean", 1), ("goal_std", 1)):
            self.register_buffer(name, torch.zeros(size) if "mean" in name else torch.ones(size))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    # -- fitting -----------------------------------------------------------------------------
    def fit(
        self,
        observations: np.ndarray,
        actions: np.ndarray,
        deciding: np.ndarray,
        achieved: np.ndarray,
        generator: torch.Generator,
        held_out: float = 0.2,
    ) -> dict[str, float]:
        """Fit both models: ``observations``/``actions`` every recorded step, ``deciding``
        whether it is its episode's deciding step, ``achieved`` the goal that step achieved
        (NaN elsewhere, and for deciding steps that achieved none). The regression is fitted
        on all but a ``held_out`` share of the labelled steps, kept out to measure it. Returns
        figures of both fits (the held-out median error in observation units)."""
        obs = np.asarray(observations, np.float32)
        act = np.asarray(actions, np.float32)
        deciding = np.asarray(deciding, bool)
        achieved = np.asarray(achieved, np.float64)
        n = len(obs)
        if obs.shape != (n, self.obs_dim) or act.shape != (n, self.act_dim):
            raise ValueError(
                f"expected observations ({n}, {self.obs_dim}) and actions ({n}, {self.act_dim}),"
                f" got {obs.shape} and {act.shape}"
            )
        if deciding.shape != (n,) or achieved.shape != (n,):
            raise ValueError("deciding and achieved must hold one entry per step")
        labelled = np.flatnonzero(np.isfinite(achieved))
        if not np.all(deciding[labelled]):
            raise ValueError("only deciding steps can be labelled with an achieved goal")
        if len(labelled) < MIN_LABELLED or deciding.all():
            raise ValueError(
                f"too little to fit on: {len(labelled)} labelled deciding steps of {n} steps "
                f"(at least {MIN_LABELLED}, and some steps that are not deciding)"
            )
        if not (np.all(np.isfinite(obs)) and np.all(np.isfinite(act))):
            raise ValueError("observations and actions must be finite")
        inputs = np.concatenate([obs, act], 1)
        self.mean.copy_(torch.as_tensor(inputs.mean(0)))
        self.std.copy_(torch.as_tensor(inputs.std(0) + 1e-6))
        goals = achieved[labelled]
        self.goal_mean.fill_(float(goals.mean()))
        self.goal_std.fill_(float(goals.std() + 1e-9))
        x = self._standardised(torch.as_tensor(inputs))
        order = labelled[torch.randperm(len(labelled), generator=generator).numpy()]
        k = max(1, round((1.0 - held_out) * len(order)))
        fit_rows, test_rows = order[:k], order[k:]
        y = torch.as_tensor((achieved - goals.mean()) / float(self.goal_std), dtype=torch.float32)
        steps = self.config.fit_steps
        gate = deciding if self.config.gate == "hit" else deciding & np.isfinite(achieved)
        _descend(self.classifier, x, torch.as_tensor(gate, dtype=torch.float32),
                 nn.functional.binary_cross_entropy_with_logits, steps, generator)  # fmt: skip
        _descend(self.regression, x[fit_rows], y[fit_rows], nn.functional.mse_loss, steps,
                 generator)  # fmt: skip
        for member in self.more_regressions:  # each on a bootstrap resample
            rows = fit_rows[torch.randint(0, len(fit_rows), (len(fit_rows),),
                                          generator=generator).numpy()]  # fmt: skip
            _descend(member, x[rows], y[rows], nn.functional.mse_loss, steps, generator)
        self.fitted.fill_(True)
        with torch.no_grad():
            read = self.classifier(x).squeeze(1) > 0.0
            errors = (self.regression(x[test_rows]).squeeze(1) - y[test_rows]).abs()
        figures = {
            "steps": float(n),
            "deciding_steps": float(deciding.sum()),
            "labelled": float(len(labelled)),
            "gate_read_as_gate": float(read[torch.as_tensor(gate)].float().mean()),
            "others_read_as_gate": float(read[torch.as_tensor(~gate)].float().mean()),
        }
        if len(test_rows):
            figures["held_out_median_error"] = float(errors.median()) * float(self.goal_std)
        return figures

    # -- acting ------------------------------------------------------------------------------
    def read(self, obs: np.ndarray, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """For one observation and a batch of actions: whether each is read as the deciding
        step, and the goal each regression predicts it achieves (observation units; shape
        ``(ensemble, len(actions))``)."""
        o = torch.as_tensor(np.asarray(obs, np.float32)).expand(len(actions), -1)
        z = self._standardised(torch.cat([o, actions], 1))
        with torch.no_grad():
            deciding = self.classifier(z).squeeze(1) > 0.0
            goals = torch.stack(
                [net(z).squeeze(1) for net in (self.regression, *self.more_regressions)]
            )
        return deciding, goals * self.goal_std + self.goal_mean

    def act(self, obs: np.ndarray, action: np.ndarray, generator: torch.Generator) -> np.ndarray:
        """The searched action for ``obs`` given the policy's ``action`` (see the module)."""
        if not bool(self.fitted):
            raise RuntimeError("DecisiveSearch.act before fit (or before loading a fitted state)")
        desired = float(np.asarray(obs, np.float32)[self.goal_index])
        return search(self.read, obs, action, desired, self.config.radius,
                      self.config.candidates, generator)  # fmt: skip

    def _standardised(self, inputs: torch.Tensor) -> torch.Tensor:
        return (inputs.float() - self.mean) / self.std


def search(
    read: Callable[[np.ndarray, torch.Tensor], tuple[torch.Tensor, torch.Tensor]],
    obs: np.ndarray,
    action: np.ndarray,
    desired: float,
    radius: float,
    candidates: int,
    generator: torch.Generator,
) -> np.ndarray:
    """The policy's ``action`` unless ``read`` reads it as deciding; then, of ``candidates``
    actions in [-1, 1] within ``radius`` of it (itself the first) that are read as deciding,
    the one whose predicted goal is nearest ``desired`` (with several predictions per action,
    the one whose farthest prediction is nearest). ``read(obs, actions)`` → (deciding mask,
    predicted goals: one per action, or one row per model)."""
    base = torch.as_tensor(np.asarray(action, np.float32))
    pool = base + radius * (2.0 * torch.rand((candidates, base.numel()), generator=generator) - 1)
    pool[0] = base
    pool = pool.clamp(-1.0, 1.0)
    deciding, goal = read(obs, pool)
    if not bool(deciding[0]):
        return np.asarray(action, np.float32)
    error = (goal - desired).abs()
    if error.dim() == 2:  # an ensemble's predictions: the worst of its errors
        error = error.amax(dim=0)
    error = error.masked_fill(~deciding, float("inf"))
    return pool[int(torch.argmin(error))].numpy()


class SearchedPolicy:
    """``policy`` with a fitted :class:`DecisiveSearch` at the deciding step; its candidates
    drawn from one generator seeded with ``seed``, its stream running on through the episodes
    (an evaluation in one process replays exactly; ``tennis2d evaluate --workers N`` draws
    other candidates than one worker does, as any seeded policy does)."""

    def __init__(
        self, policy: Callable[[np.ndarray], np.ndarray], searcher: DecisiveSearch, seed: int = 0
    ) -> None:
        self.policy, self.searcher = policy, searcher
        self.generator = torch.Generator().manual_seed(seed)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.searcher.act(obs, self.policy(obs), self.generator)


def _descend(
    net: nn.Module,
    x: torch.Tensor,
    y: torch.Tensor,
    loss: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    steps: int,
    generator: torch.Generator,
    batch: int = 256,
) -> None:
    optimiser = torch.optim.Adam(net.parameters(), 1e-3)
    for _ in range(steps):
        rows = torch.randint(0, len(x), (batch,), generator=generator)
        value = loss(net(x[rows]).squeeze(1), y[rows])
        optimiser.zero_grad(set_to_none=True)
        value.backward()
        optimiser.step()
