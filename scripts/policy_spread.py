"""How wide a trained SAC policy still is, and what that width costs it (an analysis, not a test).

For a run directory (or a shipped agent) trained with SAC on a single-agent task, plays the same
episodes (seeds 0..N-1, the training dynamics) twice: with the policy's mean action, as every
evaluation does, and with actions sampled from its Gaussian, as training explores. Prints, for
each, the success rate and the mean pre-tanh standard deviation of the policy over the states
visited, per action dimension. A learner whose sampled policy scores far below its mean one is
learning from, and its critic is valuing, a noisier policy than the one it is judged as.

    .venv/bin/python scripts/policy_spread.py src/tennis2d/pretrained/agents/serve [--episodes 200]
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from tennis2d.experiments.rl import agents_of, read_run_config
from tennis2d.experiments.stack import make_env
from tennis2d.files import load_checkpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a SAC run directory with best.pt and run.json")
    parser.add_argument("--episodes", type=int, default=200)
    args = parser.parse_args()
    cfg = read_run_config(args.run)
    if cfg.algo != "sac" or cfg.rally:
        parser.error(f"{args.run} is a {cfg.algo} {cfg.task} run; this reads single-task SAC runs")
    (agent,) = agents_of(load_checkpoint(f"{args.run}/best.pt")).values()
    actor = agent.policy_network
    env = make_env(cfg, "train")
    results = {}
    for mode in ("mean", "sampled"):
        successes, stds = [], []
        for episode in range(args.episodes):
            generator = torch.Generator().manual_seed(episode)
            obs, info = env.reset(seed=episode)
            done = False
            while not done:
                x = torch.as_tensor(np.asarray(obs, np.float32)).unsqueeze(0)
                with torch.no_grad():
                    mean, log_std = actor.distribution(x)
                    action = torch.tanh(mean) if mode == "mean" else actor.sample(x, generator)[0]
                stds.append(log_std.exp()[0].numpy())
                obs, _, terminated, truncated, info = env.step(action[0].numpy())
                done = terminated or truncated
            successes.append(bool(info["success"]))
        results[mode] = {
            "SR": round(100 * float(np.mean(successes)), 1),
            "pre_tanh_std": [round(float(s), 3) for s in np.mean(stds, axis=0)],
        }
    print(json.dumps({"run": args.run, "episodes": args.episodes, **results}, indent=2))


if __name__ == "__main__":
    main()
