"""Speed of the dynamics pipeline: dataset generation (1 vs 2 workers) and training per epoch.

    .venv/bin/python benchmarks/dynamics_speed.py [--trajectories 40]

Prints trajectories/s with 1 and 2 worker processes and their ratio (measured in this run),
then seconds per training epoch (thesis batches of 25 × 5, one torch thread) for each variant.
"""

from __future__ import annotations

import argparse
import time

from tennis2d_lab.dynamics import datasets
from tennis2d_lab.dynamics.model_training import ModelTrainingConfig, train_model


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trajectories", type=int, default=40, help="flights per parameter")
    parser.add_argument("--epochs", type=int, default=2)
    args = parser.parse_args()
    n = 25 * args.trajectories
    rates = {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        data = datasets.generate("training", args.trajectories, seed=0, workers=workers)
        rates[workers] = n / (time.perf_counter() - t0)
        print(f"dataset generation, {workers} worker(s): {rates[workers]:8.0f} trajectories/s")
    print(f"dataset generation 2-worker speed-up: {rates[2] / rates[1]:.2f}")
    x, _, _ = datasets.transitions(data)
    print(f"\ntraining set: {n} flights, {len(x)} transitions, {len(x) // 125} batches per epoch")
    train_model(
        ModelTrainingConfig(variant="dm", epochs=1), data
    )  # warm-up: torch's first calls are slow
    for variant in ("dm", "bilinear-cdm", "l2cdm"):
        t0 = time.perf_counter()
        train_model(ModelTrainingConfig(variant=variant, epochs=args.epochs), data)
        per_epoch = (time.perf_counter() - t0) / args.epochs
        per_batch = 1e3 * per_epoch / (len(x) // 125)
        print(f"{variant:13s} {per_epoch:6.2f} s per epoch ({per_batch:.2f} ms per batch)")


if __name__ == "__main__":
    main()
