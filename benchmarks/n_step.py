"""The cost of ``n_step``: storing n-step transitions instead of one-step ones.

With ``n_step`` n > 1 (DDPG, TD3, SAC) every ``observe`` pushes its transition through an
``NStepQueue`` and stores the one it completes (a sum over n rewards), and ``end_episode``
stores the rest. This times, on SAC with Serve's sizes (40 inputs: 4 stacked frames of 10; 2
actions; the default [512, 256, 128] networks, batch 128, one torch thread), in this one
process with the agents alternated round by round so that load on the machine falls on both:

- ``store ratio``: one 30-step episode stored through ``observe`` / ``end_episode`` with no
  update due, n-step / one-step (the storing path alone);
- ``step ratio``: the same episode with the update each step is due (``observe`` as training
  runs it: store, then one SAC update), n-step / one-step (goal <= 1.05).

    .venv/bin/python benchmarks/n_step.py [--rounds 9] [--episodes 20] [--n 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from tennis2d.agents import SAC

OBS_DIM, ACT_DIM, LENGTH = 40, 2, 30  # Serve's observation, action and a typical episode


def _agent(n: int, learn: bool) -> SAC:
    # learning_starts past what the run stores: no update is ever due.
    config = {"n_step": n, "learning_starts": 128 if learn else 10**9}
    agent = SAC(OBS_DIM, ACT_DIM, config, seed=0, device="cpu")
    return agent


def _episodes(agent: SAC, episodes: list, count: int) -> float:
    """Seconds per episode to observe ``count`` of the prepared ``episodes``."""
    t = time.perf_counter()
    for i in range(count):
        agent.start_episode(i, count)
        for transition in episodes[i % len(episodes)]:
            agent.observe(*transition)
        agent.end_episode()
    return (time.perf_counter() - t) / count


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--episodes", type=int, default=20, help="episodes per timed round")
    ap.add_argument("--n", type=int, default=5, help="the n-step agent's n")
    args = ap.parse_args()
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    episodes = [
        [(rng.standard_normal(OBS_DIM).astype(np.float32),
          rng.uniform(-1, 1, ACT_DIM).astype(np.float32), float(t == LENGTH - 1),
          rng.standard_normal(OBS_DIM).astype(np.float32), t == LENGTH - 1)
         for t in range(LENGTH)]
        for _ in range(50)
    ]  # fmt: skip
    store = {n: _agent(n, learn=False) for n in (1, args.n)}
    step = {n: _agent(n, learn=True) for n in (1, args.n)}
    for agent in step.values():  # past learning_starts, so every step updates
        _episodes(agent, episodes, 10)
    print(
        f"SAC, {OBS_DIM} inputs, {ACT_DIM} actions, {LENGTH}-step episodes, n = 1 against "
        f"n = {args.n}, 1 thread, {args.rounds} rounds of {args.episodes} episodes:"
    )
    store_ratios, step_ratios = [], []
    for _ in range(args.rounds):
        s1 = _episodes(store[1], episodes, args.episodes * 10)
        sn = _episodes(store[args.n], episodes, args.episodes * 10)
        u1 = _episodes(step[1], episodes, args.episodes)
        un = _episodes(step[args.n], episodes, args.episodes)
        store_ratios.append(sn / s1)
        step_ratios.append(un / u1)
        print(
            f"  store {s1 / LENGTH * 1e6:6.1f} / {sn / LENGTH * 1e6:6.1f} us per step   "
            f"step {u1 / LENGTH * 1e3:6.2f} / {un / LENGTH * 1e3:6.2f} ms   (1 / n)"
        )
    print(f"store ratio (n-step / one-step): {np.median(store_ratios):.2f}")
    print(f"step ratio (n-step / one-step): {np.median(step_ratios):.3f}")


if __name__ == "__main__":
    main()
