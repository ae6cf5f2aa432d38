"""Our DDPG, TD3 and SAC on Pendulum-v1 against the returns RL Baselines3 Zoo publishes.

The zoo (``benchmark.md``) trains each algorithm for 20,000 steps on Pendulum-v1 and reports the
mean episode return of the deterministic policy: DDPG −152.1 ± 94.3, TD3 −151.9 ± 90.2,
SAC −157.0 ± 88.7; a random policy scores about −1,200. We train with the zoo's Pendulum
hyperparameters (gamma 0.98, learning rate 1e-3, 10,000 warm-up steps, one update per step)
for the same 20,000 steps and evaluate 50 episodes.

    .venv/bin/python benchmarks/published_returns.py [--algos ddpg td3 sac] [--steps 20000]
        [--warmup N]  # warm-up steps (random actions, no update) instead of the zoo's
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from tennis2d_lab.agents import make_agent

PUBLISHED = {"ddpg": (-152.099, 94.282), "td3": (-151.855, 90.227), "sac": (-156.995, 88.714)}
ZOO = {  # rl-baselines3-zoo hyperparams/{ddpg,td3,sac}.yml, Pendulum-v1
    "ddpg": {"hidden": (400, 300), "gamma": 0.98, "tau": 0.005, "buffer_size": 200_000,
             "actor_lr": 1e-3, "critic_lr": 1e-3, "batch_size": 256, "learning_starts": 10_000,
             "random_steps": 10_000, "noise": "gaussian", "noise_sigma": 0.1, "noise_end": 1.0},
    "td3": {"hidden": (400, 300), "gamma": 0.98, "tau": 0.005, "buffer_size": 200_000,
            "actor_lr": 1e-3, "critic_lr": 1e-3, "batch_size": 256, "learning_starts": 10_000,
            "random_steps": 10_000, "noise": "gaussian", "noise_sigma": 0.1, "noise_end": 1.0},
    "sac": {"hidden": (256, 256), "gamma": 0.99, "tau": 0.005, "buffer_size": 1_000_000,
            "actor_lr": 1e-3, "critic_lr": 1e-3, "alpha_lr": 1e-3, "batch_size": 256,
            "learning_starts": 100, "random_steps": 100, "init_alpha": 1.0},
}  # fmt: skip


class RescaledPendulum(gym.ActionWrapper):
    """Pendulum's torque in [-2, 2] from our agents' [-1, 1]."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def action(self, action: np.ndarray) -> np.ndarray:
        return 2.0 * np.asarray(action, dtype=np.float32)


def run(algo: str, steps: int, seed: int, eval_episodes: int, warmup: int | None = None) -> dict:
    env = RescaledPendulum(gym.make("Pendulum-v1"))
    config = ZOO[algo] if warmup is None else {**ZOO[algo], "learning_starts": warmup,
                                                "random_steps": warmup}  # fmt: skip
    agent = make_agent(algo, 3, 1, config, seed=seed, device="cpu")
    obs, _ = env.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        action = agent.act(obs)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.observe(obs, action, reward, next_obs, terminated)
        obs = next_obs
        if terminated or truncated:
            obs, _ = env.reset()
    train_s = time.perf_counter() - t0
    policy = agent.policy()
    returns = []
    for i in range(eval_episodes):
        obs, _ = env.reset(seed=10_000 + i)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return {
        "algo": algo,
        "steps": steps,
        "warmup": config["learning_starts"],
        "seed": seed,
        "mean_return": float(np.mean(returns)),
        "std_return": float(np.std(returns)),
        "published": PUBLISHED[algo],
        "train_seconds": train_s,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algos", nargs="+", default=["ddpg", "td3", "sac"])
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-episodes", type=int, default=50)
    ap.add_argument("--warmup", type=int, help="warm-up steps (default: the zoo's)")
    ap.add_argument("--out", default="results/benchmarks/published_returns.json")
    args = ap.parse_args()
    torch.set_num_threads(1)
    rows = []
    for algo in args.algos:
        r = run(algo, args.steps, args.seed, args.eval_episodes, args.warmup)
        rows.append(r)
        pub = r["published"]
        print(
            f"{algo}: {r['mean_return']:.1f} ± {r['std_return']:.1f} after {args.steps} steps "
            f"(published {pub[0]:.1f} ± {pub[1]:.1f}); {r['train_seconds']:.0f} s",
            flush=True,
        )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
