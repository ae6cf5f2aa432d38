"""How far off is a run's own outcome model at the hit? (An analysis, not a test.)

Plays a finished Serve run's best policy (deterministic, the training dynamics, seeds 0..N-1)
and, at each episode's first hit, compares the landing the run's outcome model
(``outcome_steer`` > 0; its state in ``checkpoint.pt``, as training left it) predicts for that
step's observation and action with where the ball lands. Prints the medians in px of
|predicted − landing|, |target − landing| (the policy's own error) and |predicted − target|.

    .venv/bin/python scripts/outcome_model_probe.py results/calibration/runs/<run> [--episodes 300]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from tennis2d.experiments import rl, stack
from tennis2d.files import load_checkpoint


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="a finished run directory with an outcome model")
    ap.add_argument("--episodes", type=int, default=300)
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = rl.read_run_config(args.run)
    policy, _ = rl.load_run(args.run, "best", cfg=cfg)
    blob = load_checkpoint(f"{args.run}/checkpoint.pt")
    (agent,) = rl.agents_of(blob, training_state=True).values()
    if agent.outcome_model is None:
        raise SystemExit(f"{args.run} keeps no outcome model (outcome_steer 0)")
    env = stack.make_env(cfg, "train")
    base = env.unwrapped
    predicted, targets, landings = [], [], []
    for episode in range(args.episodes):
        obs, info = env.reset(seed=episode)
        at_hit = None
        done = False
        while not done:
            action = policy(obs)
            if at_hit is None:
                x = torch.as_tensor(np.asarray(obs, np.float32)).unsqueeze(0)
                with torch.no_grad():
                    guess = float(agent.outcome_model(x, torch.as_tensor(action).unsqueeze(0))[0])
            obs, _, terminated, truncated, info = env.step(action)
            if info["hits"] >= 1 and at_hit is None:
                at_hit = guess
            done = terminated or truncated
        if at_hit is not None and info.get("landing_x") is not None:
            predicted.append(base.x_from_obs(at_hit))
            targets.append(info["target_x"])
            landings.append(info["landing_x"])
    p, t, g = (np.array(v) for v in (predicted, targets, landings))
    print(
        f"{len(g)} landed hits of {args.episodes} episodes; median |predicted - landing| "
        f"{np.median(np.abs(p - g)):.1f} px, |target - landing| {np.median(np.abs(t - g)):.1f} "
        f"px, |predicted - target| {np.median(np.abs(p - t)):.1f} px"
    )


if __name__ == "__main__":
    main()
