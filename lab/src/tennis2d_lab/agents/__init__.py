"""Off-policy agents that see vectors, not tennis: DDPG (the thesis's published settings), the
thesis's DDPG as its author ran it (``thesis_ddpg``), TD3 and SAC."""

from __future__ import annotations

from typing import Any

from tennis2d_lab.agents.base import OffPolicyAgent
from tennis2d_lab.agents.ddpg import DDPG, DDPGConfig
from tennis2d_lab.agents.sac import SAC, SACConfig
from tennis2d_lab.agents.td3 import TD3, TD3Config
from tennis2d_lab.agents.thesis_ddpg import ThesisDDPG, ThesisDDPGConfig

__all__ = [
    "ALGOS",
    "DDPG",
    "SAC",
    "TD3",
    "DDPGConfig",
    "OffPolicyAgent",
    "SACConfig",
    "TD3Config",
    "ThesisDDPG",
    "ThesisDDPGConfig",
    "make_agent",
]

ALGOS: dict[str, type[OffPolicyAgent]] = {
    "ddpg": DDPG, "td3": TD3, "sac": SAC, "thesis_ddpg": ThesisDDPG,
}  # fmt: skip


def make_agent(
    algo: str, obs_dim: int, act_dim: int, config: Any = None, seed: int = 0, device: str = "auto"
) -> OffPolicyAgent:
    """An agent by name (``ddpg``, ``td3``, ``sac``) with a config dataclass or dict."""
    try:
        cls = ALGOS[algo]
    except KeyError:
        raise ValueError(f"unknown algo {algo!r}; known: {sorted(ALGOS)}") from None
    return cls(obs_dim, act_dim, config, seed=seed, device=device)
