"""How much would aiming at the hit with a model of the hit gain? (An analysis, not an agent.)

Plays a finished Serve run's last checkpoint (seeds 10,000 + i, the training dynamics): even
episodes with the deterministic policy plus uniform noise of ±0.05, odd ones with SAC's own
sampled actions. Records every step up to the first hit, whether that step is the hit, and
where the hit's ball lands. Fits two MLPs on standardised (observation, action):

* a classifier of "this step is the hit" ([256, 256], logistic loss, all recorded steps);
* a regression of the landing x on the hit steps ([512, 256, 128], least squares, 80 % of them;
  the other 20 % give the held-out error).

Then evaluates the run's best policy (``best.pt``, as its final evaluation does: seeds from 0)
with a decision-time search: wherever the classifier reads the policy's own action as a hit,
``--candidates`` actions drawn uniformly within ``r`` (max-norm) of it, the policy's own among
them, are scored by the regression and the one predicted to land nearest the target is played
(candidates the classifier does not read as hits are never picked). ``r = 0`` is the policy
alone. The data are extra episodes beyond the run's budget, so this bounds what a planner fed
by them could gain; it is not a row of any table.

    .venv/bin/python scripts/hit_search_probe.py results/calibration/runs/<run> \\
        [--collect 3000] [--radii 0,0.1,0.2,0.5] [--episodes 500]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from tennis2d.agents.networks import mlp
from tennis2d.envs.single import TARGET_INDEX
from tennis2d.experiments import rl, stack
from tennis2d.files import load_checkpoint


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="a finished Serve run directory with checkpoint.pt and best.pt")
    ap.add_argument("--collect", type=int, default=3000, help="episodes played to fit on")
    ap.add_argument("--radii", default="0,0.1,0.2,0.5")
    ap.add_argument("--episodes", type=int, default=500, help="evaluation episodes per radius")
    ap.add_argument("--candidates", type=int, default=256)
    args = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    cfg = rl.read_run_config(args.run)
    policy, predictor = rl.load_run(args.run, "best", cfg=cfg)
    start = time.time()
    steps, actions, is_hit, landings = collect(args.run, args.collect)
    print(
        f"{len(steps)} steps, {int(is_hit.sum())} hits ({int(np.isfinite(landings).sum())} "
        f"landed) from {args.collect} episodes in {time.time() - start:.0f} s"
    )
    models = HitModels.fit(steps, actions, is_hit, landings)
    print(
        f"held-out landing error: median {np.median(models.held_out_error):.1f} px; classifier "
        f"reads {models.hit_recall:.3f} of hits as hits, {models.false_hits:.5f} of others"
    )
    base = stack.make_env(cfg, "train").unwrapped
    goal_px = lambda obs: base.x_from_obs(float(obs[models.goal_index]))  # noqa: E731
    generator = torch.Generator().manual_seed(0)
    evaluation = dataclasses.replace(cfg.evaluation, final_episodes=args.episodes)
    for radius in (float(r) for r in args.radii.split(",")):

        def planned(obs: np.ndarray, radius: float = radius) -> np.ndarray:
            action = np.asarray(policy(obs), np.float32)
            if radius == 0.0:
                return action
            return search(models, obs, action, goal_px(obs), radius, args.candidates, generator)

        m = rl.final_evaluation(dataclasses.replace(cfg, evaluation=evaluation), planned, "train",
                                predictor)  # fmt: skip
        error = m["landing_error"]
        print(
            f"r={radius}: SR {m['SR']:.1f} %, NPR {m['NPR']:.1f} %, median error "
            f"{error['median']:.1f} px (q25 {error['q25']:.1f}, q75 {error['q75']:.1f}), "
            f"{m['episodes']} episodes"
        )


def collect(run: str, episodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every step up to each episode's first hit: observations, actions, whether it is the
    hit, and the hit's landing x in px (NaN for the other steps and for hits that did not
    land)."""
    cfg = rl.read_run_config(run)
    (agent,) = rl.agents_of(load_checkpoint(f"{run}/checkpoint.pt"), training_state=True).values()
    policy = agent.policy()
    env = stack.make_env(cfg, "train")
    generator = torch.Generator().manual_seed(0)
    noise = np.random.default_rng(0)
    observations, actions, hits, landings = [], [], [], []
    for episode in range(episodes):
        obs, info = env.reset(seed=10_000 + episode)
        played, hit_at = [], None
        for _ in range(200):
            if episode % 2 == 0:  # the states the deterministic policy visits, and near them
                action = np.clip(policy(obs) + noise.uniform(-0.05, 0.05, agent.act_dim), -1, 1)
            else:
                x = torch.as_tensor(np.asarray(obs, np.float32)).unsqueeze(0)
                with torch.no_grad():
                    action = agent.actor.sample(x, generator)[0][0].numpy()
            if hit_at is None:  # the steps after the first hit are not recorded
                played.append((np.array(obs, np.float32), np.asarray(action, np.float32)))
            obs, _, terminated, truncated, info = env.step(action)
            if info["hit"] and hit_at is None:
                hit_at = len(played) - 1
            if terminated or truncated:
                break
        landing = info.get("landing_x")
        for t, (o, a) in enumerate(played):
            observations.append(o)
            actions.append(a)
            hits.append(t == hit_at)
            landings.append(landing if t == hit_at and landing is not None else np.nan)
    return (np.array(observations), np.array(actions), np.array(hits, bool),
            np.array(landings, np.float64))  # fmt: skip


@dataclasses.dataclass
class HitModels:
    """The classifier and the landing regression, with their inputs' standardisation."""

    classifier: nn.Module
    regression: nn.Module
    mean: torch.Tensor
    std: torch.Tensor
    landing_mean: float
    landing_std: float
    held_out_error: np.ndarray
    hit_recall: float
    false_hits: float
    goal_index: int = TARGET_INDEX  # the target's x (every stacked frame holds the same)

    @classmethod
    def fit(cls, observations: np.ndarray, actions: np.ndarray, is_hit: np.ndarray,
            landings: np.ndarray, steps: int = 4000) -> HitModels:  # fmt: skip
        inputs = np.concatenate([observations, actions], 1).astype(np.float32)
        mean, std = inputs.mean(0), inputs.std(0) + 1e-6
        x = torch.as_tensor((inputs - mean) / std)
        hit_labels = torch.as_tensor(is_hit, dtype=torch.float32)
        classifier = _fit(mlp(x.shape[1], [256, 256], 1), x, hit_labels,
                          nn.functional.binary_cross_entropy_with_logits, steps)  # fmt: skip
        landed = np.flatnonzero(np.isfinite(landings))
        order = np.random.default_rng(0).permutation(landed)
        k = int(0.8 * len(order))
        lm, ls = float(landings[landed].mean()), float(landings[landed].std())
        y = torch.as_tensor((landings - lm) / ls, dtype=torch.float32)
        regression = _fit(mlp(x.shape[1], [512, 256, 128], 1), x[order[:k]], y[order[:k]],
                          nn.functional.mse_loss, steps)  # fmt: skip
        with torch.no_grad():
            predicted = regression(x[order[k:]]).squeeze(1).numpy() * ls + lm
            read_as_hit = classifier(x).squeeze(1).numpy() > 0.0
        return cls(classifier, regression, torch.as_tensor(mean), torch.as_tensor(std), lm, ls,
                   np.abs(predicted - landings[order[k:]]), float(read_as_hit[is_hit].mean()),
                   float(read_as_hit[~is_hit].mean()))  # fmt: skip

    def read(self, obs: np.ndarray, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """For one observation and a batch of actions: whether each is read as the hit, and
        the landing x (px) the regression predicts for it."""
        o = torch.as_tensor(np.asarray(obs, np.float32)).expand(len(actions), -1)
        z = (torch.cat([o, actions], 1) - self.mean) / self.std
        with torch.no_grad():
            hit = self.classifier(z).squeeze(1) > 0.0
            landing = self.regression(z).squeeze(1) * self.landing_std + self.landing_mean
        return hit, landing


def search(
    models: HitModels | Callable[[np.ndarray, torch.Tensor], tuple[torch.Tensor, torch.Tensor]],
    obs: np.ndarray,
    action: np.ndarray,
    goal_x: float,
    radius: float,
    candidates: int,
    generator: torch.Generator,
) -> np.ndarray:
    """The policy's ``action`` unless it is read as a hit; then, of ``candidates`` actions within
    ``radius`` of it (itself the first) that are read as hits, the one predicted to land
    nearest ``goal_x``. ``models``: a :class:`HitModels` or any function with its ``read``'s
    signature."""
    read = models.read if isinstance(models, HitModels) else models
    base = torch.as_tensor(np.asarray(action, np.float32))
    pool = base + radius * (2 * torch.rand((candidates, base.numel()), generator=generator) - 1)
    pool[0] = base
    pool = pool.clamp(-1.0, 1.0)
    hit, landing = read(obs, pool)
    if not bool(hit[0]):
        return np.asarray(action, np.float32)
    error = (landing - goal_x).abs().masked_fill(~hit, float("inf"))
    return pool[int(torch.argmin(error))].numpy()


def _fit(net: nn.Module, x: torch.Tensor, y: torch.Tensor, loss: Callable, steps: int) -> nn.Module:
    optimiser = torch.optim.Adam(net.parameters(), 1e-3)
    for _ in range(steps):
        batch = torch.randint(0, len(x), (256,))
        value = loss(net(x[batch]).squeeze(1), y[batch])
        optimiser.zero_grad()
        value.backward()
        optimiser.step()
    return net


if __name__ == "__main__":
    main()
