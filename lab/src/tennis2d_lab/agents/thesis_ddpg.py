"""The thesis's DDPG as its author ran it (github:maytusp/tennis2d_RL: main_rl.py, agent.py,
ounoise.py), our own implementation: ``algo: "thesis_ddpg"``.

It differs from :class:`~tennis2d_lab.agents.ddpg.DDPG` (the thesis's published settings with
our choices where it is silent) in what the code does and the thesis does not print:

* the actor ends in a sigmoid: it acts in [0, 1] per dimension, the environment gets ``2a − 1``;
  the critic sees the [0, 1] action (agent.py l. 60; tennis2d.py l. 463);
* exploration (ounoise.py): an Ornstein–Uhlenbeck state ``x`` that starts each episode at its
  mean μ and moves by ``θ(μ − x) + σ·N(0, 1)`` per decision, **added** to the action and
  clamped to [0, 1]; σ falls linearly from 0.8 to 0.2 over ``0.6 × episodes × 150`` decisions
  counted over the whole run, but each episode's first decision uses 0.8 (the author makes a
  new noise object per episode, main_rl.py l. 233-237, and sets σ after drawing);
  θ = 0.3 (l. 74). The author's μ is 0.5 on both of (force, counter-clockwise torque): the
  action is pushed towards +1 on both. ``noise_mean`` holds it in the environment's own action
  order and signs (``-v1`` and the preset act in (clockwise torque, force)): (−0.5, 0.5);
* no random warm-up: updates start once 128 transitions are stored (agent.py l. 83);
* the critic's loss is the smooth L1 (Huber, δ = 1) **summed** over the batch, the actor's
  ``−Q(s, μ(s))`` summed too (agent.py l. 133-146); batches are drawn without replacement
  (``random.sample``, l. 39);
* both learning rates are 0.9 × 1e-4 for the first 1,000 updates, then 1e-4
  (``ConstantLR(factor=0.9, total_iters=1e3)``, main_rl.py l. 517-519);
* a terminal transition (any end, the time limit's included) bootstraps from nothing.

The rest is the published settings: hidden layers [512, 256, 128] with ReLU, γ = 1, τ = 0.01,
a buffer of 10,000, batch 128, Adam. One update, in the author's order: the critic, then the
actor on the updated critic, then both targets.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from tennis2d_lab.agents.base import OffPolicyAgent, OffPolicyConfig, descend, soft_update
from tennis2d_lab.agents.buffer import Batch
from tennis2d_lab.agents.networks import mlp

__all__ = ["ThesisDDPG", "ThesisDDPGConfig"]


@dataclass
class ThesisDDPGConfig(OffPolicyConfig):
    """The author's settings (the module docstring); every default is theirs."""

    random_steps: int = 0  # no warm-up: the policy (with its noise) acts from the first step
    noise_mean: tuple[float, ...] = (-0.5, 0.5)  # μ per action dimension, in [0, 1] units
    noise_theta: float = 0.3
    noise_sigma_start: float = 0.8
    noise_sigma_end: float = 0.2
    # σ reaches its end after this share of ``episodes × decisions_per_episode`` decisions
    noise_decay_share: float = 0.6
    decisions_per_episode: int = 150
    lr_warmup_factor: float = 0.9  # the learning rates' factor for the first updates
    lr_warmup_updates: int = 1000

    def __post_init__(self) -> None:
        super().__post_init__()
        self.noise_mean = tuple(float(m) for m in self.noise_mean)
        if not (self.noise_decay_share > 0 and self.decisions_per_episode >= 1):
            raise ValueError("noise_decay_share must be > 0 and decisions_per_episode >= 1")
        if self.noise_sigma_start < 0 or self.noise_sigma_end < 0:
            raise ValueError("the noise's sigma must be >= 0")


class SigmoidActor(nn.Module):
    """An MLP ending in a sigmoid: actions in [0, 1] (``forward``), its pre-activation ``u``."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.net = mlp(obs_dim, hidden, act_dim)  # PyTorch's default initialisation

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.net(obs))

    def preactivation(self, obs: torch.Tensor) -> torch.Tensor:
        # The environment's action is 2·sigmoid(u) − 1 = tanh(u / 2): its "tanh input" is u / 2
        # (what the diagnostics read as saturation).
        return self.net(obs) / 2


class ConcatCritic(nn.Module):
    """Q(s, a) of an MLP on the concatenated state and [0, 1] action (agent.py l. 62-78,
    118-120, 146)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.net = mlp(obs_dim + act_dim, hidden, 1)

    def forward(self, obs: torch.Tensor, action01: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, action01], dim=-1)).squeeze(-1)


class ThesisDDPG(OffPolicyAgent):
    config_class = ThesisDDPGConfig
    algo = "thesis_ddpg"

    def _build(self) -> None:
        c, dev = self.config, self.device
        if len(c.noise_mean) != self.act_dim:
            raise ValueError(
                f"noise_mean has {len(c.noise_mean)} entries for {self.act_dim} actions"
            )
        self.actor = SigmoidActor(self.obs_dim, self.act_dim, c.hidden).to(dev)
        self.critic = ConcatCritic(self.obs_dim, self.act_dim, c.hidden).to(dev)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=c.actor_lr)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=c.critic_lr)
        self._set_lr(self.updates_so_far())
        self.ou = np.array(c.noise_mean, np.float64)
        self.sigma = c.noise_sigma_start
        self.decay_decisions = 1.0

    def updates_so_far(self) -> int:
        return getattr(self, "updates", 0)

    def _set_lr(self, updates: int) -> None:
        c = self.config
        factor = c.lr_warmup_factor if updates < c.lr_warmup_updates else 1.0
        for opt, lr in ((self.actor_opt, c.actor_lr), (self.critic_opt, c.critic_lr)):
            for group in opt.param_groups:
                group["lr"] = lr * factor

    def _modules(self) -> dict[str, Any]:
        return {
            "actor": self.actor, "critic": self.critic,
            "actor_target": self.actor_target, "critic_target": self.critic_target,
            "actor_opt": self.actor_opt, "critic_opt": self.critic_opt,
        }  # fmt: skip

    # -- acting: in [0, 1], the environment's 2a − 1 -------------------------------------------
    @torch.inference_mode()
    def _policy_action(self, obs: np.ndarray) -> np.ndarray:
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device).unsqueeze(0)
        return 2.0 * self.actor(x)[0].cpu().numpy() - 1.0

    def start_episode(self, episode: int, episodes: int) -> None:
        """A new noise process (the author's per-episode object): at its mean, σ at its start;
        σ then decays over the run's decisions (``self.steps``)."""
        c = self.config
        self.ou = np.array(c.noise_mean, np.float64)
        self.sigma = c.noise_sigma_start
        # the author truncates the count to an integer (main_rl.py l. 216)
        self.decay_decisions = max(
            1.0, float(int(c.noise_decay_share * episodes * c.decisions_per_episode))
        )

    def _explore_action(self, obs: np.ndarray) -> np.ndarray:
        c = self.config
        if self.steps < c.random_steps:
            return self.rng.uniform(-1.0, 1.0, self.act_dim)
        a01 = (self._policy_action(obs) + 1.0) / 2.0
        mu = np.asarray(c.noise_mean, np.float64)
        self.ou = (
            self.ou
            + c.noise_theta * (mu - self.ou)
            + self.sigma * self.rng.standard_normal(self.act_dim)
        )
        share = min(1.0, self.steps / self.decay_decisions)
        self.sigma = c.noise_sigma_start - (c.noise_sigma_start - c.noise_sigma_end) * share
        return 2.0 * np.clip(a01 + self.ou, 0.0, 1.0) - 1.0

    # -- learning ------------------------------------------------------------------------------
    def observe(
        self, obs: np.ndarray, action: np.ndarray, reward: float, next_obs: np.ndarray,
        terminated: bool,
    ) -> None:  # fmt: skip
        """Store one transition (its action in [0, 1]) and update once 128 are stored."""
        self.store(obs, action, reward, next_obs, terminated)
        self.steps += 1
        c = self.config
        if len(self.buffer) >= max(c.learning_starts, c.batch_size):
            losses = self.update(self._sample(c.batch_size))
            self.updates += 1
            for k, v in losses.items():
                self._losses.setdefault(k, []).append(v)

    def store(
        self, obs: np.ndarray, action: np.ndarray, reward: float, next_obs: np.ndarray,
        terminated: bool,
    ) -> None:  # fmt: skip
        a01 = (np.asarray(action, np.float64) + 1.0) / 2.0
        self.buffer.add(obs, a01, reward, next_obs, terminated)

    def _sample(self, batch_size: int) -> Batch:
        """``batch_size`` distinct stored transitions, uniformly (``random.sample``)."""
        b = self.buffer
        idx = torch.randperm(len(b), generator=self.generator)[:batch_size]
        fields = (b.obs, b.actions, b.rewards, b.next_obs, b.dones)
        return Batch(*(f.index_select(0, idx).to(self.device) for f in fields))

    def update(self, batch: Batch) -> dict[str, float]:
        c = self.config
        self._set_lr(self.updates)
        obs, actions01, rewards, next_obs, dones = batch
        with torch.no_grad():
            next_q = self.critic_target(next_obs, self.actor_target(next_obs))
            # (``value_bounds``, ours, is off by default as in the author's code)
            target = self.bounded(rewards + c.gamma * (1.0 - dones) * next_q)
        critic_loss = nn.functional.smooth_l1_loss(self.critic(obs, actions01), target,
                                                   reduction="sum")  # fmt: skip
        descend(self.critic_opt, critic_loss)
        actor_loss = -self.critic(obs, self.actor(obs)).sum()
        descend(self.actor_opt, actor_loss)
        soft_update(self.actor_target, self.actor, c.tau)
        soft_update(self.critic_target, self.critic, c.tau)
        return {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item()}

    # -- state ---------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        state = super().state_dict()
        state["ou"] = torch.from_numpy(self.ou.copy())
        state["sigma"] = float(self.sigma)
        state["decay_decisions"] = float(self.decay_decisions)
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.ou = state["ou"].numpy().astype(np.float64)
        self.sigma, self.decay_decisions = float(state["sigma"]), float(state["decay_decisions"])
        self._set_lr(self.updates)
