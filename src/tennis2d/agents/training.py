"""The training loop: episodes, periodic evaluation keeping the best model, resumable checkpoints.

It knows agents and environments through their interfaces only: a Gymnasium env with one agent,
or a PettingZoo parallel env with one independent agent per player (thesis §4.3.2: each has its
own actor, critic and buffer, all trained at the same time). ``evaluate_fn(policy) -> dict`` is
given by the caller and scores a policy; ``score_key`` names the entry that picks the best model.

Files in ``out_dir``:

* ``checkpoint.pt``: everything needed to continue (agents with buffers, optimisers and RNG
  states, the logs so far), written atomically every ``checkpoint_every`` episodes;
* ``best.pt``: the policies of the best evaluation so far (``{"agents": ..., "extras": ...}``);
* ``episodes.csv``, ``evals.csv``: one row per training episode / evaluation, rewritten with
  each checkpoint, so they always agree with it; ``tb/``: the same as TensorBoard scalars.

Episode ``e`` is reset with its own seed, so a run killed at any moment and started again
continues from its last checkpoint and ends with the same numbers as one never interrupted.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.agents.base import OffPolicyAgent
from tennis2d.agents.relabel import GoalRelabeler
from tennis2d.checkpoints import load_checkpoint, save_atomic, write_text_atomic

__all__ = ["TrainConfig", "joint_policy", "train"]

SINGLE = "agent"  # the one agent's name when the environment is a Gymnasium env


@dataclass
class TrainConfig:
    episodes: int = 1000  # the thesis: 1,000 single-agent, 2,000 rally
    eval_every: int = 50  # training episodes between evaluations (0: only at the end)
    checkpoint_every: int = 25
    seed: int = 0
    tensorboard: bool = True
    progress: bool = True

    def __post_init__(self) -> None:
        for name in ("episodes", "checkpoint_every"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"TrainConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.eval_every < 0:
            raise ValueError(f"TrainConfig.eval_every must be >= 0, got {self.eval_every}")


def _csv(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return ""
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


class _OneAgent:
    """A Gymnasium env seen through the parallel API, with one agent named ``agent``."""

    def __init__(self, env: Any) -> None:
        self.env = env
        self.possible_agents = [SINGLE]
        self.agents: list[str] = []

    def reset(self, seed: int) -> tuple[dict[str, np.ndarray], dict]:
        obs, info = self.env.reset(seed=seed)
        self.agents = [SINGLE]
        return {SINGLE: obs}, {SINGLE: info}

    def step(self, actions: dict[str, np.ndarray]) -> tuple[dict, dict, dict, dict, dict]:
        obs, reward, terminated, truncated, info = self.env.step(actions[SINGLE])
        if terminated or truncated:
            self.agents = []
        return (
            {SINGLE: obs}, {SINGLE: reward}, {SINGLE: terminated}, {SINGLE: truncated},
            {SINGLE: info},
        )  # fmt: skip


def joint_policy(agents: dict[str, OffPolicyAgent]) -> Callable[[Any], Any]:
    """The deterministic policy of all agents: observations dict → actions dict, or, with
    one agent, observation → action."""
    if list(agents) == [SINGLE]:
        return agents[SINGLE].policy()
    policies = {name: a.policy() for name, a in agents.items()}
    return lambda observations: {name: policies[name](o) for name, o in observations.items()}


def _episode_seed(seed: int, episode: int) -> int:
    # Training episodes never share a seed with evaluations (which count up from 0 or 10**6).
    return 10**9 + seed * 10**6 + episode


def train(
    env: Any,
    agents: OffPolicyAgent | dict[str, OffPolicyAgent],
    config: TrainConfig,
    out_dir: str | Path,
    evaluate_fn: Callable[[Callable], dict[str, Any]] | None = None,
    score_key: str = "AR",
    meta: dict[str, Any] | None = None,
    extras: dict[str, Any] | None = None,
    relabelers: dict[str, GoalRelabeler] | None = None,
) -> dict[str, Any]:
    """Train (or continue training) ``agents`` on ``env``; return a summary of the run.

    ``meta`` (JSON-able) is stored with the checkpoint; a checkpoint written under different
    ``meta`` or ``config`` is refused rather than silently continued. ``extras`` are other
    objects whose state is part of the run (``state_dict`` / ``load_state_dict``: e.g. a
    dynamics model fine-tuned online); they are checkpointed, and saved with the best policy.
    ``relabelers``: a :class:`~tennis2d.agents.relabel.GoalRelabeler` per agent name, whose
    extra transitions are stored after each episode (checkpointed with the run).
    """
    relabelers = relabelers or {}
    extras = {**(extras or {}), **{f"relabel/{n}": r for n, r in relabelers.items()}}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(agents, OffPolicyAgent):
        agents = {SINGLE: agents}
    multi = hasattr(env, "possible_agents")
    if multi and set(agents) != set(env.possible_agents):
        raise ValueError(f"agents {sorted(agents)} != env agents {sorted(env.possible_agents)}")
    if not multi and list(agents) != [SINGLE]:
        raise ValueError("a Gymnasium env takes exactly one agent")
    penv = env if multi else _OneAgent(env)
    identity = json.dumps(
        {"config": dataclasses.asdict(config) | {"progress": None}, "meta": meta or {}},
        sort_keys=True,
    )

    start, episode_rows, eval_rows = 0, [], []
    best = {"score": -math.inf, "episode": -1}
    elapsed = 0.0
    ckpt_path = out / "checkpoint.pt"
    if ckpt_path.exists():
        ckpt = load_checkpoint(ckpt_path)
        if ckpt.get("identity") != identity:
            raise ValueError(
                f"{ckpt_path} belongs to a run with other settings; use another --out or delete it"
            )
        for name, agent in agents.items():
            agent.load_state_dict(ckpt["agents"][name])
        for name, obj in extras.items():
            obj.load_state_dict(ckpt["extras"][name])
        start = int(ckpt["episode"])
        episode_rows, eval_rows = json.loads(ckpt["episodes"]), json.loads(ckpt["evals"])
        best, elapsed = json.loads(ckpt["best"]), float(ckpt["elapsed"])

    writer = None
    if config.tensorboard:
        from torch.utils.tensorboard import SummaryWriter

        # purge_step drops events logged after the checkpoint by a run that was then killed.
        writer = SummaryWriter(str(out / "tb"), purge_step=start if start else None)

    def evaluate(episode: int) -> None:
        if evaluate_fn is None:
            return
        metrics = evaluate_fn(joint_policy(agents))
        score = float(metrics[score_key])
        row = {"episode": episode, "score": score}
        for k, v in metrics.items():
            if isinstance(v, int | float):
                row[k] = v
            elif isinstance(v, dict):  # e.g. landing_error's quartiles: landing_error_median
                row |= {f"{k}_{sk}": sv for sk, sv in v.items() if isinstance(sv, int | float)}
        eval_rows.append(row)
        if writer is not None:
            for k, v in row.items():
                if k != "episode":
                    writer.add_scalar(f"eval/{k}", v, episode)
        if score > best["score"]:
            best.update(score=score, episode=episode)
            save_best()

    def save_best() -> None:
        state = {
            "agents": {name: a.policy_state() for name, a in agents.items()},
            "extras": {name: obj.state_dict() for name, obj in extras.items()},
        }
        save_atomic(state, out / "best.pt")

    def checkpoint(episode: int) -> None:
        timing["elapsed"] = elapsed + (time.perf_counter() - t0)
        state = {
            "identity": identity,
            "episode": episode,
            "agents": {name: a.state_dict() for name, a in agents.items()},
            "extras": {name: obj.state_dict() for name, obj in extras.items()},
            "episodes": json.dumps(episode_rows),
            "evals": json.dumps(eval_rows),
            "best": json.dumps(best),
            "elapsed": timing["elapsed"],
        }
        save_atomic(state, ckpt_path)
        write_text_atomic(out / "episodes.csv", _csv(episode_rows))
        write_text_atomic(out / "evals.csv", _csv(eval_rows))
        if writer is not None:
            writer.flush()

    from tqdm.auto import tqdm

    t0 = time.perf_counter()
    timing = {"elapsed": elapsed}
    bar = tqdm(
        total=config.episodes, initial=start, desc="train", unit="ep", disable=not config.progress
    )
    if start == 0 and evaluate_fn is not None and config.eval_every:
        evaluate(0)  # the untrained policy: the first point of the learning curve
    for episode in range(start, config.episodes):
        for agent in agents.values():
            agent.start_episode(episode, config.episodes)
        observations = penv.reset(seed=_episode_seed(config.seed, episode))[0]
        returns = dict.fromkeys(agents, 0.0)
        length = 0
        played: dict[str, list] = {name: [] for name in relabelers}
        infos: dict[str, Any] = {}
        while penv.agents:
            actions = {name: agents[name].act(o) for name, o in observations.items()}
            next_obs, rewards, terms, truncs, infos = penv.step(actions)
            for name, agent in agents.items():
                transition = (
                    observations[name],
                    actions[name],
                    rewards[name],
                    next_obs[name],
                    terms[name],
                )
                agent.observe(*transition)
                if name in played:
                    played[name].append(transition)
                returns[name] += float(rewards[name])
            observations = next_obs
            length += 1
        for name, relabeler in relabelers.items():
            for transition in relabeler.relabel(played[name], infos.get(name, {})):
                agents[name].store(*transition)
        row: dict[str, Any] = {"episode": episode + 1, "length": length}
        for name, agent in agents.items():
            prefix = "" if not multi else f"{name}/"
            row[f"{prefix}return"] = returns[name]
            row |= {f"{prefix}{k}": v for k, v in agent.pop_losses().items()}
        row["noise_scale"] = getattr(next(iter(agents.values())).noise, "scale", 0.0)
        episode_rows.append(row)
        if writer is not None:
            for k, v in row.items():
                if k != "episode":
                    writer.add_scalar(f"train/{k}", v, episode + 1)
        done = episode + 1
        if (config.eval_every and done % config.eval_every == 0) or done == config.episodes:
            evaluate(done)
            bar.set_postfix(best=f"{best['score']:.3f}", at=best["episode"])
        if done % config.checkpoint_every == 0 or done == config.episodes:
            checkpoint(done)
        bar.update()
    bar.close()
    if writer is not None:
        writer.close()
    if not (out / "best.pt").exists():  # no evaluation at all: the last policy is the one kept
        save_best()
    return {
        "episodes": config.episodes,
        "best_score": best["score"],
        "best_episode": best["episode"],
        "steps": sum(a.steps for a in agents.values()),
        "updates": sum(a.updates for a in agents.values()),
        "train_seconds": float(timing["elapsed"]),
    }
