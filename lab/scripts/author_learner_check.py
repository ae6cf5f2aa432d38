"""The lab's ``thesis_ddpg`` against the thesis author's own DDPG, update by update.

The author's ``agent.py`` (github:maytusp/tennis2d_RL; its ``optimize_model``, ``Actor``,
``Critic``) and ``ounoise.py`` are imported from a checkout the user gives and run unchanged,
beside :class:`tennis2d_lab.agents.thesis_ddpg.ThesisDDPG`:

1. **Updates.** Both learners start from the same weights (the author's networks', copied into
   ours) and hold the same synthetic transitions (a third of them terminal). Both are given the
   same batches, in the same order, for ``--updates`` updates: past the 1,000th, where the
   learning rates leave their 0.9 warm-up. After chosen updates the script records how far
   apart every parameter (actor, critic, both targets) is, relative to the largest parameter.
   The same is measured for the author's learner against itself, given each batch's rows in
   reverse order (the same sums, in another float order: how far last-bit differences alone
   carry two copies apart), and for variants of ours that each change one detail (what a
   wrong transcription costs).
2. **Exploration.** Both noise processes are driven by the same normal draws (NumPy's legacy
   generator, seeded alike) over three episodes (a new process each), the decay counted over
   the run's decisions; the script records the largest difference between the actions each
   explores with.

The learner check is generic: the action columns are the author's own, (force, torque) in
[0, 1]; the preset's order and signs are checked with the environment
(``author_env_check.py``).

    .venv/bin/python lab/scripts/author_learner_check.py --checkout ~/tennis2d_RL \\
        [--updates 1100] [--out results/author-reference/learner-check.json]
"""

from __future__ import annotations

import argparse
import importlib
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from tennis2d.files import write_json_atomic
from tennis2d.machine import cpu_model
from tennis2d_lab.agents.buffer import Batch
from tennis2d_lab.agents.thesis_ddpg import ThesisDDPG, ThesisDDPGConfig

OBS_DIM, ACT_DIM, HIDDEN = 52, 2, [512, 256, 128]  # the author's Serve: 4 frames of 13 values
CHECKPOINTS = (1, 10, 100, 500, 1000, 1001, 1100)
# One detail each, changed from the author's; each should move the weights far more than the
# last-bit differences of the faithful learner.
VARIANTS = {
    "no learning-rate warm-up": {"lr_warmup_factor": 1.0},
    "tau 0.005 (not 0.01)": {"tau": 0.005},
    "gamma 0.99 (not 1)": {"gamma": 0.99},
}


def import_author(checkout: Path) -> tuple[Any, Any]:
    """The author's ``agent`` and ``ounoise`` modules, from ``checkout`` (after ours on the path,
    so that its ``tennis2d.py`` cannot shadow our package)."""
    sys.path.append(str(checkout))
    agent, ounoise = importlib.import_module("agent"), importlib.import_module("ounoise")
    for module in (agent, ounoise):
        if Path(module.__file__).resolve().parent != checkout.resolve():
            raise SystemExit(f"{module.__name__} came from {module.__file__}, not {checkout}")
    return agent, ounoise


def linears(module: nn.Module) -> list[nn.Linear]:
    return [m for m in module.modules() if isinstance(m, nn.Linear)]


def copy_weights(source: nn.Module, target: nn.Module) -> None:
    pairs = list(zip(linears(source), linears(target), strict=True))
    with torch.no_grad():
        for s, t in pairs:
            t.weight.copy_(s.weight)
            t.bias.copy_(s.bias)


def distance(author_nets: list[nn.Module], our_nets: list[nn.Module]) -> float:
    """The largest parameter difference over all four networks, relative to the largest
    parameter's size."""
    diff = scale = 0.0
    for a, o in zip(author_nets, our_nets, strict=True):
        for la, lo in zip(linears(a), linears(o), strict=True):
            for pa, po in ((la.weight, lo.weight), (la.bias, lo.bias)):
                diff = max(diff, float((pa - po).detach().abs().max()))
                scale = max(scale, float(pa.detach().abs().max()))
    return diff / scale


def transitions(seed: int, n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    done = rng.random(n) < 1 / 3
    return {
        "obs": rng.uniform(-1, 1, (n, OBS_DIM)).astype(np.float32),
        "action": rng.uniform(0, 1, (n, ACT_DIM)).astype(np.float32),
        "reward": np.where(done, rng.random(n), 0.0).astype(np.float32),
        "next_obs": rng.uniform(-1, 1, (n, OBS_DIM)).astype(np.float32),
        "done": done,
    }


def author_learner(agent: Any, seed: int) -> dict[str, Any]:
    """The author's networks, optimisers and schedulers as main_rl.py builds them."""
    torch.manual_seed(seed)
    actor = agent.Actor(OBS_DIM, ACT_DIM, len(HIDDEN), HIDDEN)
    critic = agent.Critic(OBS_DIM + ACT_DIM, 1, len(HIDDEN), HIDDEN)
    actor_target = agent.Actor(OBS_DIM, ACT_DIM, len(HIDDEN), HIDDEN)
    critic_target = agent.Critic(OBS_DIM + ACT_DIM, 1, len(HIDDEN), HIDDEN)
    actor_target.load_state_dict(actor.state_dict())
    critic_target.load_state_dict(critic.state_dict())
    actor_opt = torch.optim.Adam(actor.parameters(), lr=1e-4)
    critic_opt = torch.optim.Adam(critic.parameters(), lr=1e-4)
    return {
        "actor": actor, "critic": critic, "actor_target": actor_target,
        "critic_target": critic_target, "actor_opt": actor_opt, "critic_opt": critic_opt,
        "actor_sched": torch.optim.lr_scheduler.ConstantLR(actor_opt, factor=0.9, total_iters=1e3),
        "critic_sched": torch.optim.lr_scheduler.ConstantLR(critic_opt, factor=0.9,
                                                            total_iters=1e3),
    }  # fmt: skip


def our_learner(author: dict[str, Any], **changes: Any) -> ThesisDDPG:
    config = replace(ThesisDDPGConfig(), **changes)
    ours = ThesisDDPG(OBS_DIM, ACT_DIM, config=config, seed=0, device="cpu")
    for name in ("actor", "critic", "actor_target", "critic_target"):
        copy_weights(author[name], getattr(ours, name))
    return ours


NETS = ("actor", "critic", "actor_target", "critic_target")


def author_memory(agent: Any, data: dict[str, np.ndarray]) -> Any:
    """The author's replay memory holding ``data`` (a terminal's next state is None)."""
    memory = agent.ReplayBuffer(10_000)
    for i in range(len(data["done"])):
        nxt = None if data["done"][i] else torch.from_numpy(data["next_obs"][i : i + 1])
        memory.push(torch.from_numpy(data["obs"][i : i + 1]),
                    torch.from_numpy(data["action"][i : i + 1]), nxt,
                    torch.tensor([float(data["reward"][i])]))  # fmt: skip
    return memory


def author_update(agent: Any, author: dict[str, Any], memory: Any, idx: np.ndarray) -> None:
    """One ``optimize_model`` of the author's, its batch the transitions ``idx`` in that order
    (in place of ``random.sample``), at main_rl.py's τ = 0.01 and γ = 1."""
    memory.sample = lambda _n: [memory.memory[i] for i in idx]
    agent.optimize_model(author["actor"], author["actor_target"], author["actor_opt"],
                         author["actor_sched"], author["critic"], author["critic_target"],
                         author["critic_opt"], author["critic_sched"], memory, 128, OBS_DIM,
                         0.01, 1, 0.0, 0.0, False)  # fmt: skip


def compare_updates(agent: Any, updates: int, seed: int, changes: dict[str, Any] | None) -> dict:
    """The author's learner and ours (with ``changes``) through the same ``updates`` batches;
    their distance at the checkpoints. ``changes=None``: the author's against itself, the
    second copy given each batch's rows in reverse order: the same sums in another float
    order, how far last-bit differences alone carry two runs apart."""
    data = transitions(seed, 1000)
    author = author_learner(agent, seed)
    memory = author_memory(agent, data)
    if changes is None:
        twin, twin_memory = author_learner(agent, seed), author_memory(agent, data)
        other = [twin[k] for k in NETS]
    else:
        ours = our_learner(author, **changes)
        other = [getattr(ours, k) for k in NETS]
    tensors = {k: torch.as_tensor(v, dtype=torch.float32) for k, v in data.items()}
    order = np.random.default_rng(seed + 1)
    out: dict[str, Any] = {"distance": {}}
    if changes is not None:
        out["learning_rates"] = {}
    for u in range(1, updates + 1):
        idx = order.choice(len(data["done"]), 128, replace=False)
        author_lr = [author[k].param_groups[0]["lr"] for k in ("actor_opt", "critic_opt")]
        author_update(agent, author, memory, idx)
        if changes is None:
            author_update(agent, twin, twin_memory, idx[::-1])
        else:
            t = torch.as_tensor(idx)
            ours.update(Batch(tensors["obs"][t], tensors["action"][t], tensors["reward"][t],
                              tensors["next_obs"][t], tensors["done"][t]))  # fmt: skip
            ours.updates += 1
        if u in CHECKPOINTS:
            out["distance"][str(u)] = distance([author[k] for k in NETS], other)
        if changes is not None and u in CHECKPOINTS:
            # the learning rates each used for update u (ours sets its own before the update)
            our_lr = [ours.actor_opt.param_groups[0]["lr"], ours.critic_opt.param_groups[0]["lr"]]
            out["learning_rates"][str(u)] = {"author": author_lr, "ours": our_lr}
    return out


def compare_noise(agent: Any, ounoise: Any, seed: int, episodes: int = 3,
                  length: int = 60) -> float:  # fmt: skip
    """The largest difference between the two learners' explored actions, both driven by the
    same normals; the decay counted over a run of ``episodes × length`` decisions scaled as the
    author's (0.6 × episodes × decisions)."""
    torch.manual_seed(seed)
    actor = agent.Actor(OBS_DIM, ACT_DIM, len(HIDDEN), HIDDEN)
    config = replace(ThesisDDPGConfig(), noise_mean=(0.5, 0.5), decisions_per_episode=length)
    ours = ThesisDDPG(OBS_DIM, ACT_DIM, config=config, seed=0, device="cpu")
    copy_weights(actor, ours.actor)
    obs = np.random.default_rng(seed).uniform(-1, 1, (episodes * length, OBS_DIM))
    obs = obs.astype(np.float32)
    decay = int(0.6 * episodes * length)
    np.random.seed(seed)
    theirs = []
    for e in range(episodes):
        noise = ounoise.OUNoise(action_dim=ACT_DIM, theta=0.3, max_sigma=0.8, min_sigma=0.2,
                                decay_period=decay)  # fmt: skip
        for k in range(length):
            step = e * length + k
            with torch.no_grad():
                a = noise.get_action(actor(torch.from_numpy(obs[step : step + 1])), step)
            theirs.append(2 * a.numpy()[0] - 1)
    ours.rng = np.random.RandomState(seed)  # the author's draws: np.random.randn
    mine = []
    for e in range(episodes):
        ours.start_episode(e, episodes)
        for k in range(length):
            mine.append(ours._explore_action(obs[e * length + k]))
            ours.steps += 1  # as observe() counts a stored decision
    return float(np.abs(np.array(mine) - np.array(theirs)).max())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkout", type=Path, required=True, help="the author's repository")
    parser.add_argument("--updates", type=int, default=max(CHECKPOINTS))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path,
                        default=Path("results/author-reference/learner-check.json"))  # fmt: skip
    ns = parser.parse_args(argv)
    torch.set_num_threads(1)
    agent, ounoise = import_author(ns.checkout)
    commit = subprocess.run(["git", "-C", str(ns.checkout), "rev-parse", "HEAD"],
                            capture_output=True, text=True).stdout.strip()  # fmt: skip
    result: dict[str, Any] = {
        "checkout_commit": commit or None, "cpu": cpu_model(), "torch": torch.__version__,
        "seed": ns.seed, "updates": ns.updates,
        "what": "distance: the largest parameter difference / the largest parameter, after each"
                " listed update; learning_rates: those each learner used for that update",
        "thesis_ddpg": compare_updates(agent, ns.updates, ns.seed, {}),
        "author_against_itself_rows_reversed": compare_updates(agent, ns.updates, ns.seed, None),
        "variants": {name: compare_updates(agent, ns.updates, ns.seed, changes)
                     for name, changes in VARIANTS.items()},
        "noise_max_action_difference": compare_noise(agent, ounoise, ns.seed),
    }  # fmt: skip
    write_json_atomic(ns.out, result)
    print(f"thesis_ddpg: {result['thesis_ddpg']['distance']}")
    rates = result["thesis_ddpg"]["learning_rates"].values()
    same = all(v["author"] == v["ours"] for v in rates)
    print(f"  the same learning rates at every checkpoint: {same}")
    twin = result["author_against_itself_rows_reversed"]["distance"]
    print(f"the author's against itself: {twin}")
    for name, d in result["variants"].items():
        print(f"{name}: {d['distance']}")
    print(f"noise: largest action difference {result['noise_max_action_difference']:.3g}")
    print(f"wrote {ns.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
