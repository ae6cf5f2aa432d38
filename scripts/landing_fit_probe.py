"""Can the landing be learnt from the hit step by plain regression? (An analysis, not a test.)

Plays a finished Serve run's last checkpoint with its own sampled actions (as in training; the
training dynamics, seeds 10,000 + i), records the observation and action of the control step in
which the racket first hits the ball and where that ball lands, fits an MLP of the critic's
default size ([512, 256, 128], Adam 1e-3, 4,000 steps of 128) by least squares on 80 % of the
hits, and prints the held-out landing error in px, with and without the action as an input.
Beside ``scripts/critic_probe.py``, which reads the TD-trained critics as blind to one step's
action, this asks whether the map they would need is learnable from so few examples at all.

    .venv/bin/python scripts/landing_fit_probe.py results/calibration/runs/<run> [--episodes 3000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from tennis2d.agents.networks import mlp
from tennis2d.experiments import rl, stack
from tennis2d.files import load_checkpoint


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="a finished single-task run directory with checkpoint.pt")
    ap.add_argument("--episodes", type=int, default=3000)
    args = ap.parse_args()
    torch.set_num_threads(1)
    ck, n = args.run, args.episodes
    observations, actions, landings = collect_hits(ck, n)
    print(
        f"{len(landings)} hits with a landing from {n} episodes; "
        f"landing x std {np.std(landings):.1f} px"
    )
    for use_action in (True, False):
        held_out, train = fit_and_test(observations, actions, landings, use_action)
        print(
            f"with action={use_action}: held-out median |error| {np.median(held_out):.1f} px, "
            f"q75 {np.quantile(held_out, 0.75):.1f}, share <= 10 px {np.mean(held_out <= 10):.2f};"
            f" train median {np.median(train):.1f} px"
        )
    print("action std at the hit", actions.std(0))


def collect_hits(run: str, episodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The observation and action of each episode's first hit, and its landing x (px), over
    the episodes whose ball landed."""
    cfg = rl.read_run_config(run)
    (agent,) = rl.agents_of(load_checkpoint(f"{run}/checkpoint.pt"), training_state=True).values()
    env = stack.make_env(cfg, "train")
    generator = torch.Generator().manual_seed(0)
    observations, actions, landings = [], [], []
    start = time.time()
    for episode in range(episodes):
        obs, info = env.reset(seed=10_000 + episode)
        hit = None
        for _ in range(200):
            x = torch.as_tensor(np.asarray(obs, np.float32)).unsqueeze(0)
            with torch.no_grad():
                action = agent.actor.sample(x, generator)[0][0].numpy()
            next_obs, _, terminated, truncated, info = env.step(action)
            if info["hit"] and hit is None:
                hit = (obs.copy(), action.copy())
            obs = next_obs
            if terminated or truncated:
                break
        if hit is not None and info.get("landing_x") is not None:
            observations.append(hit[0])
            actions.append(hit[1])
            landings.append(info["landing_x"])
    print(f"played {episodes} episodes in {time.time() - start:.0f} s")
    return (
        np.array(observations, np.float32),
        np.array(actions, np.float32),
        np.array(landings, np.float32),
    )


def fit_and_test(
    observations: np.ndarray,
    actions: np.ndarray,
    landings: np.ndarray,
    use_action: bool,
    steps: int = 4000,
) -> tuple[np.ndarray, np.ndarray]:
    """|error| (px) on the held-out 20 % and on the 80 % fitted (``steps`` Adam steps),
    inputs standardised."""
    inputs = np.concatenate([observations, actions], 1)
    inputs = (inputs - inputs.mean(0)) / (inputs.std(0) + 1e-6)
    if not use_action:
        inputs = inputs[:, : observations.shape[1]]
    mean, std = landings.mean(), landings.std()
    k = int(0.8 * len(landings))
    order = np.random.default_rng(0).permutation(len(landings))
    train, test = order[:k], order[k:]
    torch.manual_seed(0)
    net = mlp(inputs.shape[1], [512, 256, 128], 1)
    optimiser = torch.optim.Adam(net.parameters(), 1e-3)
    x_train = torch.as_tensor(inputs[train])
    y_train = torch.as_tensor((landings[train] - mean) / std)
    for _ in range(steps):
        batch = torch.randint(0, len(train), (128,))
        loss = ((net(x_train[batch]).squeeze(1) - y_train[batch]) ** 2).mean()
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    with torch.no_grad():
        predicted_test = net(torch.as_tensor(inputs[test])).squeeze(1).numpy() * std + mean
        predicted_train = net(x_train).squeeze(1).numpy() * std + mean
    return np.abs(predicted_test - landings[test]), np.abs(predicted_train - landings[train])


if __name__ == "__main__":
    main()
