"""Exploration noise: Ornstein–Uhlenbeck (the thesis's DDPG) and Gaussian, with a decaying scale.

Each process draws from its own ``numpy.random.Generator`` so that runs are reproducible and the
state can be checkpointed; ``scale`` multiplies the noise and is set per episode by
:func:`linear_decay` (the thesis: "the later episode has smaller exploration noise").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "ActionNoiseConfig", "GaussianNoise", "OrnsteinUhlenbeckNoise", "linear_decay", "make_noise",
]  # fmt: skip


@dataclass
class ActionNoiseConfig:
    """The exploration noise added to a deterministic policy's action (DDPG, TD3)."""

    noise: str = "ou"  # ou | gaussian | none
    noise_sigma: float = 0.5  # the thesis does not give it; 0.2 found no reward in 200 episodes
    noise_theta: float = 0.15  # the OU process's pull to 0 per step
    noise_start: float = 1.0  # noise scale at the first episode ...
    noise_end: float = 0.1  # ... falling linearly to this at the last


def make_noise(config: ActionNoiseConfig, dim: int, rng: np.random.Generator) -> Any:
    """The process ``config`` names (None for ``none``), drawing from ``rng``."""
    if config.noise == "ou":
        return OrnsteinUhlenbeckNoise(dim, rng, config.noise_theta, config.noise_sigma)
    if config.noise == "gaussian":
        return GaussianNoise(dim, rng, config.noise_sigma)
    if config.noise == "none":
        return None
    raise ValueError(f"unknown noise {config.noise!r}; known: ou, gaussian, none")


def linear_decay(episode: int, episodes: int, start: float, end: float) -> float:
    """``start`` at episode 0 falling linearly to ``end`` at the last episode."""
    if episodes <= 1:
        return end
    frac = min(max(episode / (episodes - 1), 0.0), 1.0)
    return start + (end - start) * frac


class OrnsteinUhlenbeckNoise:
    """Temporally correlated noise ``dx = θ(μ − x)dt + σ√dt N(0, 1)``, reset every episode."""

    def __init__(
        self,
        dim: int,
        rng: np.random.Generator,
        theta: float = 0.15,
        sigma: float = 0.2,
        dt: float = 1.0,
    ) -> None:
        if theta < 0 or sigma < 0 or dt <= 0:
            raise ValueError(f"need theta >= 0, sigma >= 0, dt > 0; got {theta}, {sigma}, {dt}")
        self.dim, self.rng = dim, rng
        self.theta, self.sigma, self.dt = theta, sigma, dt
        self.scale = 1.0
        self.x = np.zeros(dim)

    def reset(self) -> None:
        self.x = np.zeros(self.dim)

    def __call__(self) -> np.ndarray:
        dx = self.theta * -self.x * self.dt
        dx += self.sigma * np.sqrt(self.dt) * self.rng.standard_normal(self.dim)
        self.x = self.x + dx
        return self.scale * self.x


class GaussianNoise:
    """Independent ``N(0, σ²)`` noise per step (TD3's exploration)."""

    def __init__(self, dim: int, rng: np.random.Generator, sigma: float = 0.1) -> None:
        if sigma < 0:
            raise ValueError(f"sigma must be >= 0, got {sigma}")
        self.dim, self.rng, self.sigma = dim, rng, sigma
        self.scale = 1.0

    def reset(self) -> None:
        pass

    def __call__(self) -> np.ndarray:
        return self.scale * self.sigma * self.rng.standard_normal(self.dim)
