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
import math
from dataclasses import dataclass
from typing import Any

import torch

from tennis2d.agents.base import OffPolicyAgent, adam, descend, soft_update
from tennis2d.agents.buffer import Batch
from tennis2d.agents.networks import DeterministicActor, QNetwork

__all__ = ["DDPG", "DDPGConfig", "actor_objective"]


@dataclass
class DDPGConfig:
    """Hyperparameters; the defaults are the thesis's (single-agent tasks). Where the thesis is
    silent (the noise's σ and θ, the warm-up, the penalty, the bounds), docs/design.md says
    whose choice each default is."""

    hidden: tuple[int, ...] = (512, 256, 128)
    gamma: float = 1.0  # episodes are short and end on landing: no discount
    tau: float = 0.01  # 0.001 in the rally
    buffer_size: int = 10_000
    actor_lr: float = 1e-4
    critic_lr: float = 1e-4
    batch_size: int = 128
    learning_starts: int = 128  # transitions stored before the first update
    random_steps: int = 1000  # first steps taken with uniform random actions (thesis: silent)
    train_freq: int = 1  # environment steps between updates
    gradient_steps: int = 1  # updates each time
    noise: str = "ou"  # ou | gaussian | none
    noise_sigma: float = 0.5  # the thesis does not give it; 0.2 found no reward in 200 episodes
    noise_theta: float = 0.15
    noise_start: float = 1.0  # noise scale at the first episode ...
    noise_end: float = 0.1  # ... falling linearly to this at the last
    # Weight of ``mean(u²)`` in the actor's loss, u the activation before its tanh (0: off).
    # A saturated actor (|u| ≫ 1) has no gradient left (tanh'(u) ≈ 0) and its clipped noise
    # explores nothing: without it a third of the thesis DDPG's actions sat at ±1 after 300
    # Serve/Counter episodes (|u| up to 11), and seeds that saturated early never scored. The
    # thesis is silent on it, as on the noise and the warm-up; see docs/design.md.
    preactivation_penalty: float = 0.01
    # The range every return lies in, (low, high), or () for none. The critic's TD targets
    # are clipped to it. The thesis's single tasks pay one terminal reward in [0, 1] at γ = 1,
    # so no return leaves [0, 1]; an unbounded critic there drifts to values no episode can
    # pay (its first-step Q reached 1.5 on Serve) and the actor chases them
    # (results/thesis-ddpg). Beyond the thesis.
    value_bounds: tuple[float, ...] = ()
    # L2 penalty on the critic's weights, added to its gradient by Adam (the DDPG paper's
    # 1e-2; the thesis is silent). 0: none.
    critic_weight_decay: float = 0.0

    def __post_init__(self) -> None:
        if not self.hidden or any(int(h) < 1 for h in self.hidden):
            raise ValueError(f"hidden must be positive layer sizes, got {self.hidden!r}")
        if self.value_bounds != ():
            bounds = tuple(self.value_bounds)
            if (
                len(bounds) != 2
                or not all(math.isfinite(b) for b in bounds)
                or (bounds[0] >= bounds[1])
            ):
                raise ValueError(
                    f"value_bounds must be () or (low, high) with low < high, got {bounds!r}"
                )
        if not (math.isfinite(self.critic_weight_decay) and self.critic_weight_decay >= 0.0):
            raise ValueError(
                f"critic_weight_decay must be a finite number >= 0, got {self.critic_weight_decay}"
            )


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
