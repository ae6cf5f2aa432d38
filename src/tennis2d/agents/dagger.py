"""DAgger (Ross, Gordon and Bagnell, 2011): imitating an expert on the states the learner reaches.

Behaviour cloning fits a policy to an expert's actions on the expert's own states, and its
errors compound once it strays to states the expert never showed it. DAgger asks the expert
what it would do on the states the *learner* visits, and fits the policy to all the labels
gathered so far. This is its online form, one top-to-bottom loop:

1. ``act(obs)`` asks the expert for its action at ``obs`` (the label), telling it the
   policy's own action there (the *proposal*: an expert with many good actions to choose
   from may pick the one nearest it, so that labels stay consistent), and plays the label
   for the first ``expert_episodes`` episodes (β = 1, the expert's own states), the policy's
   after (β = 0: the learner's states);
2. ``observe(obs, ...)`` stores ``(obs, label)`` in the replay buffer (the aggregated data
   set; the transition's reward and next state are kept too, unused);
3. every ``train_freq`` steps, ``gradient_steps`` regressions of the actor on buffer batches:
   minimise ``(μ(s) − a_expert)²``.

Like every agent here it sees vectors, never tennis: the expert is any callable
``expert(observation, proposal) -> action`` in [-1, 1]^act_dim, given by whoever builds the agent
(``agent.expert = ...``; it is not part of the agent's state). The expert must label the
state the environment is in when ``act`` is called (an oracle may read the world itself).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch.nn.functional import mse_loss

from tennis2d.agents.base import OffPolicyAgent, adam, descend
from tennis2d.agents.buffer import Batch
from tennis2d.agents.networks import DeterministicActor

__all__ = ["DAgger", "DAggerConfig"]


@dataclass
class DAggerConfig:
    hidden: tuple[int, ...] = (256, 256)
    lr: float = 1e-3
    buffer_size: int = 200_000  # the aggregated labels (oldest dropped beyond it)
    batch_size: int = 256
    learning_starts: int = 256  # labels stored before the first regression
    train_freq: int = 1
    gradient_steps: int = 4
    expert_episodes: int = 20  # episodes the expert plays (β = 1) before the policy does
    noise: str = "none"  # the base class's; DAgger explores through the expert's labels only


class DAgger(OffPolicyAgent):
    config_class = DAggerConfig
    algo = "dagger"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.expert: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
        self.expert_plays = self.config.expert_episodes > 0
        self._labels: dict[bytes, np.ndarray] = {}  # obs -> the expert's label, until stored

    def _build(self) -> None:
        c = self.config
        self.actor = DeterministicActor(self.obs_dim, self.act_dim, c.hidden).to(self.device)
        self.actor_opt = adam(self.actor.parameters(), c.lr)

    def _modules(self) -> dict[str, Any]:
        return {"actor": self.actor, "actor_opt": self.actor_opt}

    def start_episode(self, episode: int, episodes: int) -> None:
        self.expert_plays = episode < self.config.expert_episodes

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """Training (``explore``): the expert's label is asked for and remembered, and played
        while the expert plays; else (and in evaluation) the policy's action."""
        if not explore:
            return super().act(obs, explore=False)
        if self.expert is None:
            raise RuntimeError("DAgger learns from an expert: set agent.expert before training")
        proposal = super().act(obs, explore=False)
        label = np.clip(np.asarray(self.expert(obs, proposal), dtype=np.float32), -1.0, 1.0)
        if label.shape != (self.act_dim,) or not np.all(np.isfinite(label)):
            raise ValueError(f"expert label must be {self.act_dim} finite numbers, got {label!r}")
        self._labels[np.asarray(obs, dtype=np.float32).tobytes()] = label
        return label if self.expert_plays else proposal

    def observe(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
    ) -> None:
        """Store ``obs`` with the expert's label (not the action played), then regress."""
        key = np.asarray(obs, dtype=np.float32).tobytes()
        if key not in self._labels:
            raise RuntimeError("observe() of an observation act() did not label")
        super().observe(obs, self._labels.pop(key), reward, next_obs, terminated)

    def update(self, batch: Batch) -> dict[str, float]:
        loss = mse_loss(self.actor(batch.obs), batch.actions)
        descend(self.actor_opt, loss)
        return {"imitation_loss": float(loss.detach())}

    @torch.inference_mode()
    def imitation_error(self, obs: np.ndarray, labels: np.ndarray) -> float:
        """Mean squared error of the policy against ``labels`` on ``obs`` (a held-out check)."""
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device)
        y = torch.as_tensor(np.asarray(labels, dtype=np.float32), device=self.device)
        return float(mse_loss(self.actor(x), y))
