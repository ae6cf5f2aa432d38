"""Training and evaluation of the dynamics models (thesis Algorithm 1, §6.5-6.6).

A batch holds ``params_per_batch`` physical parameters × ``samples_per_param`` transitions
(thesis: 25 × 5). One *epoch* is as many batches as the training set has transitions divided by
the batch size, so every transition is seen about once per epoch. Adam, learning rate 1e-4, 200
epochs by default. Checkpoints (model, optimiser, sampler state, epoch) are written atomically
every ``checkpoint_every`` epochs and loaded with ``torch.load(weights_only=True)``; a killed
run resumes from its last checkpoint and ends bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from tennis2d.files import save_atomic, write_text_atomic
from tennis2d.validation import field_names, refuse_unknown
from tennis2d_lab.dynamics.datasets import TrajectoryDataset, transitions
from tennis2d_lab.dynamics.losses import info_nce
from tennis2d_lab.dynamics.models import VARIANTS, DynamicsModel, ModelConfig

__all__ = ["ModelTrainingConfig", "evaluate_model", "load_model", "save_model", "train_model"]


@dataclass(frozen=True)
class ModelTrainingConfig:
    variant: str = "l2cdm"  # dm | bilinear-cdm | l2cdm
    seed: int = 0
    epochs: int = 200
    lr: float = 1e-4
    params_per_batch: int = 25
    samples_per_param: int = 5
    temperature: float = 0.5  # τ of the bilinear similarity (the thesis does not give it)
    contrastive_weight: float = 1.0
    history: int = 2
    checkpoint_every: int = 10
    threads: int = 1

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ValueError(f"unknown model {self.variant!r}; known: {sorted(VARIANTS)}")
        for name in ("epochs", "params_per_batch", "samples_per_param", "history", "threads"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.samples_per_param < 2 and VARIANTS[self.variant] is not None:
            raise ValueError("a contrastive model needs samples_per_param >= 2 (positives)")
        if not (self.lr > 0 and self.temperature > 0 and math.isfinite(self.lr)):
            raise ValueError("lr and temperature must be positive")

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> ModelTrainingConfig:
        refuse_unknown(values, field_names(cls), "training option(s)")
        return cls(**values)


def save_model(model: DynamicsModel, path: str | Path, extra: dict[str, Any] | None = None) -> Path:
    """Write a model (weights, normalisation, architecture) for :func:`load_model`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_atomic(
        {"state_dict": model.state_dict(), "config": model.config_dict(), "extra": extra or {}},
        path,
    )
    return path


def load_model(path: str | Path) -> DynamicsModel:
    """Read a model written by :func:`save_model` (safely: ``weights_only=True``)."""
    try:
        blob = torch.load(Path(path), map_location="cpu", weights_only=True)
        config = ModelConfig(
            **{k: tuple(v) if isinstance(v, list) else v for k, v in blob["config"].items()}
        )
        model = DynamicsModel(config)
        model.load_state_dict(blob["state_dict"])
    except FileNotFoundError:
        raise
    except Exception as e:
        raise ValueError(f"{path}: not a readable tennis2d dynamics model ({e})") from None
    model.eval()
    return model


class _Sampler:
    """Draws batches of P parameters × N transitions each, from a torch generator."""

    def __init__(self, labels: np.ndarray, n_params: int, samples: int, seed: int) -> None:
        order = np.argsort(labels, kind="stable")
        counts = np.bincount(labels, minlength=n_params)
        if (counts == 0).any():
            raise ValueError("every parameter needs at least one transition")
        self.order = torch.from_numpy(order)
        self.offsets = torch.from_numpy(np.concatenate([[0], np.cumsum(counts)[:-1]]))
        self.counts = torch.from_numpy(counts)
        self.n_params, self.samples = n_params, samples
        self.generator = torch.Generator().manual_seed(seed)

    def batch(self, params_per_batch: int) -> torch.Tensor:
        chosen = torch.randperm(self.n_params, generator=self.generator)[:params_per_batch]
        u = torch.rand(len(chosen), self.samples, generator=self.generator, dtype=torch.float64)
        within = (u * self.counts[chosen, None]).long()
        return self.order[(self.offsets[chosen, None] + within).reshape(-1)]


def _restore(ckpt: Path, model: DynamicsModel, optimiser: Any, sampler: _Sampler) -> tuple:
    """Load a training checkpoint into the model, optimiser, sampler and torch's RNG; return
    ``(epochs done, history)``."""
    try:
        state = torch.load(ckpt, map_location="cpu", weights_only=True)
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        sampler.generator.set_state(state["sampler"])
        torch.set_rng_state(state["torch_rng"])
        return int(state["epoch"]), list(state["history"])
    except Exception as e:
        raise ValueError(f"{ckpt}: corrupt checkpoint ({e}); delete it to start over") from None


def _train_epoch(
    model: DynamicsModel,
    optimiser: Any,
    sampler: _Sampler,
    data: tuple[torch.Tensor, torch.Tensor, torch.Tensor],
    config: ModelTrainingConfig,
    batches: int,
) -> dict[str, float]:
    """One epoch of ``batches`` batches: the MSE of the normalised next-state delta, plus the
    variant's weighted InfoNCE term (chapter 6); returns the epoch's mean losses."""
    x_all, y_all, labels = data
    similarity = VARIANTS[config.variant]
    model.train()
    totals = {"mse": 0.0, "nce": 0.0}
    for _ in range(batches):
        idx = sampler.batch(config.params_per_batch)
        x, y = x_all[idx], y_all[idx]
        pred, z = model.forward_normalised(x)
        mse = ((pred - y) ** 2).sum(dim=1).mean()
        loss = mse
        if similarity is not None:
            nce = info_nce(model.p(z), labels[idx], similarity, config.temperature)
            loss = loss + config.contrastive_weight * nce
            totals["nce"] += nce.detach().item()
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        totals["mse"] += mse.detach().item()
    return {k: v / batches for k, v in totals.items()}


def train_model(
    config: ModelTrainingConfig,
    dataset: TrajectoryDataset,
    out_dir: str | Path | None = None,
    progress: bool = False,
) -> tuple[DynamicsModel, list[dict[str, float]]]:
    """Train one model; with ``out_dir``, checkpoint there and resume from what is there."""
    from tqdm.auto import tqdm

    torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    inputs_np, deltas_np, labels_np = transitions(dataset, config.history)
    inputs, deltas = torch.from_numpy(inputs_np), torch.from_numpy(deltas_np)
    model = DynamicsModel(ModelConfig(history=config.history))
    model.set_normalisation(inputs, deltas)
    data = (
        model.normalise_inputs(inputs),
        ((deltas - model.out_mean) / model.out_std).float(),
        torch.from_numpy(labels_np),
    )
    optimiser = torch.optim.Adam(model.parameters(), lr=config.lr)
    sampler = _Sampler(labels_np, dataset.n_params, config.samples_per_param, config.seed)
    batch_size = min(config.params_per_batch, dataset.n_params) * config.samples_per_param
    batches = max(1, len(inputs) // batch_size)
    start, history = 0, []
    ckpt = Path(out_dir) / "checkpoint.pt" if out_dir is not None else None
    if ckpt is not None:
        write_text_atomic(ckpt.parent / "config.json", json.dumps(asdict(config), indent=2) + "\n")
        if ckpt.exists():
            start, history = _restore(ckpt, model, optimiser, sampler)
    bar = tqdm(range(start, config.epochs), desc=f"{config.variant} seed {config.seed}",
               unit="epoch", initial=start, total=config.epochs, disable=not progress)  # fmt: skip
    for epoch in bar:
        losses = _train_epoch(model, optimiser, sampler, data, config, batches)
        history.append({"epoch": epoch + 1, **losses})
        bar.set_postfix(mse=f"{losses['mse']:.4f}")
        if ckpt is not None and (
            (epoch + 1) % config.checkpoint_every == 0 or epoch + 1 == config.epochs
        ):
            state = {"model": model.state_dict(), "optimiser": optimiser.state_dict(),
                     "sampler": sampler.generator.get_state(), "torch_rng": torch.get_rng_state(),
                     "epoch": epoch + 1, "history": history}  # fmt: skip
            save_atomic(state, ckpt)
    bar.close()
    model.eval()
    if out_dir is not None:
        save_model(model, Path(out_dir) / "model.pt", {"train": asdict(config)})
    return model, history


@torch.no_grad()
def evaluate_model(
    model: DynamicsModel, dataset: TrajectoryDataset, max_rollout: int = 4
) -> dict[str, Any]:
    """One-step RMSE of position (px) and velocity (px/s), and of 1..k-step rollouts.

    RMSE pools both coordinates: ``sqrt(mean((x̂ − x)² and (ŷ − y)²))``.
    """
    h = model.config.history
    states, lengths = dataset.states, dataset.lengths
    out: dict[str, Any] = {"rollout": []}
    for k in range(1, max_rollout + 1):
        starts, truths = [], []
        for i in range(dataset.n_params):
            for j in range(states.shape[1]):
                traj = states[i, j, : lengths[i, j]]
                t = np.arange(h - 1, len(traj) - k)
                if len(t) == 0:
                    continue
                starts.append(np.stack([traj[t - m] for m in range(h)], axis=1))  # (n, h, 4)
                truths.append(traj[t + k])
        window = torch.from_numpy(np.concatenate(starts))
        truth = np.concatenate(truths)
        for _ in range(k):
            nxt = window[:, 0] + model.predict_delta(window.reshape(len(window), -1))
            window = torch.cat([nxt[:, None], window[:, :-1]], dim=1)
        err = window[:, 0].numpy() - truth
        pos = float(np.sqrt(np.mean(err[:, :2] ** 2)))
        vel = float(np.sqrt(np.mean(err[:, 2:] ** 2)))
        out["rollout"].append(
            {"steps": k, "position_rmse": pos, "velocity_rmse": vel, "n": len(err)}
        )
    out["position_rmse"] = out["rollout"][0]["position_rmse"]
    out["velocity_rmse"] = out["rollout"][0]["velocity_rmse"]
    return out
