"""The cost of ``start_fraction``: an update whose batch mixes in the episodes' first transitions.

With ``start_fraction`` f > 0 (DDPG, TD3, SAC), a batch is ``round(f·B)`` rows drawn from the
buffer of episode starts and the rest from the replay buffer, joined by one ``torch.cat`` per
field; with f = 0 it is the plain replay sample. This times both on SAC with the swing rally's
sizes (13 inputs, 6 actions, the default [512, 256, 128] networks, batch 128, one torch thread),
alternating the two agents round by round in this one process so that load on the machine
falls on both alike, and prints the median of the per-round ratios:

- ``sample ratio``: ``sample_batch()`` alone, mixed / plain;
- ``update ratio``: ``update(sample_batch())``, the whole learning step, mixed / plain
  (goal <= 1.05: the mix must not cost the learner).

    .venv/bin/python benchmarks/start_batch.py [--rounds 9] [--updates 100] [--fraction 0.25]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from _timing import seconds_per_call
from tennis2d.agents import SAC

OBS_DIM, ACT_DIM = 13, 6  # the swing rally's observation and swing


def _agent(fraction: float, transitions: int, rng: np.random.Generator) -> SAC:
    """A SAC agent holding ``transitions`` random transitions in 20-swing episodes, stored
    through ``observe`` (which marks the starts) with no update run while filling."""
    config = {"start_fraction": fraction, "learning_starts": transitions + 1}
    agent = SAC(OBS_DIM, ACT_DIM, config, seed=0, device="cpu")
    for i in range(transitions):
        if i % 20 == 0:
            agent.start_episode(i // 20, transitions // 20)
        obs = rng.standard_normal(OBS_DIM).astype(np.float32)
        action = rng.uniform(-1, 1, ACT_DIM).astype(np.float32)
        agent.observe(obs, action, float(rng.random()), obs, i % 20 == 19)
    return agent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--updates", type=int, default=100, help="updates per timed round")
    ap.add_argument("--fraction", type=float, default=0.25, help="the mixed agent's fraction")
    ap.add_argument("--transitions", type=int, default=20_000, help="transitions stored")
    args = ap.parse_args()
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    plain = _agent(0.0, args.transitions, rng)
    mixed = _agent(args.fraction, args.transitions, rng)
    rows = round(args.fraction * mixed.config.batch_size)
    print(
        f"SAC, {OBS_DIM} inputs, {ACT_DIM} actions, batch {mixed.config.batch_size} "
        f"({rows} from {len(mixed.starts)} starts), 1 thread, {args.rounds} rounds "
        f"of {args.updates}:"
    )
    sample_ratios, update_ratios = [], []
    for agent in (plain, mixed):  # warm-up
        seconds_per_call(lambda a=agent: a.update(a.sample_batch()), 10)
    for _ in range(args.rounds):
        s_plain = seconds_per_call(plain.sample_batch, args.updates)
        s_mixed = seconds_per_call(mixed.sample_batch, args.updates)
        u_plain = seconds_per_call(lambda: plain.update(plain.sample_batch()), args.updates)
        u_mixed = seconds_per_call(lambda: mixed.update(mixed.sample_batch()), args.updates)
        sample_ratios.append(s_mixed / s_plain)
        update_ratios.append(u_mixed / u_plain)
        print(
            f"  sample {s_plain * 1e6:7.1f} / {s_mixed * 1e6:7.1f} us   "
            f"update {u_plain * 1e3:6.2f} / {u_mixed * 1e3:6.2f} ms   (plain / mixed)"
        )
    print(f"sample ratio (mixed / plain): {np.median(sample_ratios):.2f}")
    print(f"update ratio (mixed / plain): {np.median(update_ratios):.3f}")


if __name__ == "__main__":
    main()
