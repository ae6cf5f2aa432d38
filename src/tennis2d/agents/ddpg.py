"""DDPG (Lillicrap et al., 2016) with the thesis's settings as defaults (thesis §4.2.2).

One update, top to bottom:

1. critic: ``y = r + γ(1 − done) Q'(s', μ'(s'))`` (clipped to ``value_bounds`` when set); minimise ``(Q(s, a) − y)²`` (or, with
   ``critic_bins``, the cross-entropy of Q's histogram against ``y``'s);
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
from tennis2d.agents.nstep import check_n_step
from tennis2d.agents.outcome import OUTCOME_STEPS
from tennis2d.agents.value_histogram import ValueHistogram, check_histogram

__all__ = ["DDPG", "DDPGConfig", "actor_objective"]


@dataclass
class DDPGConfig:
    """Hyperparameters; the defaults are the thesis's (single-agent tasks)."""

    hidden: tuple[int, ...] = (512, 256, 128)
    # The critic's hidden layers, when they differ from the actor's (empty: ``hidden``); the
    # actor keeps ``hidden``. Beyond the thesis: on Serve, critics twice as wide learn
    # earlier and end level with ours (calibration row sac-ours-relabel-wide-critic).
    critic_hidden: tuple[int, ...] = ()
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
    # Rate of an exponential moving average of the actor's weights, updated after every
    # gradient step (0: off). When on, the average is the policy that is evaluated, kept as
    # best and shipped; the live actor still explores and learns. Averaging the weights along
    # the training trajectory smooths the swings of a policy that does not settle (Nikishin
    # et al., 2018, "Improving stability in deep RL with weight averaging"); 0.001 averages
    # over about the last 1,000 updates.
    policy_average: float = 0.0
    # Weight of a regression of the actor on hindsight demonstrations (0: off): the (obs,
    # action) pairs of episodes relabeled with the goal they achieved, which reached that goal
    # exactly. The critic's gradient near the goal is flat (a 25-px miss earns nearly what a
    # hit does); the regression says which action lands where ("goal-conditioned supervised
    # learning", Ghosh et al., 2021). Needs a relabeler to supply the demonstrations.
    hindsight_bc: float = 0.0
    # How many demonstrations are kept, the oldest dropped first (0: buffer_size). A small
    # store keeps the recent ones: those of a policy whose exploration has mostly decayed.
    demonstrations_size: int = 0
    # Weight of the outcome-steering term in the actor's loss (0: off; tennis2d.agents.outcome):
    # a model m(s, a) of the goal each real episode achieved, fitted by least squares on its
    # steps, and ‖m(s, μ(s)) − g‖² / σ² on the actor. The critic is blind to one step's action
    # (scripts/critic_probe.py: its one-step changes agree with the game's about as often as
    # chance, and both twins share that error), while a supervised fit of the landing on the
    # hit step's observation and action reaches a median error of ~7 px held out from ~2,300
    # Serve hits. Needs a relabeler (it tells which entry holds the goal and what was
    # achieved). ``outcomes_size``: the labelled steps kept (0: buffer_size).
    # At weight 1 with neither guard, Serve's seeds 0-1 stopped hitting the ball (HR 40 and 50 %).
    # ``outcome_starts``: labelled steps before the term is added (the model is fitted from
    # the first batch); ``outcome_radius`` > 0: it counts only where μ(s) is within that
    # max-norm distance of the action taken (where the model was fitted).
    # ``outcome_steps``: which steps of a landed episode are labelled and steered: "all", or
    # "decisive", only the step that decided the outcome (the relabeler's ``GoalSpec.decisive``
    # names it: on our tasks the hit). Fitted on every step, the model averages the hit, where
    # the action decides the landing, with earlier steps, where the later actions do: on Serve
    # its landing at the hit step was 18.7 px (median) from the true one, worse than the
    # policy's own 16 px error; fitted on hit steps alone, ~7 px.
    outcome_steer: float = 0.0
    outcomes_size: int = 0
    outcome_starts: int = 0
    outcome_radius: float = 0.0
    outcome_steps: str = "all"
    # Fraction of every update's batch drawn from the episodes' first transitions (0: off),
    # kept in a buffer of their own of ``starts_size`` (0: buffer_size). An episode's first
    # decision can be both rare in the buffer and decisive: the rally's serve return is one
    # transition per rally, beside up to ~200 exchanges once the policy rallies, and most of a
    # rallying learner's failures (docs/design.md).
    start_fraction: float = 0.0
    starts_size: int = 0
    # Every optimiser's learning rate at the last episode, as a fraction of its configured one
    # (1: constant), falling linearly over the episodes. A policy that does not settle (its
    # periodic SR swinging by tens of points late in training) keeps taking full steps; annealed
    # steps let it settle where it has got to.
    lr_end: float = 1.0
    # LayerNorm after each hidden layer of the critic(s) (beyond the thesis). It bounds the
    # features a critic extrapolates from, which keeps its values and gradients in scale
    # (Ball et al., 2023, RLPD; Hiraoka et al., 2022, DroQ).
    critic_layer_norm: bool = False
    # The state and action fed to every hidden layer of the critic(s), not only the first
    # (beyond the thesis; D2RL, Sinha et al., 2020). scripts/critic_probe.py reads our
    # trained critics nearly blind to one step's action (results/critic-probe): at the
    # precision that decides a hit they get the direction of its effect right about half
    # the time. On Serve it learns earlier and ends no higher (sac-ours-relabel-dense-critic).
    critic_dense: bool = False
    # Bins of a histogram critic (0: a regression critic, the thesis's). With bins > 0 each
    # critic outputs a histogram over ``critic_value_range`` and learns by cross-entropy
    # against its target smoothed over ``critic_bin_sigma`` bin widths (HL-Gauss; Imani &
    # White, 2018; Farebrother et al., 2024, who found it trains sharper value functions than
    # squared error; tennis2d.agents.value_histogram). Our regression critics barely tell one
    # step's actions apart (scripts/critic_probe.py). Targets outside the range are clipped
    # to it: it must hold every return the task can pay (at most 1 on our single-agent tasks).
    critic_bins: int = 0
    critic_value_range: tuple[float, float] = (-0.5, 1.5)
    critic_bin_sigma: float = 0.75
    # Steps each stored transition sums rewards over before its target bootstraps (1: the
    # usual one-step target; tennis2d.agents.nstep). Our single-agent tasks pay once, at the
    # landing, 20-40 steps after the first action, and at γ = 1 a one-step target carries that
    # reward back one step per round of updates. One stream of transitions per agent: not for
    # self-play, where one agent observes both players in turn.
    n_step: int = 1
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
        check_n_step(self.n_step, self.gamma)
        if self.value_bounds != ():
            bounds = tuple(self.value_bounds)
            if len(bounds) != 2 or not all(math.isfinite(b) for b in bounds) or (
                bounds[0] >= bounds[1]
            ):
                raise ValueError(
                    f"value_bounds must be () or (low, high) with low < high, got {bounds!r}"
                )
        if not (math.isfinite(self.critic_weight_decay) and self.critic_weight_decay >= 0.0):
            raise ValueError(
                f"critic_weight_decay must be a finite number >= 0, got {self.critic_weight_decay}"
            )
        if self.critic_bins != 0:
            if len(self.critic_value_range) != 2:
                raise ValueError(
                    f"critic_value_range must be (low, high), got {self.critic_value_range!r}"
                )
            check_histogram(*self.critic_value_range, self.critic_bins, self.critic_bin_sigma)
        if not (math.isfinite(self.outcome_radius) and self.outcome_radius >= 0.0):
            raise ValueError(
                f"outcome_radius must be a finite number >= 0, got {self.outcome_radius}"
            )
        if self.outcome_steps not in OUTCOME_STEPS:
            raise ValueError(
                f"outcome_steps must be one of {OUTCOME_STEPS}, got {self.outcome_steps!r}"
            )
        for name in ("demonstrations_size", "starts_size", "outcomes_size", "outcome_starts"):
            if isinstance(getattr(self, name), bool) or int(getattr(self, name)) < 0:
                raise ValueError(f"{name} must be a count >= 0, got {getattr(self, name)!r}")
        for name in ("hidden", "critic_hidden"):
            sizes = getattr(self, name)
            if any(int(h) < 1 for h in sizes) or (name == "hidden" and not sizes):
                raise ValueError(f"{name} must be positive layer sizes, got {sizes!r}")

    @property
    def critic_architecture(self) -> dict[str, Any]:
        """The keyword arguments of the critic networks (``QNetwork``, ``TwinQ``): hidden
        layers ``critic_hidden`` (``hidden`` when empty), LayerNorm, dense inputs and the
        value histogram (None for a regression critic)."""
        histogram = None
        if self.critic_bins:
            low, high = self.critic_value_range
            histogram = ValueHistogram(low, high, self.critic_bins, self.critic_bin_sigma)
        return {
            "hidden": self.critic_hidden or self.hidden,
            "layer_norm": self.critic_layer_norm,
            "dense": self.critic_dense,
            "histogram": histogram,
        }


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
        self.critic = QNetwork(self.obs_dim, self.act_dim, **c.critic_architecture).to(dev)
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
        obs, actions, rewards, next_obs, dones, _ = batch
        with torch.no_grad():
            next_q = self.critic_target(next_obs, self.actor_target(next_obs))
            target = rewards + self.bootstrap_discount(batch) * (1.0 - dones) * next_q
            target = self.bounded(target)
        critic_loss = self.critic.loss(obs, actions, target)
        descend(self.critic_opt, critic_loss)

        freeze(self.critic, True)
        actor_loss = self.with_hindsight_terms(
            actor_objective(self.actor, self.critic, obs, c.preactivation_penalty)
        )
        descend(self.actor_opt, actor_loss)
        freeze(self.critic, False)

        soft_update(self.actor_target, self.actor, c.tau)
        soft_update(self.critic_target, self.critic, c.tau)
        return {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item()}
