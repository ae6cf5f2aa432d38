"""Training speed: one DDPG update against Stable-Baselines3's, and the runner's parallel speed-up.

1. One update of the thesis's DDPG (actor and critic MLPs [512, 256, 128], batch 128, 4 stacked
   Tennis2D observations = 40 inputs) by ``tennis2d_lab.agents.DDPG`` and by SB3's ``DDPG`` with the
   same network, batch and one torch thread, timed alternately in this one process (SB3 through
   ``model.train(gradient_steps=1)``, as its ``learn`` loop calls it at every step). The figure
   is the median of the per-round ratios.
2. The runner (``tennis2d_lab.experiments.runner.run_all``) running the same four Serve training
   runs (120 episodes each: long enough that the workers' start-up, about 3 s of imports, is
   not what is measured) with 1 and then 2 worker processes, one torch thread each.

Ends with the two lines ``update time ratio (ours / SB3): X`` (goal <= 0.8) and
``2-worker speed-up: Y`` (goal >= 1.8).

    .venv/bin/python benchmarks/train_speed.py [--rounds 7] [--runs 4] [--episodes 120]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch


def _fill(add, n: int, obs_dim: int, rng: np.random.Generator) -> None:
    for _ in range(n):
        obs = rng.standard_normal(obs_dim).astype(np.float32)
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        next_obs = rng.standard_normal(obs_dim).astype(np.float32)
        add(obs, action, float(rng.random()), next_obs, bool(rng.random() < 0.05))


class _Box40(gym.Env):
    """An env with Tennis2D's stacked spaces, only so that SB3 can build its model."""

    observation_space = gym.spaces.Box(-5, 5, (40,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    def reset(self, *, seed=None, options=None):
        return np.zeros(40, np.float32), {}

    def step(self, action):
        return np.zeros(40, np.float32), 0.0, False, False, {}


def update_times(rounds: int, updates: int, device: str) -> tuple[list[float], list[float]]:
    from stable_baselines3 import DDPG as SB3DDPG
    from stable_baselines3.common.logger import configure

    from tennis2d_lab.agents import DDPG

    ours = DDPG(40, 2, {"batch_size": 128}, seed=0, device=device)
    sb3 = SB3DDPG(
        "MlpPolicy",
        _Box40(),
        policy_kwargs={"net_arch": [512, 256, 128]},
        batch_size=128,
        buffer_size=10_000,
        learning_starts=0,
        device=device,
        seed=0,
    )
    sb3.set_logger(configure(None, []))
    rng = np.random.default_rng(0)
    _fill(ours.buffer.add, 2000, 40, rng)

    def sb3_add(o, a, r, n, d):
        sb3.replay_buffer.add(o[None], n[None], a[None], np.array([r]), np.array([d]), [{}])

    _fill(sb3_add, 2000, 40, rng)

    def time_ours() -> float:
        t = time.perf_counter()
        for _ in range(updates):
            ours.update(ours.buffer.sample(128))
        return (time.perf_counter() - t) / updates

    def time_sb3() -> float:
        t = time.perf_counter()
        for _ in range(updates):
            sb3.train(gradient_steps=1, batch_size=128)
        return (time.perf_counter() - t) / updates

    time_ours(), time_sb3()  # warm-up
    a, b = [], []
    for _ in range(rounds):
        a.append(time_ours())
        b.append(time_sb3())
    return a, b


def _throughput(workers: int, runs: int, episodes: int) -> float:
    from tennis2d_lab.experiments import tables
    from tennis2d_lab.experiments.runner import Run, run_all

    out = Path(tempfile.mkdtemp(prefix="tennis2d-bench-"))
    try:
        plan = [
            Run(
                f"serve-rbf-seed{s}",
                {
                    "task": "serve",
                    "episodes": episodes,
                    "seed": s,
                    "eval_every": 0,
                    "final_eval_episodes": 1,
                },
            )
            for s in range(runs)
        ]
        t = time.perf_counter()
        _, failures = run_all(plan, tables.execute, out, workers=workers, progress=False)
        elapsed = time.perf_counter() - t
        if failures:
            raise RuntimeError(f"benchmark runs failed: {failures}")
        return runs / elapsed
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--updates", type=int, default=50, help="updates per timed round")
    ap.add_argument("--runs", type=int, default=4, help="training runs for the runner test")
    ap.add_argument("--episodes", type=int, default=120, help="episodes per training run")
    ap.add_argument("--device", default="cpu", help="cpu | cuda (the same code runs on a GPU)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    ours, sb3 = update_times(args.rounds, args.updates, args.device)
    ratios = [a / b for a, b in zip(ours, sb3, strict=True)]
    print(f"DDPG update, thesis network, batch 128, 1 thread, {args.device}, {args.rounds} rounds:")
    print(f"  ours  median {np.median(ours) * 1e3:.2f} ms (min {min(ours) * 1e3:.2f})")
    print(f"  SB3   median {np.median(sb3) * 1e3:.2f} ms (min {min(sb3) * 1e3:.2f})")
    one = _throughput(1, args.runs, args.episodes)
    two = _throughput(2, args.runs, args.episodes)
    print(f"runner, {args.runs} Serve runs of {args.episodes} episodes:")
    print(f"  1 worker  {one * 60:.2f} runs/min")
    print(f"  2 workers {two * 60:.2f} runs/min")
    print(f"update time ratio (ours / SB3): {np.median(ratios):.2f}")
    print(f"2-worker speed-up: {two / one:.2f}")


if __name__ == "__main__":
    main()
