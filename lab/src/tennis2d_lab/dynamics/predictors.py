"""Predictors of the flying ball: given its recent states, its next k states.

One interface for the true dynamics and the learnt models, which DynARL feeds to its agents:
``rollout(states, k)`` takes ``states`` of shape (B, history, 4) — x, y, vx, vy as the simulator
reports them, the current state first — and returns (B, k, 4), rolled out autoregressively.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Protocol

import numpy as np
import torch

from tennis2d.physics import CourtConfig, PhysicalParams, free_flight
from tennis2d_lab.dynamics.models import DynamicsModel

__all__ = ["LearntPredictor", "Predictor", "TruePredictor"]


class Predictor(Protocol):
    history: int

    def rollout(self, states: np.ndarray, k: int) -> np.ndarray: ...


def _check(states: np.ndarray, history: int, k: int) -> np.ndarray:
    states = np.asarray(states, dtype=np.float64)
    if states.ndim != 3 or states.shape[1] < history or states.shape[2] != 4:
        raise ValueError(f"states must have shape (B, >= {history}, 4), got {states.shape}")
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    return states


class TruePredictor:
    """The simulator's own free-flight equations with the true parameters (the floor: 0 error).

    ``params`` is a :class:`PhysicalParams` or a callable returning the ones in force (e.g.
    ``lambda: env.unwrapped.physics.params``), so it follows a schedule's changes.
    """

    history = 1

    def __init__(
        self,
        params: PhysicalParams | Callable[[], PhysicalParams],
        court: CourtConfig | None = None,
    ) -> None:
        self._params = params
        self.court = court or CourtConfig()

    def rollout(self, states: np.ndarray, k: int) -> np.ndarray:
        states = _check(states, 1, k)
        params = self._params() if callable(self._params) else self._params
        return np.array([free_flight(s[0], params, self.court, k) for s in states]).reshape(
            -1, k, 4
        )


class LearntPredictor:
    """A trained :class:`DynamicsModel` (Vanilla DM or a CDM), frozen."""

    def __init__(self, model: DynamicsModel) -> None:
        self.model = model.eval()
        for p in self.model.parameters():
            p.requires_grad_(False)
        self.history = model.config.history

    @classmethod
    def load(cls, path: str | Path) -> LearntPredictor:
        from tennis2d_lab.dynamics.model_training import load_model

        return cls(load_model(path))

    @torch.no_grad()
    def rollout(self, states: np.ndarray, k: int) -> np.ndarray:
        states = _check(states, self.history, k)
        window = torch.from_numpy(states[:, : self.history].copy())
        out = []
        for _ in range(k):
            nxt = window[:, 0] + self.model.predict_delta(window.reshape(len(window), -1))
            out.append(nxt)
            window = torch.cat([nxt[:, None], window[:, :-1]], dim=1)
        return torch.stack(out, dim=1).numpy()
