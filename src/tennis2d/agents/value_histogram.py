"""A critic's value as a histogram over fixed bins, learnt by classification (HL-Gauss).

Beyond the thesis. A regression critic fits ``Q(s, a)`` to its targets by squared error; a
histogram critic outputs one logit per bin of a fixed support ``[low, high]`` and is trained by
cross-entropy against the target spread over the bins as a Gaussian of standard deviation
``sigma_ratio`` bin widths (the "histogram loss with Gaussian smoothing" of Imani & White,
2018, which Farebrother et al., 2024, "Stop Regressing", found to train sharper value functions
than regression, with ``sigma_ratio`` 0.75). Its value is the mean of the histogram, so an
actor differentiates it as it would a regression critic's.

Targets outside the support count as its nearest edge: choose a support that holds every
return the task can pay (our single-agent tasks pay at most 1, once), with a margin for SAC's
entropy term.
"""

from __future__ import annotations

import math

import torch
from torch import nn

__all__ = ["ValueHistogram"]


class ValueHistogram(nn.Module):
    """``bins`` equal bins on ``[low, high]``: the value of a histogram's logits
    (:meth:`mean`) and the cross-entropy of logits against scalar targets (:meth:`loss`)."""

    def __init__(self, low: float, high: float, bins: int, sigma_ratio: float = 0.75) -> None:
        super().__init__()
        check_histogram(low, high, bins, sigma_ratio)
        self.low, self.high, self.bins = float(low), float(high), int(bins)
        self.sigma = float(sigma_ratio) * (self.high - self.low) / self.bins
        edges = torch.linspace(self.low, self.high, self.bins + 1)
        # Not persistent: they follow from the config, and checkpoints keep only weights.
        self.register_buffer("edges", edges, persistent=False)
        self.register_buffer("centres", (edges[:-1] + edges[1:]) / 2, persistent=False)

    def mean(self, logits: torch.Tensor) -> torch.Tensor:
        """The value of each histogram: ``Σ softmax(logits) · centre``, over the last axis."""
        return (torch.softmax(logits, dim=-1) * self.centres).sum(-1)

    def target_probabilities(self, target: torch.Tensor) -> torch.Tensor:
        """Each target's Gaussian (std ``sigma``) integrated over every bin, renormalised to
        the support: shape ``target.shape + (bins,)``."""
        y = target.clamp(self.low, self.high).unsqueeze(-1)
        cdf = torch.special.erf((self.edges - y) / (math.sqrt(2.0) * self.sigma))
        mass = cdf[..., 1:] - cdf[..., :-1]
        return mass / (cdf[..., -1:] - cdf[..., :1])

    def loss(self, logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Mean cross-entropy of the histograms ``logits`` against the scalar ``target``."""
        log_p = torch.log_softmax(logits, dim=-1)
        return -(self.target_probabilities(target) * log_p).sum(-1).mean()


def check_histogram(low: float, high: float, bins: int, sigma_ratio: float) -> None:
    """Refuse a support or smoothing that cannot make a histogram, naming what is wrong."""
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ValueError(f"the value range must be finite with low < high, got ({low}, {high})")
    if int(bins) != bins or bins < 2:
        raise ValueError(f"a value histogram needs at least 2 bins, got {bins!r}")
    if not (math.isfinite(sigma_ratio) and sigma_ratio > 0):
        raise ValueError(f"the bins' sigma ratio must be a positive number, got {sigma_ratio!r}")
