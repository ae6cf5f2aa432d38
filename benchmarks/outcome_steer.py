"""The cost of ``outcome_steer``: SAC's update with the outcome model's fit and steering term.

With ``outcome_steer`` > 0 every actor update also takes one Adam step of the outcome model
(an MLP of the critic's size) on a batch of labelled steps and adds the steering term, a
forward and backward through that model and the actor. This times SAC's whole update with
and without it at Serve's sizes (a 4-frame stack of 10 entries = 40 inputs, 2 actions, the
default [512, 256, 128] networks, batch 128, one torch thread), alternating the two agents
round by round in this one process so that load on the machine falls on both alike, and
prints the median of the per-round ratios (``update ratio``, steered / plain).

    .venv/bin/python benchmarks/outcome_steer.py [--rounds 9] [--updates 100]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
import torch

from _timing import seconds_per_call
from tennis2d.agents import SAC

OBS_DIM, ACT_DIM = 40, 2  # Serve's stacked observation and action


def _agent(steer: float, transitions: int, rng: np.random.Generator) -> SAC:
    """A SAC agent holding ``transitions`` random transitions (and, steered, as many labelled
    steps), no update run while filling."""
    agent = SAC(
        OBS_DIM, ACT_DIM, {"outcome_steer": steer, "learning_starts": transitions + 1},
        seed=0, device="cpu",
    )  # fmt: skip
    for _ in range(transitions):
        obs = rng.standard_normal(OBS_DIM).astype(np.float32)
        action = rng.uniform(-1, 1, ACT_DIM).astype(np.float32)
        agent.observe(obs, action, float(rng.random()), obs, False)
        if steer > 0.0:
            agent.store_outcome(obs, action, float(rng.standard_normal()), goal_index=0)
    return agent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--updates", type=int, default=100, help="updates per timed round")
    ap.add_argument("--transitions", type=int, default=5_000, help="transitions stored")
    args = ap.parse_args()
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    plain, steered = _agent(0.0, args.transitions, rng), _agent(1.0, args.transitions, rng)
    print(
        f"SAC, {OBS_DIM} inputs, {ACT_DIM} actions, batch {plain.config.batch_size}, 1 thread, "
        f"{args.rounds} rounds of {args.updates} updates:"
    )
    for agent in (plain, steered):  # warm-up
        seconds_per_call(lambda a=agent: a.update(a.sample_batch()), 10)
    ratios = []
    for _ in range(args.rounds):
        t_plain = seconds_per_call(lambda: plain.update(plain.sample_batch()), args.updates)
        t_steered = seconds_per_call(lambda: steered.update(steered.sample_batch()), args.updates)
        ratios.append(t_steered / t_plain)
        print(f"  update {t_plain * 1e3:6.2f} / {t_steered * 1e3:6.2f} ms   (plain / steered)")
    median = statistics.median(ratios)
    print(f"update ratio (steered / plain), median of {args.rounds}: {median:.3f}")


if __name__ == "__main__":
    main()
