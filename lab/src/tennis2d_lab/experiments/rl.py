"""One RL training run, start to end: its agents, their training, the final evaluations.

:func:`execute` is what the runner calls for each run of a table: it reads the run's
:class:`~tennis2d_lab.experiments.config.RunConfig`, writes ``run.json``, builds the predictor once
and the environments (:mod:`tennis2d_lab.experiments.stack`), trains the agents
(:mod:`tennis2d_lab.agents.agent_training`; resumable), then evaluates the best model under each
named dynamics of the config's evaluation and returns the result the runner stores.

Every seed of a run comes from :func:`tennis2d_lab.experiments.seeds.run_seeds` (``cfg.seeds``).
"""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path
from typing import Any

from tennis2d.episodes import is_multi_agent
from tennis2d.files import load_checkpoint, write_json_atomic
from tennis2d.metrics import evaluate
from tennis2d_lab.agents import make_agent
from tennis2d_lab.agents.agent_training import AgentTrainingConfig, train_agents
from tennis2d_lab.agents.relabel import GoalRelabeler
from tennis2d_lab.experiments.calibration import PHASES, goal_spec
from tennis2d_lab.experiments.config import ENV_VERSION, PRETRAINED, RunConfig
from tennis2d_lab.experiments.flights import FlightLog, flight_summary
from tennis2d_lab.experiments.loading import agents_of, load_run, read_run_config, with_phase
from tennis2d_lab.experiments.runner import Run
from tennis2d_lab.experiments.stack import make_env, make_predictor

__all__ = [
    "ENV_VERSION",
    "PRETRAINED",
    "calibration_phase",
    "execute",
    "final_evaluation",
    "fit_phase",
    "make_agents",
    "make_env",
    "make_predictor",
    "make_relabelers",
    "post_hoc_evaluation",
    "resolve",
    "selection_score",
    "training_identity",
]

PERIODIC_KEYS = ("episode", "selection_score", "HR", "NPR", "SR", "AR", "SR_40",
                 "landing_error_median", "average_hits", "target_slope",
                 # the learner's instruments (agent_training.evaluation_diagnostics)
                 "q_first", "return_mean", "q_overestimate", "saturated", "preact_abs")  # fmt: skip


def resolve(config: dict[str, Any] | RunConfig) -> RunConfig:
    """The run config of ``config`` (its JSON form), validated; see :class:`RunConfig`."""
    return RunConfig.from_dict(config)


def selection_score(metrics: dict[str, Any], select_by: str) -> float:
    """The score of a periodic evaluation that the best-model rule maximises. ``SR`` breaks its
    ties by AR: ``SR + AR / 1000`` (AR of the single tasks lies in [0, 1] and SR moves in steps
    of 100 / eval_episodes, so AR never outweighs one more success)."""
    if select_by == "SR":
        return float(metrics["SR"]) + float(metrics["AR"]) / 1000.0
    return float(metrics[select_by])


def _spaces(env: Any) -> dict[str, tuple[int, int]]:
    if is_multi_agent(env):
        return {
            a: (env.observation_space(a).shape[0], env.action_space(a).shape[0])
            for a in env.possible_agents
        }
    return {"agent": (env.observation_space.shape[0], env.action_space.shape[0])}


def make_agents(cfg: RunConfig, env: Any, device: str = "auto") -> dict[str, Any]:
    """One agent per player, each seeded differently, all from the run's seed; with
    ``self_play``, one agent (the first player's) for every player."""
    spaces, seeds = _spaces(env), cfg.seeds
    if cfg.self_play:
        (o, a), *_ = spaces.values()
        shared = make_agent(cfg.algo, o, a, dict(cfg.agent), seed=seeds.agent(0), device=device)
        return dict.fromkeys(spaces, shared)
    return {
        name: make_agent(cfg.algo, o, a, dict(cfg.agent), seed=seeds.agent(i), device=device)
        for i, (name, (o, a)) in enumerate(spaces.items())
    }


def make_relabelers(cfg: RunConfig, env: Any) -> dict[str, GoalRelabeler]:
    """The run's target relabeler (empty without ``relabel``), told the task's goal as
    :func:`~tennis2d_lab.experiments.calibration.goal_spec` gives it."""
    if cfg.relabel is None:
        return {}
    spec = goal_spec(cfg, env)
    return {"agent": GoalRelabeler(spec, cfg.relabel, seed=cfg.seeds.relabeler)}


def final_evaluation(
    cfg: RunConfig, policy: Any, dynamics: Any, predictor: Any = None, progress: bool = False
) -> dict[str, Any]:
    """The thesis's evaluation of a trained policy: ``final_episodes`` episodes from seed
    ``final_seed`` (0, the protocol's episodes, unless a study scores on its own range; a
    learnt predictor stays frozen); single tasks add the ball's flight statistics."""
    episodes, predictor = cfg.evaluation.final_episodes, predictor or make_predictor(cfg)
    first = cfg.seeds.first_final_episode
    if cfg.rally or cfg.preset is not None:  # (the flights are read off -v1's physics)
        env = make_env(cfg, dynamics, predictor=predictor)
        m = evaluate(policy, env, episodes, seed=first, progress=progress)
        m.pop("hits", None)
        return m
    logs: list[FlightLog] = []

    def log(env: Any) -> FlightLog:
        logs.append(FlightLog(env))
        return logs[-1]

    env = make_env(cfg, dynamics, predictor=predictor, inner=log)
    m = evaluate(policy, env, episodes, seed=first, progress=progress)
    m["flights"] = flight_summary(logs[0].episodes)
    return m


def fit_phase(
    key: str,
    cfg: RunConfig,
    run_dir: Path,
    device: str = "cpu",
    progress: bool = False,
    out_dir: Path | None = None,
) -> dict[str, float]:
    """The post-training phase ``key`` of a trained run fitted (and saved in ``out_dir``,
    default the run's directory) unless it is there; its figures. The best policy plays, as
    it is evaluated."""
    phase = PHASES[key]
    out = Path(run_dir if out_dir is None else out_dir)
    saved = out / phase.file
    if saved.exists():
        return dict(load_checkpoint(saved)["figures"])
    # The best policy as the run evaluates it: with its learnt predictor's state, if any.
    policy, predictor = load_run(run_dir, device=device, cfg=replace(cfg, **{key: None}))
    env = make_env(cfg, "train", predictor=predictor)
    return phase.fit(cfg, out, policy, progress, env)


def calibration_phase(
    cfg: RunConfig,
    run_dir: Path,
    device: str = "cpu",
    progress: bool = False,
    out_dir: Path | None = None,
) -> dict[str, float]:
    """Fit the goal calibration of a trained run (``calibration.pt``; see :func:`fit_phase`)."""
    return fit_phase("goal_calibration", cfg, run_dir, device, progress, out_dir)


def training_identity(config: Any) -> Any:
    """A run config's JSON form (or a stored one) without its post-training keys: what the
    training checkpoint is checked against (a finished run given a phase afterwards continues
    from its checkpoint instead of training anew)."""
    if not isinstance(config, dict):
        return config
    return {k: v for k, v in config.items() if k not in PHASES}


def post_hoc_evaluation(
    run_dir: Path,
    out_dir: Path,
    phase: str,
    settings: dict[str, Any],
    episodes: int | None = None,
    progress: bool = False,
) -> dict[str, Any]:
    """A post-training phase fitted afterwards on a finished single-task run (``tennis2d
    calibrate``; ``phase``: a key of ``PHASES``, ``settings`` its keys): the run's best policy
    on its final evaluation's episodes (``episodes`` of them, default the run's count), alone
    and with what the phase fitted, and the phase's figures; the fitted file and
    ``result.json`` written to ``out_dir``, nothing into the run."""
    if phase not in PHASES:
        raise ValueError(f"unknown phase {phase!r}; known: {sorted(PHASES)}")
    cfg = read_run_config(run_dir)
    for key in PHASES:
        if getattr(cfg, key) is not None:
            raise ValueError(f"{run_dir} already plays with its own {key}")
    if not (Path(run_dir) / "best.pt").exists():
        raise FileNotFoundError(f"no best.pt in {run_dir}: is it a finished run's directory?")
    fitted = replace(cfg, **{phase: dict(settings)})
    if episodes is not None:
        final = replace(cfg.evaluation, final_episodes=int(episodes))
        fitted = replace(fitted, evaluation=final)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures = fit_phase(phase, fitted, Path(run_dir), progress=progress, out_dir=out)
    (agent,) = agents_of(load_checkpoint(Path(run_dir) / "best.pt")).values()
    plain, predictor = load_run(run_dir, cfg=cfg)
    wrapped = with_phase(fitted, out, plain, agent.obs_dim, agent.act_dim)
    policies = {"plain": plain} | ({} if wrapped is plain else {PHASES[phase].policy_name: wrapped})
    result: dict[str, Any] = {"run": str(run_dir), PHASES[phase].figures_key: figures}
    dynamics = fitted.evaluation.dynamics.get("in", "train")  # the run's own final one
    for policy_name, policy in policies.items():
        metrics = final_evaluation(fitted, policy, dynamics, predictor, progress)
        metrics.pop("flights", None)
        result[policy_name] = metrics
    result["config"] = fitted.to_dict()
    write_json_atomic(out / "result.json", result)
    return result


def periodic(run_dir: Path) -> list[dict[str, float]]:
    """The periodic evaluations of a run (its ``evals.csv``), the columns that the reports'
    learning curves and stability need; kept in ``result.json``, which outlives the run dir."""
    path = Path(run_dir) / "evals.csv"
    if not path.exists():
        return []
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [{k: float(r[k]) for k in PERIODIC_KEYS if r.get(k) not in (None, "")} for r in rows]


def execute(
    run: Run, run_dir: Path, progress: bool = False, device: str = "auto"
) -> dict[str, Any]:
    """Train the run (or continue it) and evaluate its best model; the runner's ``execute``."""
    cfg = RunConfig.from_dict(run.config)
    run_dir.mkdir(parents=True, exist_ok=True)
    write_json_atomic(run_dir / "run.json", cfg.to_dict())
    meta = training_identity(cfg.to_dict())
    predictor = make_predictor(cfg)
    env = make_env(cfg, predictor=predictor, learn=True)
    eval_env = make_env(cfg, predictor=predictor, learn=False)
    agents = make_agents(cfg, env, device)
    extras = {"predictor": predictor} if hasattr(predictor, "observe") else {}
    ev = cfg.evaluation

    def evaluate_fn(policy: Any, episode: int) -> dict[str, Any]:
        first = cfg.seeds.periodic_episodes(episode, ev.episodes, ev.fresh)
        m = evaluate(policy, eval_env, ev.episodes, seed=first)
        m.pop("hits", None)
        m["selection_score"] = selection_score(m, ev.select_by)
        return m

    training = AgentTrainingConfig(
        episodes=cfg.episodes, eval_every=ev.every, checkpoint_every=cfg.checkpoint_every,
        first_episode_seed=cfg.seeds.first_training_episode, progress=progress,
    )  # fmt: skip
    summary = train_agents(
        env, agents, training, run_dir, evaluate_fn, "selection_score", meta=meta,
        extras=extras, relabelers=make_relabelers(cfg, env),
        upgrade_meta=lambda stored: training_identity(RunConfig.upgrade(stored)),
    )  # fmt: skip
    if "predictor" in extras:
        summary["predictor_updates"] = predictor.updates
    for key, phase in PHASES.items():
        if getattr(cfg, key) is not None:
            summary[phase.figures_key] = fit_phase(key, cfg, run_dir, device, progress)
    policy, best_predictor = load_run(run_dir, device=device, cfg=cfg)
    evaluations = {
        name: final_evaluation(cfg, policy, dyn, best_predictor, progress)
        for name, dyn in ev.dynamics.items()
    }
    earlier = summary.pop("earlier_compute")  # the runner's to count, not a training figure
    return {
        "train": summary, "evaluations": evaluations, "periodic": periodic(run_dir),
        "earlier_compute": earlier,
    }  # fmt: skip
