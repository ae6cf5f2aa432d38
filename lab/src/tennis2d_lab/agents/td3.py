"""TD3 (Fujimoto et al., 2018): DDPG with twin critics, delayed actor updates and target smoothing.

The same interface and defaults as :class:`~tennis2d_lab.agents.ddpg.DDPG`, plus ``policy_delay``,
``target_noise`` and ``target_noise_clip``; exploration is Gaussian by default.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import torch

from tennis2d_lab.agents.base import OffPolicyAgent, adam, descend, soft_update
from tennis2d_lab.agents.buffer import Batch
from tennis2d_lab.agents.ddpg import DDPGConfig, actor_objective, freeze
from tennis2d_lab.agents.networks import DeterministicActor, TwinQ

__all__ = ["TD3", "TD3Config"]


@dataclass
class TD3Config(DDPGConfig):
    noise: str = "gaussian"
    noise_sigma: float = 0.3
    policy_delay: int = 2  # critic updates per actor (and target) update
    target_noise: float = 0.2  # std of the smoothing noise on the target action
    target_noise_clip: float = 0.5


class TD3(OffPolicyAgent):
    config_class = TD3Config
    algo = "td3"

    def _build(self) -> None:
        c, dev = self.config, self.device
        self.actor = DeterministicActor(self.obs_dim, self.act_dim, c.hidden).to(dev)
        self.critic = TwinQ(self.obs_dim, self.act_dim, c.hidden).to(dev)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = adam(self.actor.parameters(), c.actor_lr)
        self.critic_opt = adam(self.critic.parameters(), c.critic_lr, c.critic_weight_decay)

    def _modules(self) -> dict[str, Any]:
        # The twin's halves under their own names: checkpoints written before TwinQ still load.
        return {
            "actor": self.actor, "critic1": self.critic.q1, "critic2": self.critic.q2,
            "actor_target": self.actor_target, "critic1_target": self.critic_target.q1,
            "critic2_target": self.critic_target.q2,
            "actor_opt": self.actor_opt, "critic_opt": self.critic_opt,
        }  # fmt: skip

    def update(self, batch: Batch) -> dict[str, float]:
        c = self.config
        obs, actions, rewards, next_obs, dones = batch
        with torch.no_grad():
            noise = torch.randn(actions.shape, generator=self.generator, device=actions.device)
            noise = (noise * c.target_noise).clamp(-c.target_noise_clip, c.target_noise_clip)
            next_a = (self.actor_target(next_obs) + noise).clamp(-1.0, 1.0)
            next_q = self.critic_target.min(next_obs, next_a)
            target = self.bounded(rewards + c.gamma * (1.0 - dones) * next_q)
        critic_loss = self.critic.loss(obs, actions, target)
        descend(self.critic_opt, critic_loss)
        losses = {"critic_loss": critic_loss.item()}

        if (self.updates + 1) % c.policy_delay == 0:
            q1 = self.critic.q1  # the actor follows the first critic (as in the TD3 paper)
            freeze(q1, True)
            actor_loss = actor_objective(self.actor, q1, obs, c.preactivation_penalty)
            descend(self.actor_opt, actor_loss)
            freeze(q1, False)
            soft_update(self.actor_target, self.actor, c.tau)
            soft_update(self.critic_target, self.critic, c.tau)
            losses["actor_loss"] = actor_loss.item()
        return losses
