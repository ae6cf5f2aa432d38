"""SAC (Haarnoja et al., 2018) with twin critics and an automatically tuned entropy temperature.

The thesis proposes SAC for the rally's overfitting (§7.4.1). Same interface as DDPG; the shared
defaults are the thesis's, exploration comes from the stochastic policy itself (no added noise).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch

from tennis2d_lab.agents.base import OffPolicyAgent, OffPolicyConfig, adam, descend, soft_update
from tennis2d_lab.agents.buffer import Batch
from tennis2d_lab.agents.ddpg import freeze
from tennis2d_lab.agents.networks import GaussianActor, TwinQ

__all__ = ["SAC", "SACConfig"]


@dataclass
class SACConfig(OffPolicyConfig):
    """The shared off-policy fields and defaults (the thesis's), plus the entropy temperature's;
    no added noise and no actor penalty."""

    # Fields a SACConfig carried, unused, before each learner's config held only its own
    # (saved agents from then still load, without them).
    unused_saved: ClassVar[tuple[str, ...]] = (
        "noise", "noise_sigma", "noise_theta", "noise_start", "noise_end",
        "preactivation_penalty",
    )  # fmt: skip
    alpha_lr: float = 1e-4
    init_alpha: float = 0.1  # entropy temperature at the start
    target_entropy: float | None = None  # None: −act_dim


class SAC(OffPolicyAgent):
    config_class = SACConfig
    algo = "sac"

    def _build(self) -> None:
        c, dev = self.config, self.device
        self.actor = GaussianActor(self.obs_dim, self.act_dim, c.hidden).to(dev)
        self.critic = TwinQ(self.obs_dim, self.act_dim, c.hidden).to(dev)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.log_alpha = torch.nn.Parameter(torch.tensor(float(np.log(c.init_alpha)), device=dev))
        self.target_entropy = (
            -float(self.act_dim) if c.target_entropy is None else float(c.target_entropy)
        )
        self.actor_opt = adam(self.actor.parameters(), c.actor_lr)
        self.critic_opt = adam(self.critic.parameters(), c.critic_lr, c.critic_weight_decay)
        self.alpha_opt = adam([self.log_alpha], c.alpha_lr)

    def _modules(self) -> dict[str, Any]:
        return {
            # The twin's halves under their own names: checkpoints from before TwinQ still load.
            "actor": self.actor, "critic1": self.critic.q1, "critic2": self.critic.q2,
            "critic1_target": self.critic_target.q1, "critic2_target": self.critic_target.q2,
            "log_alpha": _ParamHolder(self.log_alpha),
            "actor_opt": self.actor_opt, "critic_opt": self.critic_opt,
            "alpha_opt": self.alpha_opt,
        }  # fmt: skip

    @torch.inference_mode()
    def _explore_action(self, obs: np.ndarray) -> np.ndarray:
        if self.steps < self.config.random_steps:
            return self.rng.uniform(-1.0, 1.0, self.act_dim)
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device).unsqueeze(0)
        return self.actor.sample(x, self.generator)[0][0].cpu().numpy()

    def update(self, batch: Batch) -> dict[str, float]:
        c = self.config
        obs, actions, rewards, next_obs, dones = batch
        alpha = self.log_alpha.detach().exp()
        with torch.no_grad():
            next_a, next_logp = self.actor.sample(next_obs, self.generator)
            next_q = self.critic_target.min(next_obs, next_a)
            target = rewards + c.gamma * (1.0 - dones) * (next_q - alpha * next_logp)
            target = self.bounded(target)
        critic_loss = self.critic.loss(obs, actions, target)
        descend(self.critic_opt, critic_loss)

        freeze(self.critic, True)
        new_a, logp = self.actor.sample(obs, self.generator)
        actor_loss = (alpha * logp - self.critic.min(obs, new_a)).mean()
        descend(self.actor_opt, actor_loss)
        freeze(self.critic, False)

        alpha_loss = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
        descend(self.alpha_opt, alpha_loss)

        soft_update(self.critic_target, self.critic, c.tau)
        return {
            "critic_loss": critic_loss.item(),
            "actor_loss": actor_loss.item(),
            "alpha": float(alpha),
        }


class _ParamHolder:
    """A lone parameter with the state_dict interface of a module."""

    def __init__(self, p: torch.nn.Parameter) -> None:
        self.p = p

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {"value": self.p.detach().clone()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        with torch.no_grad():
            self.p.copy_(state["value"])
