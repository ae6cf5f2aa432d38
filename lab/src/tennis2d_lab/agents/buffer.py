"""A fixed-size replay buffer of transitions, kept as preallocated torch tensors.

Storing tensors (not NumPy arrays converted per batch) makes a sample one ``index_select`` per
field; the buffer's own ``torch.Generator`` draws the indices, so sampling is reproducible and
its state travels with a checkpoint.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch

__all__ = ["Batch", "ReplayBuffer"]


class Batch(NamedTuple):
    obs: torch.Tensor  # (B, obs_dim)
    actions: torch.Tensor  # (B, act_dim)
    rewards: torch.Tensor  # (B,)
    next_obs: torch.Tensor  # (B, obs_dim)
    dones: torch.Tensor  # (B,) 1.0 where the episode terminated (not truncated)


class ReplayBuffer:
    """A ring buffer of ``capacity`` transitions; the oldest is overwritten first."""

    def __init__(
        self, capacity: int, obs_dim: int, act_dim: int, seed: int = 0, device: str = "cpu"
    ) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        self.capacity, self.obs_dim, self.act_dim = int(capacity), int(obs_dim), int(act_dim)
        self.device = torch.device(device)
        # Rows are written on the CPU (one small copy per step) and moved per batch when a GPU
        # is in use: host-to-device copies of a batch are cheaper than one per transition.
        self.obs = torch.zeros(capacity, obs_dim)
        self.actions = torch.zeros(capacity, act_dim)
        self.rewards = torch.zeros(capacity)
        self.next_obs = torch.zeros(capacity, obs_dim)
        self.dones = torch.zeros(capacity)
        self.pos = 0
        self.size = 0
        self.generator = torch.Generator().manual_seed(int(seed))

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
    ) -> None:
        i = self.pos
        self.obs[i] = torch.from_numpy(np.asarray(obs, dtype=np.float32))
        self.actions[i] = torch.from_numpy(np.asarray(action, dtype=np.float32))
        self.rewards[i] = float(reward)
        self.next_obs[i] = torch.from_numpy(np.asarray(next_obs, dtype=np.float32))
        self.dones[i] = float(terminated)
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int) -> Batch:
        if self.size == 0:
            raise RuntimeError("cannot sample from an empty replay buffer")
        idx = torch.randint(self.size, (batch_size,), generator=self.generator)
        fields = (self.obs, self.actions, self.rewards, self.next_obs, self.dones)
        batch = Batch(*(f.index_select(0, idx) for f in fields))
        if self.device.type != "cpu":
            batch = Batch(*(t.to(self.device, non_blocking=True) for t in batch))
        return batch

    # -- checkpointing: tensors and ints only, so torch.load(weights_only=True) reads it ----
    def state_dict(self) -> dict[str, Any]:
        n = self.size
        return {
            "capacity": self.capacity,
            "pos": self.pos,
            "size": n,
            "obs": self.obs[:n].clone(),
            "actions": self.actions[:n].clone(),
            "rewards": self.rewards[:n].clone(),
            "next_obs": self.next_obs[:n].clone(),
            "dones": self.dones[:n].clone(),
            "generator": self.generator.get_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if int(state["capacity"]) != self.capacity:
            raise ValueError(
                f"checkpoint buffer capacity {state['capacity']} != configured {self.capacity}"
            )
        n = int(state["size"])
        # Checkpoints written while n-step returns existed (docs/ARCHIVED.md) keep each
        # transition's horizon: all one-step ones are ordinary transitions.
        horizons = state.get("horizons")
        if horizons is not None and bool((horizons != 1).any()):
            raise ValueError(
                "checkpoint buffer holds n-step transitions: n-step returns are archived "
                "(docs/ARCHIVED.md)"
            )
        for name in ("obs", "actions", "rewards", "next_obs", "dones"):
            src, dst = state[name], getattr(self, name)
            if src.shape[1:] != dst.shape[1:] or src.shape[0] != n:
                raise ValueError(f"checkpoint buffer field {name!r} has shape {tuple(src.shape)}")
            dst[:n] = src
        self.size, self.pos = n, int(state["pos"])
        self.generator.set_state(state["generator"])
