"""Training RL agents: episodes, periodic evaluation keeping the best model, resumable checkpoints.

It knows agents and environments through their interfaces only: a Gymnasium env with one agent,
or a PettingZoo parallel env with one independent agent per player (thesis §4.3.2: each has its
own actor, critic and buffer, all trained at the same time) — or one agent for several players
(self-play: the same object under each name; it acts for each and stores every player's
transitions in its one buffer). Episodes are played by :func:`tennis2d.episodes.play`.
``evaluate_fn(policy, episode) -> dict`` is given by the caller and scores a policy after
training episode ``episode``; ``score_key`` names the entry that picks the best model.

Files in ``out_dir``:

* ``checkpoint.pt``: everything needed to continue (agents with buffers, optimisers and RNG
  states, the logs so far), written atomically every ``checkpoint_every`` episodes;
* ``best.pt``: the policies of the best evaluation so far (``{"agents": ..., "extras": ...}``);
* ``episodes.csv``, ``evals.csv``: one row per training episode / evaluation, rewritten with
  each checkpoint, so they always agree with it; ``tb/``: the same as TensorBoard scalars.

Episode ``e`` is reset with its own seed, so a run killed at any moment and started again
continues from its last checkpoint and ends with the same numbers as one never interrupted.
A directory holding logs or a best model but no ``checkpoint.pt`` (e.g. a new checkout, where
the git-ignored checkpoint did not travel with the logs) cannot be continued: its files are
moved to ``restarted-N/`` (kept, not overwritten), a warning says so, and training starts at
episode 0.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.episodes import SINGLE, Step, is_multi_agent, parallel_view, play
from tennis2d.files import load_checkpoint, save_atomic, write_text_atomic
from tennis2d_lab.agents.base import OffPolicyAgent
from tennis2d_lab.agents.relabel import GoalRelabeler

__all__ = [
    "AgentTraining",
    "AgentTrainingConfig",
    "ObservationRecorder",
    "checkpointed_episode",
    "evaluation_diagnostics",
    "joint_policy",
    "logged_episode_lengths",
    "store_relabeled",
    "train_agents",
]

# What a run writes besides its checkpoint: meaningless without it once training restarts.
_RUN_LOGS = ("episodes.csv", "evals.csv", "best.pt", "tb")


def checkpointed_episode(out_dir: str | Path) -> int | None:
    """The episode a run in ``out_dir`` would continue from (its last checkpoint), or None if
    it has no checkpoint. Read from ``episodes.csv``, written with every checkpoint, so the
    (large) checkpoint itself is not loaded."""
    out = Path(out_dir)
    return _logged_episodes(out) if (out / "checkpoint.pt").exists() else None


def logged_episode_lengths(out_dir: str | Path) -> list[int]:
    """The agent steps of each training episode in ``out_dir/episodes.csv``, in order (empty if
    there is none). A row without a whole-number length is a ValueError."""
    try:
        with open(Path(out_dir) / "episodes.csv", newline="") as f:
            return [int(row["length"]) for row in csv.DictReader(f)]
    except FileNotFoundError:
        return []
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{out_dir}/episodes.csv: a row without a whole-number length: {e}") from e


def _logged_episodes(out: Path) -> int:
    """Rows in ``out/episodes.csv`` (one per episode; 0 if there is none)."""
    try:
        with open(out / "episodes.csv", newline="") as f:
            return max(sum(1 for _ in f) - 1, 0)
    except FileNotFoundError:
        return 0


@dataclass
class AgentTrainingConfig:
    episodes: int = 1000  # the thesis: 1,000 single-agent, 2,000 rally
    eval_every: int = 50  # training episodes between evaluations (0: only at the end)
    checkpoint_every: int = 25
    first_episode_seed: int = 10**9  # training episode e is reset with this + e
    tensorboard: bool = True
    progress: bool = True

    def __post_init__(self) -> None:
        for name in ("episodes", "checkpoint_every"):
            if int(getattr(self, name)) < 1:
                raise ValueError(
                    f"AgentTrainingConfig.{name} must be >= 1, got {getattr(self, name)}"
                )
        if self.eval_every < 0:
            raise ValueError(f"AgentTrainingConfig.eval_every must be >= 0, got {self.eval_every}")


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


def joint_policy(agents: dict[str, OffPolicyAgent]) -> Callable[[Any], Any]:
    """The deterministic policy of all agents: observations dict → actions dict, or, with
    one agent, observation → action."""
    if list(agents) == [SINGLE]:
        return agents[SINGLE].policy()
    policies = {name: a.policy() for name, a in agents.items()}
    return lambda observations: {name: policies[name](o) for name, o in observations.items()}


class ObservationRecorder:
    """A policy that records what it is asked: every observation, and each episode's first
    (an episode starts at :meth:`reset`, which ``episodes.play`` calls). ``policy`` maps an
    observation to an action, or an observations dict to an actions dict; the recorder keeps
    each player's observations under its name (one agent's under ``SINGLE``)."""

    def __init__(self, policy: Callable[[Any], Any]) -> None:
        self.policy = policy
        self.first: dict[str, list[Any]] = {}
        self.seen: dict[str, list[Any]] = {}
        self._starting = True

    def reset(self) -> None:
        if hasattr(self.policy, "reset"):
            self.policy.reset()
        self._starting = True

    def __call__(self, observation: Any) -> Any:
        named = observation if isinstance(observation, dict) else {SINGLE: observation}
        for name, obs in named.items():
            self.seen.setdefault(name, []).append(obs)
            if self._starting:
                self.first.setdefault(name, []).append(obs)
        self._starting = False
        return self.policy(observation)


def evaluation_diagnostics(
    agents: dict[str, OffPolicyAgent], recorder: ObservationRecorder, metrics: dict[str, Any]
) -> dict[str, float]:
    """Each distinct agent's :meth:`~OffPolicyAgent.diagnostics` over the observations of its
    players that ``recorder`` saw, with the episodes' mean return beside ``q_first``
    (``return_mean``, from the evaluation's ``AR``) and their difference (``q_overestimate``).
    One agent: plain keys; several: ``<name>/<key>`` under each agent's first player."""
    out: dict[str, float] = {}
    returns = metrics.get("AR")
    unique: dict[int, list[str]] = {}
    for name, agent in agents.items():
        unique.setdefault(id(agent), []).append(name)
    for names in unique.values():
        players = [n for n in names if recorder.seen.get(n)]
        if not players:
            continue
        first = [o for n in players for o in recorder.first.get(n, [])]
        seen = [o for n in players for o in recorder.seen[n]]
        diag = agents[names[0]].diagnostics(np.stack(first), np.stack(seen))
        if isinstance(returns, dict):  # the rally: each player's return
            realised = [float(returns[n]) for n in players if n in returns]
            mean_return = float(np.mean(realised)) if realised else None
        else:
            mean_return = None if returns is None else float(returns)
        if mean_return is not None and "q_first" in diag:
            diag["return_mean"] = mean_return
            diag["q_overestimate"] = diag["q_first"] - mean_return
        prefix = "" if len(agents) == 1 else f"{names[0]}/"
        out |= {f"{prefix}{k}": v for k, v in diag.items()}
    return out


def store_relabeled(
    agent: OffPolicyAgent, relabeler: GoalRelabeler, episode: list, last_info: dict[str, Any]
) -> int:
    """Store the relabeled copies of a finished ``episode`` (its transitions in order) in
    ``agent``'s buffer; returns the number of transitions stored."""
    extra = relabeler.relabel(episode, last_info)
    for transition in extra:
        agent.store(*transition)
    return len(extra)


class AgentTraining:
    """One training run of ``agents`` on ``env`` in ``out_dir``: :meth:`run` it (or continue it).

    The arguments are :func:`train_agents`'s. The steps, in order: :meth:`restore` the last
    checkpoint, then for each episode :meth:`play_episode`, :meth:`log_episode`, and on schedule
    :meth:`evaluate` (which keeps the best policy, :meth:`save_best`) and :meth:`checkpoint`.
    """

    def __init__(
        self,
        env: Any,
        agents: OffPolicyAgent | dict[str, OffPolicyAgent],
        config: AgentTrainingConfig,
        out_dir: str | Path,
        evaluate_fn: Callable[[Callable, int], dict[str, Any]] | None = None,
        score_key: str = "AR",
        meta: dict[str, Any] | None = None,
        extras: dict[str, Any] | None = None,
        relabelers: dict[str, GoalRelabeler] | None = None,
        upgrade_meta: Callable[[Any], Any] | None = None,
    ) -> None:
        self.upgrade_meta = upgrade_meta
        self.relabelers = relabelers or {}
        self.extras = {**(extras or {}), **{f"relabel/{n}": r for n, r in self.relabelers.items()}}
        self.out = Path(out_dir)
        self.out.mkdir(parents=True, exist_ok=True)
        self.agents = {SINGLE: agents} if isinstance(agents, OffPolicyAgent) else agents
        self.multi = is_multi_agent(env)
        if self.multi and set(self.agents) != set(env.possible_agents):
            raise ValueError(
                f"agents {sorted(self.agents)} != env agents {sorted(env.possible_agents)}"
            )
        if not self.multi and list(self.agents) != [SINGLE]:
            raise ValueError("a Gymnasium env takes exactly one agent")
        self.env = parallel_view(env)
        # Each distinct agent once, under its first player's name (self-play shares one).
        self.unique: dict[str, OffPolicyAgent] = {}
        for name, agent in self.agents.items():
            if all(agent is not a for a in self.unique.values()):
                self.unique[name] = agent
        self.config, self.evaluate_fn, self.score_key = config, evaluate_fn, score_key
        self.identity = json.dumps(
            {"config": dataclasses.asdict(config) | {"progress": None}, "meta": meta or {}},
            sort_keys=True,
        )
        self.start, self.episode_rows, self.eval_rows = 0, [], []
        self.best: dict[str, Any] = {"score": -math.inf, "episode": -1}
        # Training seconds (wall, CPU) before this process's start, restored from the
        # checkpoint: a run resumed across sessions reports what all its processes spent.
        self.elapsed, self.cpu_elapsed = 0.0, 0.0
        self.cpu_seconds = 0.0
        self.writer: Any = None

    @property
    def checkpoint_path(self) -> Path:
        return self.out / "checkpoint.pt"

    # -- the steps ----------------------------------------------------------------------
    def restore(self) -> None:
        """Continue from ``checkpoint.pt`` if there is one (refused if its settings differ)."""
        if not self.checkpoint_path.exists():
            self._set_aside_orphaned_logs()
            return
        ckpt = load_checkpoint(self.checkpoint_path)
        if self._stored_identity(ckpt.get("identity")) != self.identity:
            raise ValueError(
                f"{self.checkpoint_path} belongs to a run with other settings; "
                "use another --out or delete it"
            )
        for name, agent in self.unique.items():
            agent.load_state_dict(ckpt["agents"][name])
        for name, obj in self.extras.items():
            obj.load_state_dict(ckpt["extras"][name])
        self.start = int(ckpt["episode"])
        self.episode_rows, self.eval_rows = json.loads(ckpt["episodes"]), json.loads(ckpt["evals"])
        self.best, self.elapsed = json.loads(ckpt["best"]), float(ckpt["elapsed"])
        # Checkpoints written before CPU time was kept: one torch thread trains, so the wall
        # seconds stand in for the CPU seconds.
        self.cpu_elapsed = float(ckpt.get("cpu_elapsed", self.elapsed))

    def _set_aside_orphaned_logs(self) -> None:
        """Move logs left without a checkpoint to ``restarted-N/``, so the restart from episode
        0 does not overwrite them, and say so."""
        found = [self.out / name for name in _RUN_LOGS if (self.out / name).exists()]
        if not found:
            return
        n = 1
        while (kept := self.out / f"restarted-{n}").exists():
            n += 1
        kept.mkdir()
        logged = _logged_episodes(self.out)
        for path in found:
            path.rename(kept / path.name)
        warnings.warn(
            f"{self.out} has no checkpoint.pt but logs of an earlier start ({logged} episodes "
            f"in episodes.csv): training starts again at episode 0; the earlier files are kept "
            f"in {kept}",
            stacklevel=3,
        )

    def _stored_identity(self, identity: Any) -> Any:
        """A checkpoint's identity, its meta brought to today's form by ``upgrade_meta``."""
        if self.upgrade_meta is None or not isinstance(identity, str):
            return identity
        stored = json.loads(identity)
        stored["meta"] = self.upgrade_meta(stored.get("meta", {}))
        return json.dumps(stored, sort_keys=True)

    def play_episode(self, episode: int) -> tuple[int, dict[str, float]]:
        """One training episode: every transition observed, relabeled copies stored after it.
        Returns its length and each agent's return."""
        agents = self.agents
        for agent in self.unique.values():
            agent.start_episode(episode, self.config.episodes)
        played: dict[str, list] = {name: [] for name in self.relabelers}

        def act(observations: dict[str, Any]) -> dict[str, Any]:
            return {name: agents[name].act(o) for name, o in observations.items()}

        def observe(step: Step) -> None:
            for name, agent in agents.items():
                transition = (
                    step.observations[name], step.actions[name], step.rewards[name],
                    step.next_observations[name], step.terminations[name],
                )  # fmt: skip
                agent.observe(*transition)
                if name in played:
                    played[name].append(transition)

        result = play(self.env, act, self.config.first_episode_seed + episode, on_step=observe)
        for name, relabeler in self.relabelers.items():
            store_relabeled(agents[name], relabeler, played[name], result.infos.get(name, {}))
        return result.length, result.returns

    def log_episode(self, episode: int, length: int, returns: dict[str, float]) -> None:
        row: dict[str, Any] = {"episode": episode, "length": length}
        for name in self.agents:
            prefix = "" if not self.multi else f"{name}/"
            row[f"{prefix}return"] = returns[name]
            if name in self.unique:
                row |= {f"{prefix}{k}": v for k, v in self.unique[name].pop_losses().items()}
        row["noise_scale"] = getattr(next(iter(self.agents.values())).noise, "scale", 0.0)
        self.episode_rows.append(row)
        self._scalars("train", row, episode)

    def evaluate(self, episode: int) -> None:
        """Score the current policy; keep it (``best.pt``) if it is the best so far."""
        if self.evaluate_fn is None:
            return
        recorder = ObservationRecorder(joint_policy(self.agents))
        metrics = self.evaluate_fn(recorder, episode)
        score = float(metrics[self.score_key])
        row = {"episode": episode, "score": score}
        row |= evaluation_diagnostics(self.agents, recorder, metrics)
        for k, v in metrics.items():
            if isinstance(v, int | float):
                row[k] = v
            elif isinstance(v, dict):  # e.g. landing_error's quartiles: landing_error_median
                row |= {f"{k}_{sk}": sv for sk, sv in v.items() if isinstance(sv, int | float)}
        self.eval_rows.append(row)
        self._scalars("eval", row, episode)
        if score > self.best["score"]:
            self.best.update(score=score, episode=episode)
            self.save_best()

    def save_best(self) -> None:
        state = {
            "agents": {name: a.policy_state() for name, a in self.agents.items()},
            "extras": {name: obj.state_dict() for name, obj in self.extras.items()},
        }
        save_atomic(state, self.out / "best.pt")

    def checkpoint(self, episode: int) -> None:
        """Everything needed to continue after ``episode``, and the CSV logs, atomically."""
        self.seconds = self.elapsed + (time.perf_counter() - self._t0)
        self.cpu_seconds = self.cpu_elapsed + (time.process_time() - self._cpu0)
        state = {
            "identity": self.identity,
            "episode": episode,
            "agents": {name: a.state_dict() for name, a in self.unique.items()},
            "extras": {name: obj.state_dict() for name, obj in self.extras.items()},
            "episodes": json.dumps(self.episode_rows),
            "evals": json.dumps(self.eval_rows),
            "best": json.dumps(self.best),
            "elapsed": self.seconds,
            "cpu_elapsed": self.cpu_seconds,
        }
        save_atomic(state, self.checkpoint_path)
        write_text_atomic(self.out / "episodes.csv", _csv(self.episode_rows))
        write_text_atomic(self.out / "evals.csv", _csv(self.eval_rows))
        if self.writer is not None:
            self.writer.flush()

    def _scalars(self, group: str, row: dict[str, Any], episode: int) -> None:
        if self.writer is not None:
            for k, v in row.items():
                if k != "episode":
                    self.writer.add_scalar(f"{group}/{k}", v, episode)

    # -- the run ------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Train to ``config.episodes`` (continuing a checkpoint); return the run's summary."""
        from tqdm.auto import tqdm

        config = self.config
        self.restore()
        if config.tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            # purge_step drops events logged after the checkpoint by a run that was then killed.
            self.writer = SummaryWriter(str(self.out / "tb"), purge_step=self.start or None)
        self._t0, self.seconds = time.perf_counter(), self.elapsed
        self._cpu0, self.cpu_seconds = time.process_time(), self.cpu_elapsed
        bar = tqdm(total=config.episodes, initial=self.start, desc="train", unit="ep",
                   disable=not config.progress)  # fmt: skip
        if self.start == 0 and self.evaluate_fn is not None and config.eval_every:
            self.evaluate(0)  # the untrained policy: the first point of the learning curve
        for episode in range(self.start, config.episodes):
            done = episode + 1
            self.log_episode(done, *self.play_episode(episode))
            if (config.eval_every and done % config.eval_every == 0) or done == config.episodes:
                self.evaluate(done)
                bar.set_postfix(best=f"{self.best['score']:.3f}", at=self.best["episode"])
            if done % config.checkpoint_every == 0 or done == config.episodes:
                self.checkpoint(done)
            bar.update()
        bar.close()
        if self.writer is not None:
            self.writer.close()
        if not (self.out / "best.pt").exists():  # no evaluation at all: the last policy is kept
            self.save_best()
        return {
            "episodes": config.episodes,
            "best_score": self.best["score"],
            "best_episode": self.best["episode"],
            "steps": sum(a.steps for a in self.unique.values()),
            "updates": sum(a.updates for a in self.unique.values()),
            "train_seconds": float(self.seconds),
            "train_cpu_seconds": float(self.cpu_seconds),
            # what the processes before this one spent (a resumed run); the runner adds it to
            # this process's compute
            "earlier_compute": {"wall_seconds": self.elapsed, "cpu_seconds": self.cpu_elapsed},
        }


def train_agents(
    env: Any,
    agents: OffPolicyAgent | dict[str, OffPolicyAgent],
    config: AgentTrainingConfig,
    out_dir: str | Path,
    evaluate_fn: Callable[[Callable, int], dict[str, Any]] | None = None,
    score_key: str = "AR",
    meta: dict[str, Any] | None = None,
    extras: dict[str, Any] | None = None,
    relabelers: dict[str, GoalRelabeler] | None = None,
    upgrade_meta: Callable[[Any], Any] | None = None,
) -> dict[str, Any]:
    """Train (or continue training) ``agents`` on ``env``; return a summary of the run.

    ``meta`` (JSON-able) is stored with the checkpoint; a checkpoint written under different
    ``meta`` or ``config`` is refused rather than silently continued. ``extras`` are other
    objects whose state is part of the run (``state_dict`` / ``load_state_dict``: e.g. a
    dynamics model fine-tuned online); they are checkpointed, and saved with the best policy.
    ``relabelers``: a :class:`~tennis2d_lab.agents.relabel.GoalRelabeler` per agent name, whose
    extra transitions are stored after each episode (checkpointed with the run).
    ``upgrade_meta``: maps a checkpoint's stored ``meta`` to the form ``meta`` has today (a
    checkpoint from before a config key was added is then continued, not refused).
    """
    training = AgentTraining(
        env, agents, config, out_dir, evaluate_fn, score_key, meta, extras, relabelers,
        upgrade_meta,
    )  # fmt: skip
    return training.run()
