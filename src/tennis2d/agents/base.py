"""What every off-policy agent shares: acting with exploration, storing, updating, checkpoints.

An agent sees vectors, never tennis: ``act(obs)``, ``observe(obs, action, reward, next_obs,
terminated)`` (which stores the transition and runs the updates it is due), ``start_episode``
(which resets and decays the exploration noise) and ``state_dict`` / ``load_state_dict`` (the
whole training state, tensors and plain values only, so ``torch.load(weights_only=True)`` can
read it back). Subclasses build their networks and implement ``update(batch)``.

With ``config.policy_average`` > 0 the agent keeps an exponential moving average of its
actor's weights: that average is its deterministic policy (``act(explore=False)``,
``policy_state``), while exploration and learning use the live actor. With
``config.hindsight_bc`` > 0 it keeps a second buffer of demonstrations (``store_demonstration``)
and adds ``hindsight_bc · mean ‖μ(s) − a‖²`` over a batch of them to its actor's loss. With
``config.start_fraction`` > 0 it also keeps the first transition it observes in each episode
(after ``start_episode``) in a buffer of their own, and that fraction of every batch comes
from there. With ``config.outcome_steer`` > 0 it keeps the steps of real episodes labelled with
the goal each achieved (``store_outcome``), fits an outcome model to them and adds the
steering term to its actor's loss (``tennis2d.agents.outcome``). With ``config.lr_end`` < 1
every optimiser's learning rate falls linearly over the
episodes to that fraction of its configured value (set at each ``start_episode``). With
``config.n_step`` > 1 the replay buffer holds n-step transitions (``tennis2d.agents.nstep``):
``observe`` releases each one once its successors are known, ``end_episode`` the rest, and
``store_episode`` turns a whole unexperienced episode (a relabeled copy) into them; the critic
targets bootstrap with ``bootstrap_discount(batch)``, γ to the power of each one's horizon.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn
from torch.nn.functional import mse_loss

from tennis2d.agents.buffer import Batch, ReplayBuffer
from tennis2d.agents.networks import TwinQ
from tennis2d.agents.noise import GaussianNoise, OrnsteinUhlenbeckNoise, linear_decay
from tennis2d.agents.nstep import NStepQueue, n_step_transitions
from tennis2d.agents.outcome import OutcomeModel
from tennis2d.validation import field_names, refuse_unknown

__all__ = ["OffPolicyAgent", "adam", "config_from_dict", "descend", "resolve_device", "soft_update"]


def resolve_device(device: str = "auto") -> torch.device:
    """``auto``: the GPU when one is present, else the CPU."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


def config_from_dict(cls: type, values: dict[str, Any] | None) -> Any:
    """Build a config dataclass, refusing keys it does not have (a typo must not pass silently)."""
    values = dict(values or {})
    refuse_unknown(values, field_names(cls), f"{cls.__name__} key(s)")
    for key in ("hidden", "critic_hidden"):
        if key in values:
            values[key] = tuple(int(h) for h in values[key])
    if "value_bounds" in values:
        values["value_bounds"] = tuple(float(v) for v in values["value_bounds"])
    if "critic_value_range" in values:
        values["critic_value_range"] = tuple(float(v) for v in values["critic_value_range"])
    return cls(**values)


@torch.no_grad()
def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """``θ' ← (1 − τ)θ' + τθ`` in one fused call over all parameters."""
    torch._foreach_lerp_(list(target.parameters()), list(source.parameters()), tau)


def descend(optimiser: torch.optim.Optimizer, loss: torch.Tensor) -> None:
    """One gradient step of ``optimiser`` on ``loss``."""
    optimiser.zero_grad(set_to_none=True)
    loss.backward()
    optimiser.step()


def adam(params: Any, lr: float, weight_decay: float = 0.0) -> torch.optim.Adam:
    """Adam with the fused kernel: all parameters at once (CPU and CUDA); deterministic.
    ``weight_decay``: an L2 penalty added to the gradient (classic L2, not AdamW's)."""
    return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay, fused=True)


class OffPolicyAgent:
    """Base class; see the module docstring. ``config`` is the subclass's dataclass."""

    config_class: ClassVar[type]
    algo: ClassVar[str]

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        config: Any = None,
        seed: int = 0,
        device: str = "auto",
    ) -> None:
        if isinstance(config, dict) or config is None:
            config = config_from_dict(self.config_class, config)
        self.config = config
        self.obs_dim, self.act_dim, self.seed = int(obs_dim), int(act_dim), int(seed)
        self.device = resolve_device(device)
        # The networks are drawn from the seed without disturbing anyone else's global RNG.
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            self._build()
        average = float(getattr(config, "policy_average", 0.0))  # DAgger's config has none
        if not 0.0 <= average <= 1.0:
            raise ValueError(f"policy_average must be in [0, 1], got {average}")
        self.policy_average = average
        # The evaluated policy: the actor itself, or a moving average of its weights.
        self.actor_average = (
            copy.deepcopy(self.actor).requires_grad_(False) if average > 0.0 else None
        )
        imitation = float(getattr(config, "hindsight_bc", 0.0))
        if not (math.isfinite(imitation) and imitation >= 0.0):
            raise ValueError(f"hindsight_bc must be a finite number >= 0, got {imitation}")
        self.hindsight_bc = imitation
        self.demonstrations = self._side_buffer(imitation > 0.0, "demonstrations_size", seed + 3)
        start_fraction = float(getattr(config, "start_fraction", 0.0))
        if not 0.0 <= start_fraction < 1.0:
            raise ValueError(f"start_fraction must be in [0, 1), got {start_fraction}")
        self.start_fraction = start_fraction
        self.starts = self._side_buffer(start_fraction > 0.0, "starts_size", seed + 4)
        steer = float(getattr(config, "outcome_steer", 0.0))
        if not (math.isfinite(steer) and steer >= 0.0):
            raise ValueError(f"outcome_steer must be a finite number >= 0, got {steer}")
        self.outcome_steer = steer
        # The labelled steps (the achieved goal in the reward's slot), the model, its optimiser
        # (the critic's learning rate, not annealed) and which entry holds the desired goal.
        self.outcomes = self._side_buffer(steer > 0.0, "outcomes_size", seed + 5)
        self.outcome_model: OutcomeModel | None = None
        self.outcome_goal_index: int | None = None
        if steer > 0.0:
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(seed + 6)
                hidden = getattr(config, "critic_hidden", ()) or config.hidden
                self.outcome_model = OutcomeModel(obs_dim, act_dim, hidden).to(self.device)
            self.outcome_opt = adam(self.outcome_model.parameters(), config.critic_lr)
        lr_end = float(getattr(config, "lr_end", 1.0))
        if not 0.0 <= lr_end <= 1.0:
            raise ValueError(f"lr_end must be in [0, 1], got {lr_end}")
        self.lr_end = lr_end
        # Each optimiser's configured learning rates, which lr_end's schedule scales.
        self._base_lrs = {
            name: [group["lr"] for group in opt.param_groups]
            for name, opt in self._modules().items()
            if isinstance(opt, torch.optim.Optimizer)
        }
        self._episode_start = False  # the next observed transition is an episode's first
        self.n_step = getattr(config, "n_step", 1)  # DAgger's config has none
        # The observed transitions still waiting for their successors (n-step returns).
        self.n_step_queue = (
            NStepQueue(self.n_step, float(config.gamma)) if self.n_step != 1 else None
        )
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator(self.device).manual_seed(seed + 1)
        self.buffer = ReplayBuffer(config.buffer_size, obs_dim, act_dim, seed + 2, str(self.device))
        self.noise = self._make_noise()
        self.steps = 0
        self.updates = 0
        self._losses: dict[str, list[float]] = {}

    def _side_buffer(self, on: bool, size_key: str, seed: int) -> ReplayBuffer | None:
        """A buffer besides the replay buffer, of ``config.<size_key>`` transitions (0: as many
        as the replay buffer), or None when ``on`` is false."""
        if not on:
            return None
        size = int(getattr(self.config, size_key, 0)) or self.config.buffer_size
        return ReplayBuffer(size, self.obs_dim, self.act_dim, seed, str(self.device))

    # -- to implement ---------------------------------------------------------------------
    def _build(self) -> None:
        raise NotImplementedError

    def update(self, batch: Batch) -> dict[str, float]:
        raise NotImplementedError

    def _modules(self) -> dict[str, Any]:
        """Every module and optimiser whose state is training state."""
        raise NotImplementedError

    # -- acting ---------------------------------------------------------------------------
    def _make_noise(self) -> Any:
        c = self.config
        if c.noise == "ou":
            return OrnsteinUhlenbeckNoise(self.act_dim, self.rng, c.noise_theta, c.noise_sigma)
        if c.noise == "gaussian":
            return GaussianNoise(self.act_dim, self.rng, c.noise_sigma)
        if c.noise == "none":
            return None
        raise ValueError(f"unknown noise {c.noise!r}; known: ou, gaussian, none")

    @property
    def policy_network(self) -> nn.Module:
        """The network of the deterministic policy: the weight average if one is kept."""
        return self.actor if self.actor_average is None else self.actor_average

    @torch.inference_mode()
    def _policy_action(self, obs: np.ndarray, network: nn.Module | None = None) -> np.ndarray:
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device).unsqueeze(0)
        network = self.policy_network if network is None else network
        return network(x)[0].cpu().numpy()

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """An action in [-1, 1]^act_dim: the policy's, plus exploration noise if ``explore``."""
        action = self._explore_action(obs) if explore else self._policy_action(obs)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def _explore_action(self, obs: np.ndarray) -> np.ndarray:
        if self.steps < self.config.random_steps:  # warm-up: uniform actions fill the buffer
            return self.rng.uniform(-1.0, 1.0, self.act_dim)
        action = self._policy_action(obs, self.actor)  # the live actor explores
        if self.noise is not None:
            action = action + self.noise()
        return action

    @torch.inference_mode()
    def diagnostics(self, first_obs: np.ndarray, obs: np.ndarray) -> dict[str, float]:
        """How the deterministic policy and its critic stand, read on the observations of
        played episodes (``first_obs``: each episode's first, ``obs``: every one seen):

        * ``q_first``: the critic's mean value of ``(s_0, μ(s_0))``, what it expects an
          episode to return (TD3 and SAC: the smaller twin, the value they bootstrap from;
          absent for an agent without a critic);
        * ``saturated``: the share of action entries with ``|a| ≥ 0.99`` (where ``tanh`` has
          almost no gradient left and clipped noise explores nothing);
        * ``preact_abs``: the mean ``|u|`` of the activation before the ``tanh``.

        Set against the returns the episodes realised, ``q_first`` shows a critic that
        overestimates before the policy collapses."""
        net = self.policy_network
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device)
        if x.ndim != 2 or x.shape[1] != self.obs_dim or len(x) == 0:
            raise ValueError(f"obs must be (n >= 1, {self.obs_dim}), got {tuple(x.shape)}")
        u = net.preactivation(x)
        out = {
            "saturated": float((torch.tanh(u).abs() >= 0.99).float().mean()),
            "preact_abs": float(u.abs().mean()),
        }
        critic = getattr(self, "critic", None)
        if critic is not None:
            x0 = torch.as_tensor(np.asarray(first_obs, dtype=np.float32), device=self.device)
            if x0.ndim != 2 or x0.shape[1] != self.obs_dim or len(x0) == 0:
                raise ValueError(
                    f"first_obs must be (n >= 1, {self.obs_dim}), got {tuple(x0.shape)}"
                )
            a0 = net(x0)
            q = critic.min(x0, a0) if isinstance(critic, TwinQ) else critic(x0, a0)
            out["q_first"] = float(q.mean())
        return out

    def policy(self) -> Callable[[np.ndarray], np.ndarray]:
        """The deterministic policy, as a function of one observation."""
        return lambda obs: self.act(obs, explore=False)

    def start_episode(self, episode: int, episodes: int) -> None:
        self._episode_start = True
        if self.lr_end != 1.0:
            scale = linear_decay(episode, episodes, 1.0, self.lr_end)
            modules = self._modules()
            for name, lrs in self._base_lrs.items():
                for group, lr in zip(modules[name].param_groups, lrs, strict=True):
                    group["lr"] = lr * scale
        if self.noise is not None:
            c = self.config
            self.noise.scale = linear_decay(episode, episodes, c.noise_start, c.noise_end)
            self.noise.reset()

    # -- learning -------------------------------------------------------------------------
    def observe(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
    ) -> None:
        """Store one transition (with ``n_step`` > 1: the n-step transitions it completes) and
        run the updates that are due."""
        if self.n_step_queue is None:
            self.store(obs, action, reward, next_obs, terminated)
        else:
            for transition in self.n_step_queue.push((obs, action, reward, next_obs, terminated)):
                self.buffer.add(*transition)
        if self._episode_start and self.starts is not None:
            self.starts.add(obs, action, reward, next_obs, terminated)
        self._episode_start = False
        self.steps += 1
        c = self.config
        if (
            len(self.buffer) >= max(c.learning_starts, c.batch_size)
            and self.steps % c.train_freq == 0
        ):
            for _ in range(c.gradient_steps):
                losses = self.update(self.sample_batch())
                self.updates += 1
                if self.actor_average is not None:
                    soft_update(self.actor_average, self.actor, self.policy_average)
                for k, v in losses.items():
                    self._losses.setdefault(k, []).append(v)

    def sample_batch(self) -> Batch:
        """An update's batch: ``batch_size`` transitions from the buffer, of which the fraction
        ``start_fraction`` (rounded) from the episodes' first transitions once there are any."""
        c = self.config
        first = round(self.start_fraction * c.batch_size)
        if self.starts is None or len(self.starts) == 0 or first == 0:
            return self.buffer.sample(c.batch_size)
        rest = self.buffer.sample(c.batch_size - first)
        starts = self.starts.sample(first)
        return Batch(*(torch.cat(pair) for pair in zip(rest, starts, strict=True)))

    def store(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
    ) -> None:
        """Store a transition that was not experienced (e.g. a relabeled copy): no step is
        counted and no update is run for it."""
        self.buffer.add(obs, action, reward, next_obs, terminated)

    def store_episode(
        self, episode: list[tuple[np.ndarray, np.ndarray, float, np.ndarray, bool]]
    ) -> None:
        """Store a whole episode that was not experienced (a relabeled copy), its transitions
        in order: each as it is (``n_step`` 1) or as its n-step transition."""
        if self.n_step_queue is None:
            for transition in episode:
                self.store(*transition)
            return
        for transition in n_step_transitions(episode, self.n_step, float(self.config.gamma)):
            self.buffer.add(*transition)

    def end_episode(self) -> None:
        """The episode observed since ``start_episode`` is over: store what ``observe`` still
        holds back (the last steps of an episode cut by its time limit, with ``n_step`` > 1).
        The training loop calls it after every episode, before any checkpoint."""
        if self.n_step_queue is not None:
            for transition in self.n_step_queue.flush():
                self.buffer.add(*transition)

    def bounded(self, target: torch.Tensor) -> torch.Tensor:
        """The critic's TD target clipped to ``config.value_bounds`` (unchanged when unset)."""
        bounds = getattr(self.config, "value_bounds", ())
        return target if not bounds else target.clamp(bounds[0], bounds[1])

    def bootstrap_discount(self, batch: Batch) -> float | torch.Tensor:
        """The discount of each transition's bootstrapped value: γ, or γ^k for an n-step
        transition of horizon k. (With ``n_step`` 1 the float γ, so the one-step targets are
        computed exactly as they always were.)"""
        gamma = float(self.config.gamma)
        return gamma if self.n_step_queue is None else gamma**batch.horizons

    def store_demonstration(self, obs: np.ndarray, action: np.ndarray) -> None:
        """Store an action known to reach the goal written in ``obs`` (the achieved-goal copy
        of a relabeled episode), for the actor's imitation term; nothing else learns from it."""
        if self.demonstrations is None:
            raise RuntimeError("this agent keeps no demonstrations: set hindsight_bc > 0")
        self.demonstrations.add(obs, action, 0.0, obs, True)

    def store_outcome(
        self, obs: np.ndarray, action: np.ndarray, achieved: float, goal_index: int
    ) -> None:
        """Store a step of a real episode that achieved the goal ``achieved``, for the outcome
        model; ``goal_index``: the observation entry that holds the desired goal."""
        if self.outcomes is None:
            raise RuntimeError("this agent keeps no outcomes: set outcome_steer > 0")
        if not 0 <= goal_index < self.obs_dim:
            raise ValueError(f"goal_index {goal_index} is outside the observation's {self.obs_dim}")
        if self.outcome_goal_index is None:
            self.outcome_goal_index = int(goal_index)
        elif goal_index != self.outcome_goal_index:
            raise ValueError(
                f"goal_index {goal_index} differs from the one stored before "
                f"({self.outcome_goal_index})"
            )
        if not math.isfinite(achieved):
            raise ValueError(f"the achieved goal must be finite, got {achieved}")
        self.outcomes.add(obs, action, float(achieved), obs, True)

    def with_hindsight_terms(self, actor_loss: torch.Tensor) -> torch.Tensor:
        """``actor_loss`` plus :meth:`imitation_loss` (``hindsight_bc``) and
        :meth:`steering_loss` (``outcome_steer``) where there are."""
        for term in (self.imitation_loss(), self.steering_loss()):
            if term is not None:
                actor_loss = actor_loss + term
        return actor_loss

    def steering_loss(self) -> torch.Tensor | None:
        """One step of the outcome model's regression on a batch of labelled steps, then
        ``outcome_steer`` times its steering loss for the actor's action on the same
        observations (the model frozen for it), counted only where that action is within
        ``outcome_radius`` (max-norm) of the one taken when ``outcome_radius`` > 0. None while
        there are fewer than a batch of labelled steps, or (the fit still runs) fewer than
        ``outcome_starts``. Logged as ``outcome_loss`` and ``steering_loss``."""
        store, model, c = self.outcomes, self.outcome_model, self.config
        if store is None or model is None or len(store) < c.batch_size:
            return None
        batch = store.sample(c.batch_size)
        achieved = batch.rewards.reshape(-1)
        fit = model.loss(batch.obs, batch.actions, achieved)
        descend(self.outcome_opt, fit)
        self._losses.setdefault("outcome_loss", []).append(float(fit.detach()))
        if len(store) < c.outcome_starts:  # the model is fitted, not yet trusted
            return None
        model.requires_grad_(False)
        desired = batch.obs[:, self.outcome_goal_index]
        scale = achieved.var().clamp_min(1e-6).detach()
        action = self.actor(batch.obs)
        near = None
        if c.outcome_radius > 0.0:  # only where the model was fitted: near the taken action
            distance = (action.detach() - batch.actions).abs().amax(dim=-1)
            near = (distance <= c.outcome_radius).to(action.dtype)
        steer = model.steering_loss(batch.obs, action, desired, scale, near)
        model.requires_grad_(True)
        self._losses.setdefault("steering_loss", []).append(float(steer.detach()))
        return self.outcome_steer * steer

    def imitation_loss(self) -> torch.Tensor | None:
        """``hindsight_bc · mean ‖μ(s) − a‖²`` over a batch of demonstrations (logged as
        ``imitation_loss``), or None while there is none or fewer than a batch."""
        demos, c = self.demonstrations, self.config
        if demos is None or len(demos) < c.batch_size:
            return None
        batch = demos.sample(c.batch_size)
        loss = mse_loss(self.actor(batch.obs), batch.actions)
        self._losses.setdefault("imitation_loss", []).append(float(loss.detach()))
        return self.hindsight_bc * loss

    def pop_losses(self) -> dict[str, float]:
        """Mean of each loss since the last call (for the per-episode log)."""
        out = {k: float(np.mean(v)) for k, v in self._losses.items() if v}
        self._losses = {}
        return out

    # -- state ----------------------------------------------------------------------------
    def policy_state(self) -> dict[str, Any]:
        """What it takes to act: the policy's weights (the average, if kept), shapes and config."""
        weights = self.policy_network.state_dict()
        return {
            "algo": self.algo,
            "obs_dim": self.obs_dim,
            "act_dim": self.act_dim,
            "config": json.dumps(dataclasses.asdict(self.config)),
            "actor": {k: v.detach().cpu() for k, v in weights.items()},
        }

    def load_policy_state(self, state: dict[str, Any]) -> None:
        if (state["obs_dim"], state["act_dim"]) != (self.obs_dim, self.act_dim):
            raise ValueError(
                f"policy is for obs {state['obs_dim']} / act {state['act_dim']}, "
                f"this agent has {self.obs_dim} / {self.act_dim}"
            )
        # A policy loaded to act: the live actor and the average both hold it. A training
        # checkpoint then restores each of them separately (``load_state_dict``).
        self.actor.load_state_dict(state["actor"])
        if self.actor_average is not None:
            self.actor_average.load_state_dict(state["actor"])

    def _all_modules(self) -> dict[str, Any]:
        modules = self._modules()
        if self.actor_average is not None:
            modules["actor_average"] = self.actor_average
        if self.outcome_model is not None:
            modules |= {"outcome_model": self.outcome_model, "outcome_opt": self.outcome_opt}
        return modules

    def state_dict(self) -> dict[str, Any]:
        if self.n_step_queue is not None and len(self.n_step_queue):
            raise RuntimeError(
                "an episode's n-step transitions are still pending: call end_episode() before "
                "taking a checkpoint"
            )
        noise_x = getattr(self.noise, "x", None)
        return {
            **self.policy_state(),
            "modules": {k: m.state_dict() for k, m in self._all_modules().items()},
            "buffer": self.buffer.state_dict(),
            **(
                {}
                if self.demonstrations is None
                else {"demonstrations": self.demonstrations.state_dict()}
            ),
            **({} if self.starts is None else {"starts": self.starts.state_dict()}),
            **(
                {}
                if self.outcomes is None
                else {
                    "outcomes": self.outcomes.state_dict(),
                    "outcome_goal_index": -1
                    if self.outcome_goal_index is None
                    else self.outcome_goal_index,
                }
            ),
            "rng": json.dumps(self.rng.bit_generator.state),
            "generator": self.generator.get_state(),
            "noise_x": None if noise_x is None else torch.from_numpy(noise_x.copy()),
            "steps": self.steps,
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state.get("algo") != self.algo:
            raise ValueError(f"checkpoint is for {state.get('algo')!r}, not {self.algo!r}")
        self.load_policy_state(state)
        modules = self._all_modules()
        if set(state["modules"]) != set(modules):
            raise ValueError(f"checkpoint modules {sorted(state['modules'])} != {sorted(modules)}")
        for k, m in modules.items():
            m.load_state_dict(state["modules"][k])
        self.buffer.load_state_dict(state["buffer"])
        if (self.demonstrations is None) != ("demonstrations" not in state):
            raise ValueError(
                "checkpoint and agent disagree on hindsight demonstrations (hindsight_bc)"
            )
        if self.demonstrations is not None:
            self.demonstrations.load_state_dict(state["demonstrations"])
        if (self.starts is None) != ("starts" not in state):
            raise ValueError("checkpoint and agent disagree on episode starts (start_fraction)")
        if self.starts is not None:
            self.starts.load_state_dict(state["starts"])
        if (self.outcomes is None) != ("outcomes" not in state):
            raise ValueError("checkpoint and agent disagree on outcome steering (outcome_steer)")
        if self.outcomes is not None:
            self.outcomes.load_state_dict(state["outcomes"])
            index = int(state["outcome_goal_index"])
            self.outcome_goal_index = None if index < 0 else index
        self.rng.bit_generator.state = json.loads(state["rng"])
        self.generator.set_state(state["generator"])
        if state["noise_x"] is not None and self.noise is not None:
            self.noise.x = state["noise_x"].numpy().astype(np.float64)
        self.steps, self.updates = int(state["steps"]), int(state["updates"])
