"""What every off-policy agent shares: acting with exploration, storing, updating, checkpoints.

An agent sees vectors, never tennis: ``act(obs)``, ``observe(obs, action, reward, next_obs,
terminated)`` (which stores the transition and runs the updates it is due), ``start_episode``
(which resets and decays the exploration noise) and ``state_dict`` / ``load_state_dict`` (the
whole training state, tensors and plain values only, so ``torch.load(weights_only=True)`` can
read it back). Subclasses build their networks and implement ``update(batch)``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from tennis2d.validation import field_names, refuse_unknown
from tennis2d_lab.agents.buffer import Batch, ReplayBuffer
from tennis2d_lab.agents.networks import TwinQ
from tennis2d_lab.agents.noise import ActionNoiseConfig, linear_decay, make_noise

__all__ = [
    "ARCHIVED_OPTIONS", "OffPolicyAgent", "OffPolicyConfig", "adam", "config_from_dict", "descend",
    "resolve_device", "saved_config", "soft_update",
]  # fmt: skip


def resolve_device(device: str = "auto") -> torch.device:
    """``auto``: the GPU when one is present, else the CPU."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


# Options of the agents' configs that were measured, found wanting and removed
# (docs/ARCHIVED.md), each with its value that meant "off". A saved config (a checkpoint's)
# holding one at that value is read without it; one that used it is refused, naming it.
ARCHIVED_OPTIONS: dict[str, Any] = {
    "critic_hidden": [], "policy_average": 0.0, "hindsight_bc": 0.0, "demonstrations_size": 0,
    "outcome_steer": 0.0, "outcomes_size": 0, "outcome_starts": 0, "outcome_radius": 0.0,
    "outcome_steps": "all", "start_fraction": 0.0, "starts_size": 0, "lr_end": 1.0,
    "critic_layer_norm": False, "critic_dense": False, "critic_bins": 0,
    "critic_value_range": [-0.5, 1.5], "critic_bin_sigma": 0.75, "n_step": 1,
    "std_max_end": 0.0,
}  # fmt: skip


def saved_config(cls: type, values: dict[str, Any]) -> dict[str, Any]:
    """An agent config of class ``cls`` as a checkpoint saved it, less the archived options it
    left off and the fields an older ``cls`` carried without using (``cls.unused_saved``);
    ``ValueError`` naming any archived option it used."""
    used = sorted(
        k for k, off in ARCHIVED_OPTIONS.items()
        if k in values and _plain(values[k]) != _plain(off)
    )  # fmt: skip
    if used:
        raise ValueError(
            f"this agent was trained with archived option(s) {used} (docs/ARCHIVED.md): load "
            "it with the tennis2d commit that ARCHIVED.md names"
        )
    dropped = set(ARCHIVED_OPTIONS) | set(getattr(cls, "unused_saved", ()))
    return {k: v for k, v in values.items() if k not in dropped}


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple | list) else value


def config_from_dict(cls: type, values: dict[str, Any] | None) -> Any:
    """Build a config dataclass, refusing keys it does not have (a typo must not pass silently)."""
    values = dict(values or {})
    refuse_unknown(values, field_names(cls), f"{cls.__name__} key(s)")
    if "hidden" in values:
        values["hidden"] = tuple(int(h) for h in values["hidden"])
    if "value_bounds" in values:
        values["value_bounds"] = tuple(float(v) for v in values["value_bounds"])
    return cls(**values)


@dataclass
class OffPolicyConfig:
    """What every off-policy learner here is configured by; the defaults are the thesis's DDPG
    settings (§4.2.2). Where the thesis is silent (the warm-up, the bounds), docs/design.md says
    whose choice each default is."""

    hidden: tuple[int, ...] = (512, 256, 128)  # the actor's and the critic's hidden layers
    gamma: float = 1.0  # episodes are short and end on landing: no discount
    tau: float = 0.01  # 0.001 in the rally
    buffer_size: int = 10_000  # transitions the replay buffer holds
    actor_lr: float = 1e-4  # Adam
    critic_lr: float = 1e-4  # Adam
    batch_size: int = 128  # transitions per update
    learning_starts: int = 128  # transitions stored before the first update
    random_steps: int = 1000  # first steps taken with uniform random actions (thesis: silent)
    train_freq: int = 1  # environment steps between updates
    gradient_steps: int = 1  # updates each time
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
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator(self.device).manual_seed(seed + 1)
        self.buffer = ReplayBuffer(config.buffer_size, obs_dim, act_dim, seed + 2, str(self.device))
        # Added exploration noise, for the learners whose config has it (SAC's policy explores
        # by itself).
        self.noise = (
            make_noise(config, act_dim, self.rng) if isinstance(config, ActionNoiseConfig) else None
        )
        self.steps = 0
        self.updates = 0
        self._losses: dict[str, list[float]] = {}

    # -- to implement ---------------------------------------------------------------------
    def _build(self) -> None:
        raise NotImplementedError

    def update(self, batch: Batch) -> dict[str, float]:
        raise NotImplementedError

    def _modules(self) -> dict[str, Any]:
        """Every module and optimiser whose state is training state."""
        raise NotImplementedError

    # -- acting ---------------------------------------------------------------------------
    @torch.inference_mode()
    def _policy_action(self, obs: np.ndarray) -> np.ndarray:
        x = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=self.device).unsqueeze(0)
        return self.actor(x)[0].cpu().numpy()

    def act(self, obs: np.ndarray, explore: bool = True) -> np.ndarray:
        """An action in [-1, 1]^act_dim: the policy's, plus exploration noise if ``explore``."""
        action = self._explore_action(obs) if explore else self._policy_action(obs)
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    def _explore_action(self, obs: np.ndarray) -> np.ndarray:
        if self.steps < self.config.random_steps:  # warm-up: uniform actions fill the buffer
            return self.rng.uniform(-1.0, 1.0, self.act_dim)
        action = self._policy_action(obs)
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
        net = self.actor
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
        """Decay the exploration noise to this episode's scale and reset its process."""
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
        """Store one transition and run the updates that are due."""
        self.store(obs, action, reward, next_obs, terminated)
        self.steps += 1
        c = self.config
        if (
            len(self.buffer) >= max(c.learning_starts, c.batch_size)
            and self.steps % c.train_freq == 0
        ):
            for _ in range(c.gradient_steps):
                losses = self.update(self.buffer.sample(c.batch_size))
                self.updates += 1
                for k, v in losses.items():
                    self._losses.setdefault(k, []).append(v)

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

    def bounded(self, target: torch.Tensor) -> torch.Tensor:
        """The critic's TD target clipped to ``config.value_bounds`` (unchanged when unset)."""
        bounds = self.config.value_bounds
        return target if not bounds else target.clamp(bounds[0], bounds[1])

    def pop_losses(self) -> dict[str, float]:
        """Mean of each loss since the last call (for the per-episode log)."""
        out = {k: float(np.mean(v)) for k, v in self._losses.items() if v}
        self._losses = {}
        return out

    # -- state ----------------------------------------------------------------------------
    def policy_state(self) -> dict[str, Any]:
        """What it takes to act: the policy's weights, shapes and config."""
        weights = self.actor.state_dict()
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
        self.actor.load_state_dict(state["actor"])

    def state_dict(self) -> dict[str, Any]:
        noise_x = getattr(self.noise, "x", None)
        return {
            **self.policy_state(),
            "modules": {k: m.state_dict() for k, m in self._modules().items()},
            "buffer": self.buffer.state_dict(),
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
        modules = self._modules()
        if set(state["modules"]) != set(modules):
            raise ValueError(f"checkpoint modules {sorted(state['modules'])} != {sorted(modules)}")
        for k, m in modules.items():
            m.load_state_dict(state["modules"][k])
        for kept in ("demonstrations", "starts", "outcomes"):  # side buffers of archived options
            if kept in state:
                raise ValueError(
                    f"checkpoint holds {kept!r} of an archived option (docs/ARCHIVED.md)"
                )
        self.buffer.load_state_dict(state["buffer"])
        self.rng.bit_generator.state = json.loads(state["rng"])
        self.generator.set_state(state["generator"])
        if state["noise_x"] is not None and self.noise is not None:
            self.noise.x = state["noise_x"].numpy().astype(np.float64)
        self.steps, self.updates = int(state["steps"]), int(state["updates"])
