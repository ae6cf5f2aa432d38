"""The dynamics models of chapter 6: Vanilla DM, Bilinear CDM and L2CDM.

One architecture (thesis Fig. 6.1): the *knowledge model* ``f = f2(f1(s), z)`` and the
*parameter model* ``g(s) = z``, with a projection head ``p(z) = h`` used only by the
contrastive loss. ``s`` is the ball's current and previous states (``history`` × (x, y, vx, vy),
current first); the model predicts the state change ``s(t+1) − s(t)``. Inputs and outputs are
standardised with statistics of the training data, stored in the model so a checkpoint is
self-contained.

=============== ======================================== ===================
part            layers (ReLU between)                    thesis
=============== ======================================== ===================
f1              in → 256 → 128 → 64                      f1 [256, 128] → 64
g               in → 256 → 128 → 32                      g [256, 128] → 32
f2              (64 + 32) → 128 → 64 → 4                 f2 [128, 64] → Δs
p               32 → 64 → 32 → 16                        p [64, 32] → 16
=============== ======================================== ===================

The variants differ only in training: Vanilla DM uses the MSE alone, the CDMs add InfoNCE with
the bilinear or negative-squared-L2 similarity.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass

import torch
from torch import nn

__all__ = ["VARIANTS", "DynamicsModel", "ModelConfig", "mlp"]

# name → similarity of the contrastive loss (None: no contrastive loss)
VARIANTS: dict[str, str | None] = {"dm": None, "bilinear-cdm": "bilinear", "l2cdm": "l2"}


def mlp(sizes: list[int]) -> nn.Sequential:
    """Linear layers of the given sizes with ReLU between them (none after the last)."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(itertools.pairwise(sizes)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


@dataclass(frozen=True)
class ModelConfig:
    history: int = 2  # states in the input: the current one and history − 1 previous ones
    state_dim: int = 4
    f1_hidden: tuple[int, ...] = (256, 128)
    f1_out: int = 64
    g_hidden: tuple[int, ...] = (256, 128)
    z_dim: int = 32
    f2_hidden: tuple[int, ...] = (128, 64)
    p_hidden: tuple[int, ...] = (64, 32)
    h_dim: int = 16

    @property
    def in_dim(self) -> int:
        return self.history * self.state_dim


class DynamicsModel(nn.Module):
    """Knowledge model f, parameter model g and projection head p, with normalisation."""

    def __init__(self, config: ModelConfig = ModelConfig()) -> None:
        super().__init__()
        self.config = config
        c = config
        self.f1 = mlp([c.in_dim, *c.f1_hidden, c.f1_out])
        self.g = mlp([c.in_dim, *c.g_hidden, c.z_dim])
        self.f2 = mlp([c.f1_out + c.z_dim, *c.f2_hidden, c.state_dim])
        self.p = mlp([c.z_dim, *c.p_hidden, c.h_dim])
        for name, dim in (("in", c.in_dim), ("out", c.state_dim)):
            self.register_buffer(f"{name}_mean", torch.zeros(dim, dtype=torch.float64))
            self.register_buffer(f"{name}_std", torch.ones(dim, dtype=torch.float64))

    def set_normalisation(self, inputs: torch.Tensor, deltas: torch.Tensor) -> None:
        """Standardise with the statistics of the training inputs and state changes."""
        for name, x in (("in", inputs), ("out", deltas)):
            getattr(self, f"{name}_mean").copy_(x.mean(0))
            getattr(self, f"{name}_std").copy_(x.std(0).clamp_min(1e-6))

    def normalise_inputs(self, inputs: torch.Tensor) -> torch.Tensor:
        return ((inputs.double() - self.in_mean) / self.in_std).float()

    def forward_normalised(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(normalised Δs prediction, z) for normalised inputs ``x``."""
        z = self.g(x)
        return self.f2(torch.cat([self.f1(x), z], dim=1)), z

    def latent(self, inputs: torch.Tensor) -> torch.Tensor:
        """z for raw inputs (B, history·4)."""
        return self.g(self.normalise_inputs(inputs))

    def predict_delta(self, inputs: torch.Tensor) -> torch.Tensor:
        """s(t+1) − s(t) in px and px/s (float64) for raw inputs (B, history·4)."""
        out, _ = self.forward_normalised(self.normalise_inputs(inputs))
        return out.double() * self.out_std + self.out_mean

    def config_dict(self) -> dict:
        return asdict(self.config)
