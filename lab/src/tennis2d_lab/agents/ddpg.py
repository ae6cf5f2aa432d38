"""DDPG (Lillicrap et al., 2016) with the thesis's settings as defaults (thesis §4.2.2).

One update, top to bottom:

1. critic: ``y = r + γ(1 − done) Q'(s', μ'(s'))`` (clipped to ``value_bounds`` when set);
   minimise ``(Q(s, a) − y)²``;
2. actor: maximise ``Q(s, μ(s))`` (the critic's weights are frozen for this backward pass, so
   no gradient is computed for them: it would be thrown away);
3. targets: ``θ' ← (1 − τ)θ' + τθ`` for actor and critic.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import torch

from tennis2d_lab.agents.base import OffPolicyAgent, OffPolicyConfig, adam, descend, soft_update
from tennis2d_lab.agents.buffer import Batch
from tennis2d_lab.agents.networks import DeterministicActor, QNetwork
from tennis2d_lab.agents.noise import ActionNoiseConfig

__all__ = ["DDPG", "DDPGConfig", "actor_objective"]


@dataclass
class DDPGConfig(OffPolicyConfig, ActionNoiseConfig):
    """The shared off-policy fields (:class:`~tennis2d_lab.agents.base.OffPolicyConfig`), the
    exploration noise's (:class:`~tennis2d_lab.agents.noise.ActionNoiseConfig`) and the actor's
    penalty; the defaults are the thesis's where it gives them (docs/design.md: whose choice
    each of the others is)."""

    # Weight of ``mean(u²)`` in the actor's loss, u the activation before its tanh (0: off).
    # A saturated actor (|u| ≫ 1) has no gradient left (tanh'(u) ≈ 0) and its clipped noise
    # explores nothing: without it a third of the thesis DDPG's actions sat at ±1 after 300
    # Serve/Counter episodes (|u| up to 11), and seeds that saturated early never scored. The
    # thesis is silent on it, as on the noise and the warm-up; see docs/design.md.
    preactivation_penalty: float = 0.01


def freeze(module: torch.nn.Module, frozen: bool) -> None:
    for p in module.parameters():
        p.requires_grad_(not frozen)


def actor_objective(
    actor: DeterministicActor, critic: QNetwork, obs: torch.Tensor, penalty: float
) -> torch.Tensor:
    """The deterministic actor's loss: ``-Q(s, μ(s))``, plus ``penalty · mean(u²)`` of the
    pre-tanh activation ``u`` when ``penalty`` > 0."""
    if penalty <= 0.0:
        return -critic(obs, actor(obs)).mean()
    action, u = actor.forward_with_preactivation(obs)
    return -critic(obs, action).mean() + penalty * u.pow(2).mean()


class DDPG(OffPolicyAgent):
    config_class = DDPGConfig
    algo = "ddpg"

    def _build(self) -> None:
        c, dev = self.config, self.device
        self.actor = DeterministicActor(self.obs_dim, self.act_dim, c.hidden).to(dev)
        self.critic = QNetwork(self.obs_dim, self.act_dim, c.hidden).to(dev)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = adam(self.actor.parameters(), c.actor_lr)
        self.critic_opt = adam(self.critic.parameters(), c.critic_lr, c.critic_weight_decay)

    def _modules(self) -> dict[str, Any]:
        return {
            "actor": self.actor, "critic": self.critic,
            "actor_target": self.actor_target, "critic_target": self.critic_target,
            "actor_opt": self.actor_opt, "critic_opt": self.critic_opt,
        }  # fmt: skip

    def update(self, batch: Batch) -> dict[str, float]:
        c = self.config
        obs, actions, rewards, next_obs, dones = batch
        with torch.no_grad():
            next_q = self.critic_target(next_obs, self.actor_target(next_obs))
            target = self.bounded(rewards + c.gamma * (1.0 - dones) * next_q)
        critic_loss = self.critic.loss(obs, actions, target)
        descend(self.critic_opt, critic_loss)

        freeze(self.critic, True)
        actor_loss = actor_objective(self.actor, self.critic, obs, c.preactivation_penalty)
        descend(self.actor_opt, actor_loss)
        freeze(self.critic, False)

        soft_update(self.actor_target, self.actor, c.tau)
        soft_update(self.critic_target, self.critic, c.tau)
        return {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item()}
