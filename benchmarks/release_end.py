"""The cost of ``release_end``: the environment's side of a training episode that ends at the
release (``tennis2d.envs.release.ReleaseEnd``).

After the agent's hit, every step the wrapper asks whether the ball is out of the racket's
reach and, when it is, plays its free flight out in a racketless copy of the world. This
plays the same recorded episodes (the Serve oracle's actions, seeds 0.., every other one with
noise so that some miss) through the plain environment and through the wrapper, alternated
round by round in this one process so that load on the machine falls on both, and prints:

- ``episode ratio``: environment seconds per episode, wrapped / plain (the wrapper simulates
  the same flight, in a copy, and stops the episode earlier);
- ``agent-step ratio``: environment seconds per step the agent sees, wrapped / plain (what a
  training step costs the environment; the SAC update beside it costs far more, see
  ``benchmarks/train_speed.py``).

    .venv/bin/python benchmarks/release_end.py [--rounds 7] [--episodes 12]
"""

from __future__ import annotations

import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

from tennis2d.envs.release import ReleaseEnd
from tennis2d.envs.single import MAX_EPISODE_STEPS, Tennis2DEnv
from tennis2d.policies import HeuristicPolicy


def _record(seed: int) -> list[np.ndarray]:
    env = Tennis2DEnv("serve", distance_scale=100.0)
    policy = HeuristicPolicy(env, seed=seed)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = []
    for _ in range(MAX_EPISODE_STEPS):
        action = policy(obs)
        if seed % 2:
            action = np.clip(action + rng.normal(0.0, 0.3, 2), -1, 1).astype(np.float32)
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    return actions


def _play(env: gym.Env, episodes: list[list[np.ndarray]]) -> tuple[float, int]:
    """(seconds, agent steps) to play every recorded episode once."""
    steps = 0
    t = time.perf_counter()
    for seed, actions in enumerate(episodes):
        env.reset(seed=seed)
        for action in actions:
            steps += 1
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    return time.perf_counter() - t, steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--episodes", type=int, default=12, help="recorded episodes per round")
    args = ap.parse_args()
    episodes = [_record(seed) for seed in range(args.episodes)]
    plain = gym.wrappers.TimeLimit(Tennis2DEnv("serve", distance_scale=100.0), MAX_EPISODE_STEPS)
    wrapped = gym.wrappers.TimeLimit(
        ReleaseEnd(Tennis2DEnv("serve", distance_scale=100.0)), MAX_EPISODE_STEPS
    )
    print(f"Serve, {args.episodes} recorded oracle episodes per round, {args.rounds} rounds:")
    episode_ratios, step_ratios = [], []
    for _ in range(args.rounds):
        tp, sp = _play(plain, episodes)
        tw, sw = _play(wrapped, episodes)
        episode_ratios.append(tw / tp)
        step_ratios.append((tw / sw) / (tp / sp))
        print(
            f"  plain {tp / len(episodes) * 1e3:6.2f} ms/episode ({sp} steps)   "
            f"release {tw / len(episodes) * 1e3:6.2f} ms/episode ({sw} steps)"
        )
    print(
        f"median episode ratio (release / plain): {statistics.median(episode_ratios):.2f}; "
        f"median agent-step ratio: {statistics.median(step_ratios):.2f}"
    )


if __name__ == "__main__":
    main()
