"""InfoNCE over the parameter model's projections (thesis eq. 6.3, Algorithm 1).

Samples of the same physical parameter are positives, all others negatives. For every anchor
``i`` and positive ``j ≠ i``::

    C(i, j) = −log( exp(sim(h_i, h_j)) / Σ_{k ≠ i} exp(sim(h_i, h_k)) )

and the loss sums ``C`` over all positive pairs and divides by the number of anchors (``M·N``
for a batch of ``M`` parameters × ``N`` samples), as Algorithm 1 line 16 does. Similarities:
``bilinear`` ``h_iᵀh_j / τ`` and ``l2`` ``−‖h_i − h_j‖²``.
"""

from __future__ import annotations

import torch

__all__ = ["SIMILARITIES", "info_nce", "similarity_matrix"]

SIMILARITIES = ("bilinear", "l2")


def similarity_matrix(h: torch.Tensor, similarity: str, temperature: float = 1.0) -> torch.Tensor:
    """(B, B) pairwise similarities of the rows of ``h``."""
    if similarity == "bilinear":
        return h @ h.T / temperature
    if similarity == "l2":
        sq = (h * h).sum(dim=1)
        return -(sq[:, None] + sq[None, :] - 2.0 * (h @ h.T)).clamp_min(0.0)
    raise ValueError(f"unknown similarity {similarity!r}; known: {list(SIMILARITIES)}")


def info_nce(
    h: torch.Tensor, labels: torch.Tensor, similarity: str, temperature: float = 1.0
) -> torch.Tensor:
    """The InfoNCE loss of projections ``h`` (B, D) whose ``labels`` (B,) mark positives."""
    if h.ndim != 2 or labels.shape != (h.shape[0],):
        raise ValueError(
            "need h of shape (B, D) and labels of shape (B,), "
            f"got {tuple(h.shape)} and {tuple(labels.shape)}"
        )
    sim = similarity_matrix(h, similarity, temperature)
    eye = torch.eye(len(h), dtype=torch.bool, device=h.device)
    log_prob = torch.log_softmax(sim.masked_fill(eye, float("-inf")), dim=1)
    positives = (labels[:, None] == labels[None, :]) & ~eye
    if not positives.any():
        raise ValueError("the batch has no positive pairs: every label appears once")
    return -(log_prob[positives]).sum() / len(h)
