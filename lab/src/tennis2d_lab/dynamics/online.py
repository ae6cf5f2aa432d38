"""Online fine-tuning of a learnt dynamics model during RL (beyond the thesis, its §7.4.2).

The thesis pretrains its models on a static dataset and freezes them; the flights an agent
meets in RL (its own returns, the serves it faces) are distributed differently. A
:class:`FinetunedPredictor` predicts like :class:`~tennis2d_lab.dynamics.predictors.LearntPredictor`
and also keeps the free-flight ball transitions of the agent's experience in a replay buffer of
its own (the agent's capacity, 10,000), and every ``every`` transitions takes ``steps`` Adam
steps on them: the MSE on Δs and, for a CDM, the same InfoNCE as in pretraining, with the
transitions under the same physical parameters as positives (a batch under one parameter set,
as in training on nominal dynamics, has no negatives: then the MSE alone).
Its whole state — weights, optimiser, buffer, RNG — is checkpointed with the agents.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import torch

from tennis2d_lab.dynamics.losses import info_nce
from tennis2d_lab.dynamics.models import VARIANTS, DynamicsModel
from tennis2d_lab.dynamics.predictors import LearntPredictor

__all__ = ["FinetunedPredictor"]


class FinetunedPredictor(LearntPredictor):
    """A learnt predictor that keeps learning from the transitions it is shown."""

    def __init__(
        self,
        model: DynamicsModel,
        variant: str = "l2cdm",
        capacity: int = 10_000,
        every: int = 500,
        steps: int = 20,
        labels_per_batch: int = 25,
        samples_per_label: int = 5,
        lr: float = 1e-4,
        temperature: float = 0.5,
        seed: int = 0,
    ) -> None:
        super().__init__(model)
        if variant not in VARIANTS:
            raise ValueError(f"unknown model variant {variant!r}; known: {sorted(VARIANTS)}")
        if min(capacity, every, steps, labels_per_batch, samples_per_label) < 1:
            raise ValueError("capacity, every, steps and the batch sizes must be >= 1")
        self.similarity = VARIANTS[variant]
        self.every, self.steps = int(every), int(steps)
        self.labels_per_batch, self.samples_per_label = labels_per_batch, samples_per_label
        self.temperature = temperature
        h = self.history
        self.inputs = np.zeros((capacity, h * 4))
        self.deltas = np.zeros((capacity, 4))
        self.labels = np.zeros(capacity, dtype=np.int64)
        self.pos = self.size = self.seen = self.updates = 0
        self.rng = np.random.default_rng(seed)
        self.trainable = [p for p in model.parameters()]
        self.optimiser = torch.optim.Adam(self.trainable, lr=lr)
        self.losses: list[float] = []

    def observe(self, window: np.ndarray, next_state: np.ndarray, label: int) -> None:
        """One transition: ``window`` (history, 4) newest first, then the true next state."""
        i = self.pos
        self.inputs[i] = window[: self.history].ravel()
        self.deltas[i] = next_state - window[0]
        self.labels[i] = label
        self.pos = (i + 1) % len(self.labels)
        self.size = min(self.size + 1, len(self.labels))
        self.seen += 1
        if self.seen % self.every == 0:
            self._finetune()

    def _batch(self) -> np.ndarray:
        labels = self.labels[: self.size]
        values, counts = np.unique(labels, return_counts=True)
        eligible = values[counts >= 2]  # a label needs a positive pair
        if len(eligible) == 0:
            return self.rng.integers(0, self.size, self.labels_per_batch * self.samples_per_label)
        chosen = self.rng.choice(eligible, min(self.labels_per_batch, len(eligible)), replace=False)
        idx = [self.rng.choice(np.flatnonzero(labels == c), self.samples_per_label) for c in chosen]
        return np.concatenate(idx)

    def _finetune(self) -> None:
        model = self.model
        for p in self.trainable:
            p.requires_grad_(True)
        model.train()
        for _ in range(self.steps):
            idx = self._batch()
            x = model.normalise_inputs(torch.from_numpy(self.inputs[idx]))
            y = ((torch.from_numpy(self.deltas[idx]) - model.out_mean) / model.out_std).float()
            pred, z = model.forward_normalised(x)
            loss = ((pred - y) ** 2).sum(dim=1).mean()
            labels = torch.from_numpy(self.labels[idx])
            distinct = len(torch.unique(labels))
            if self.similarity is not None and 1 < distinct < len(labels):  # pairs and negatives
                loss = loss + info_nce(model.p(z), labels, self.similarity, self.temperature)
            self.optimiser.zero_grad(set_to_none=True)
            loss.backward()
            self.optimiser.step()
            self.losses.append(float(loss.detach()))
            self.updates += 1
        model.eval()
        for p in self.trainable:
            p.requires_grad_(False)

    # -- checkpointing (tensors and plain values: torch.load(weights_only=True) reads it) ---
    def state_dict(self) -> dict[str, Any]:
        n = self.size
        return {
            "model": self.model.state_dict(),
            "optimiser": self.optimiser.state_dict(),
            "inputs": torch.from_numpy(self.inputs[:n].copy()),
            "deltas": torch.from_numpy(self.deltas[:n].copy()),
            "labels": torch.from_numpy(self.labels[:n].copy()),
            "counters": [self.pos, self.size, self.seen, self.updates],
            "rng": json.dumps(self.rng.bit_generator.state),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.optimiser.load_state_dict(state["optimiser"])
        n = len(state["labels"])
        self.inputs[:n] = state["inputs"].numpy()
        self.deltas[:n] = state["deltas"].numpy()
        self.labels[:n] = state["labels"].numpy()
        self.pos, self.size, self.seen, self.updates = (int(v) for v in state["counters"])
        self.rng.bit_generator.state = json.loads(state["rng"])
