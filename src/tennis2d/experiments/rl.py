"""One RL training run from a config dict: the environment stack, the agents, the evaluations.

A run's config (all JSON) is what a table spec lists and what ``tennis2d train`` builds from its
flags; :func:`resolve` fills the defaults and refuses unknown keys. :func:`execute` trains it in
``run_dir`` (resumable, see :mod:`tennis2d.agents.training`), then evaluates the best model
under each named dynamics of ``evaluations`` and returns the result the runner stores.

Evaluation seeds: periodic evaluations use episodes ``10**6 + i``; the final one uses ``0 + i``,
the same episodes ``tennis2d evaluate`` plays by default, so a trained agent, the heuristic and
the random policy are compared on the very same serves.

DynARL (chapter 7) is the ``augment`` key: the environment stack ends with the augmentation
wrapper, whose predictor is the true dynamics (bound to each environment's own physics) or a
pretrained model (``dm``, ``l2cdm``: shipped in ``tennis2d/pretrained``; or a model file),
frozen, or fine-tuned online (``finetune``), in which case it is checkpointed with the agents
and its state at the best evaluation is saved with the best policy.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from tennis2d.agents import ALGOS, make_agent
from tennis2d.agents.relabel import GoalRelabeler, GoalSpec, parse_strategy
from tennis2d.agents.training import TrainConfig, joint_policy, train
from tennis2d.checkpoints import load_checkpoint, write_text_atomic
from tennis2d.envs.rally import MAX_CYCLES, RallyEnv
from tennis2d.envs.single import MAX_EPISODE_STEPS, TARGET_INDEX, Tennis2DEnv
from tennis2d.experiments.runner import Run
from tennis2d.metrics import evaluate
from tennis2d.wrappers import (
    STYLES,
    DynamicsAugment,
    FrameStack,
    PlanningStyle,
    RallyDynamicsAugment,
    RallyFrameStack,
)

__all__ = [
    "DEFAULTS",
    "ENV_VERSION",
    "execute",
    "load_policy",
    "load_run",
    "make_env",
    "make_predictor",
    "make_relabelers",
    "resolve",
    "selection_score",
]

PERIODIC_EVAL_SEED = 10**6
# The environments' rules version (the ``-v1`` of the Gymnasium ids). The table specs put it in
# every run's config, so the runner sets aside runs made under other rules instead of mixing
# them into a report.
ENV_VERSION = 1
SELECT_BY = ("AR", "SR", "average_hits")
PRETRAINED = Path(__file__).resolve().parents[1] / "pretrained"

DEFAULTS: dict[str, Any] = {
    "task": "counter",
    "algo": "ddpg",
    "env_version": ENV_VERSION,
    "reward": None,  # None: rbf for single tasks, counter_hit for the rally
    "distance_scale": 400.0,  # px: d = |x_target - x_drop| / distance_scale (single tasks)
    "style": "fe",
    "dynamics": None,  # training dynamics (a tennis2d.params.make_schedule spec)
    "episodes": 1000,
    "seed": 0,
    "frame_stack": 4,
    "eval_every": 50,
    "eval_episodes": 50,
    # The periodic evaluation's score that picks the best model: AR, SR (ties broken by AR)
    # or, in the rally, average_hits. None: AR for the single tasks, average_hits for the rally.
    "select_by": None,
    "final_eval_episodes": 1000,
    "evaluations": {"in": None},  # name -> dynamics of a final evaluation of the best model
    "agent": {},  # overrides of the algorithm's config dataclass
    "max_cycles": MAX_CYCLES,  # rally only
    "checkpoint_every": 25,
    # DynARL: None, or {"predictor": "true" | "dm" | "l2cdm" | a model file, "k": 4,
    # "finetune": false | true | {FinetunedPredictor options}}
    "augment": None,
    # Target relabeling (hindsight, beyond the thesis): None, "final" or "future:K" (single
    # tasks; see tennis2d.agents.relabel).
    "relabel": None,
}
AUGMENT_KEYS = {"predictor", "k", "finetune"}
TASKS = ("serve", "counter", "smash", "rally")


def resolve(config: dict[str, Any]) -> dict[str, Any]:
    """``config`` with the defaults filled in, validated."""
    unknown = sorted(set(config) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"unknown run config key(s) {unknown}; known: {sorted(DEFAULTS)}")
    cfg = {**DEFAULTS, **config}
    if cfg["task"] not in TASKS:
        raise ValueError(f"unknown task {cfg['task']!r}; known: {list(TASKS)}")
    if cfg["algo"] not in ALGOS:
        raise ValueError(f"unknown algo {cfg['algo']!r}; known: {sorted(ALGOS)}")
    if cfg["style"] not in STYLES:
        raise ValueError(f"unknown style {cfg['style']!r}; known: {sorted(STYLES)}")
    rally = cfg["task"] == "rally"
    if cfg["env_version"] != ENV_VERSION:
        raise ValueError(
            f"run config env_version {cfg['env_version']!r}: this tennis2d plays version "
            f"{ENV_VERSION} of the rules (success = the ball touching the drawn target)"
        )
    if cfg["select_by"] is None:
        cfg["select_by"] = "average_hits" if rally else "AR"
    if cfg["select_by"] not in SELECT_BY or (rally != (cfg["select_by"] == "average_hits")):
        known = ["average_hits"] if rally else ["AR", "SR"]
        raise ValueError(f"unknown select_by {cfg['select_by']!r} for this task; known: {known}")
    if cfg["relabel"] is not None:
        if rally:
            raise ValueError("relabel is for the single-agent tasks (the rally has no target)")
        parse_strategy(cfg["relabel"])
    scale = cfg["distance_scale"]
    if not isinstance(scale, int | float) or not math.isfinite(scale) or scale <= 0:
        raise ValueError(f"run config 'distance_scale' must be a positive number, got {scale!r}")
    if rally and cfg["style"] != "fe":
        raise ValueError("planning styles are for the single-agent tasks; the rally is 'fe'")
    if cfg["reward"] is None:
        cfg["reward"] = "counter_hit" if rally else "rbf"
    if rally and "tau" not in cfg["agent"]:
        cfg["agent"] = {**cfg["agent"], "tau": 0.001}  # the thesis's rally setting
    if cfg["style"] in ("sfe", "she") and "random_steps" not in cfg["agent"]:
        # One agent step per episode: warm up for 40 episodes, as 1,000 steps are in FE play.
        cfg["agent"] = {**cfg["agent"], "random_steps": 40}
    for key in ("episodes", "frame_stack", "final_eval_episodes", "eval_episodes"):
        if int(cfg[key]) != cfg[key] or cfg[key] < 1:
            raise ValueError(f"run config {key!r} must be a positive integer, got {cfg[key]!r}")
    if not isinstance(cfg["evaluations"], dict) or not cfg["evaluations"]:
        raise ValueError("run config 'evaluations' must be a non-empty dict name -> dynamics")
    aug = cfg["augment"]
    if aug is not None:
        if not isinstance(aug, dict) or "predictor" not in aug:
            raise ValueError("run config 'augment' must be a dict with a 'predictor'")
        unknown = sorted(set(aug) - AUGMENT_KEYS)
        if unknown:
            raise ValueError(f"unknown augment key(s) {unknown}; known: {sorted(AUGMENT_KEYS)}")
        cfg["augment"] = aug = {"k": 4, "finetune": False, **aug}
        if aug["predictor"] == "true" and aug["finetune"]:
            raise ValueError("the true dynamics cannot be fine-tuned; use a learnt predictor")
        if aug["predictor"] != "true":
            _model_path(aug["predictor"])  # a missing model fails now, not mid-sweep
    return cfg


def selection_score(metrics: dict[str, Any], select_by: str) -> float:
    """The score of a periodic evaluation that the best-model rule maximises. ``SR`` breaks its
    ties by AR: ``SR + AR / 1000`` (AR of the single tasks lies in [0, 1] and SR moves in steps
    of 100 / eval_episodes, so AR never outweighs one more success)."""
    if select_by == "SR":
        return float(metrics["SR"]) + float(metrics["AR"]) / 1000.0
    return float(metrics[select_by])


def _model_path(name: str) -> Path:
    path = PRETRAINED / f"{name}.pt" if name in ("dm", "l2cdm") else Path(name)
    if not path.exists():
        raise ValueError(f"no dynamics model {name!r} (looked for {path}); use dm, l2cdm or a file")
    return path


def make_predictor(cfg: dict[str, Any]) -> Any:
    """The run's learnt predictor (one object for its training and evaluation environments),
    or None: no DynARL, or the true dynamics (bound to each environment's own physics)."""
    aug = cfg["augment"]
    if aug is None or aug["predictor"] == "true":
        return None
    from tennis2d.dynamics.online import FinetunedPredictor
    from tennis2d.dynamics.predictors import LearntPredictor
    from tennis2d.dynamics.training import load_model

    model = load_model(_model_path(aug["predictor"]))
    if not aug["finetune"]:
        return LearntPredictor(model)
    options = aug["finetune"] if isinstance(aug["finetune"], dict) else {}
    variant = "dm" if aug["predictor"] == "dm" else "l2cdm"
    return FinetunedPredictor(model, **{"variant": variant, "seed": cfg["seed"], **options})


def _augment(env: Any, cfg: dict[str, Any], predictor: Any, learn: bool) -> Any:
    aug = cfg["augment"]
    if aug is None:
        return env
    if predictor is None:
        from tennis2d.dynamics.predictors import TruePredictor

        base = env.unwrapped
        predictor = TruePredictor(lambda: base.physics.params, base.court)
    wrapper = RallyDynamicsAugment if cfg["task"] == "rally" else DynamicsAugment
    return wrapper(env, predictor, aug["k"], learn=learn)


def _wrap_single(env: gym.Env, cfg: dict[str, Any], predictor: Any, learn: bool) -> Any:
    env = gym.wrappers.TimeLimit(env, MAX_EPISODE_STEPS)
    env = PlanningStyle(env, cfg["style"])
    return _augment(FrameStack(env, cfg["frame_stack"]), cfg, predictor, learn)


def make_env(
    cfg: dict[str, Any],
    dynamics: Any = "train",
    render_mode: str | None = None,
    predictor: Any = None,
    learn: bool = False,
) -> Any:
    """The environment stack the agent of ``cfg`` sees; ``dynamics="train"``: the training one.

    Single tasks: ``Tennis2DEnv`` → time limit → planning style → frame stack (→ DynARL
    augmentation). Rally: ``RallyEnv`` → frame stack (→ augmentation). ``predictor``: the
    learnt one to use (default: a fresh one from the config); ``learn``: let it fine-tune.
    """
    if predictor is None:
        predictor = make_predictor(cfg)
    dyn = cfg["dynamics"] if dynamics == "train" else dynamics
    if cfg["task"] == "rally":
        env: Any = RallyEnv(
            reward=cfg["reward"],
            dynamics=dyn,
            render_mode=render_mode,
            max_cycles=cfg["max_cycles"],
        )
        return _augment(RallyFrameStack(env, cfg["frame_stack"]), cfg, predictor, learn)
    env = Tennis2DEnv(
        cfg["task"], reward=cfg["reward"], dynamics=dyn, render_mode=render_mode,
        distance_scale=cfg["distance_scale"],
    )  # fmt: skip
    return _wrap_single(env, cfg, predictor, learn)


def _spaces(env: Any) -> dict[str, tuple[int, int]]:
    if hasattr(env, "possible_agents"):
        return {
            a: (env.observation_space(a).shape[0], env.action_space(a).shape[0])
            for a in env.possible_agents
        }
    return {"agent": (env.observation_space.shape[0], env.action_space.shape[0])}


def make_agents(cfg: dict[str, Any], env: Any, device: str = "auto") -> dict[str, Any]:
    """One agent per player, each seeded differently, all from the run's seed."""
    return {
        name: make_agent(
            cfg["algo"], o, a, dict(cfg["agent"]), seed=cfg["seed"] * 100 + i, device=device
        )
        for i, (name, (o, a)) in enumerate(_spaces(env).items())
    }


def make_relabelers(cfg: dict[str, Any], env: Any) -> dict[str, GoalRelabeler]:
    """The run's target relabeler (empty without ``relabel``): the goal is the target's x in
    every stacked frame, the achieved goal the landing's x, the reward the env's own."""
    if cfg["relabel"] is None:
        return {}
    base: Tennis2DEnv = env.unwrapped
    frame = base.observation_space.shape[0]
    spec = GoalSpec(
        indices=tuple(k * frame + TARGET_INDEX for k in range(cfg["frame_stack"])),
        achieved=lambda info: (
            None if info.get("landing_x") is None else base.x_to_obs(info["landing_x"])
        ),
        reward=lambda achieved, desired: base.landing_reward(
            base.x_from_obs(achieved), base.x_from_obs(desired)
        ),
        sample=lambda rng: base.x_to_obs(base.sample_target_x(rng)),
    )
    return {"agent": GoalRelabeler(spec, cfg["relabel"], seed=cfg["seed"] * 100 + 50)}


def read_run_config(run_dir: str | Path) -> dict[str, Any]:
    path = Path(run_dir) / "run.json"
    if not path.exists():
        raise FileNotFoundError(
            f"no run.json in {run_dir}: is it a tennis2d train --out directory?"
        )
    return resolve(json.loads(path.read_text()))


def load_run(run_dir: str | Path, which: str = "best", device: str = "cpu") -> tuple[Any, Any]:
    """``(policy, predictor)`` of a run directory (``best`` or ``checkpoint``): the trained
    policy, ready to act, and its learnt predictor as it was then (None if it has none)."""
    run_dir = Path(run_dir)
    path = run_dir / f"{which}.pt"
    if not path.exists():
        raise FileNotFoundError(
            f"no {path.name} in {run_dir}: is it a tennis2d train --out directory?"
        )
    blob = load_checkpoint(path)
    predictor = make_predictor(read_run_config(run_dir))
    if predictor is not None and "predictor" in blob.get("extras", {}):
        predictor.load_state_dict(blob["extras"]["predictor"])
    agents = {}
    # best.pt written before predictors were saved with it is the bare {player: policy} dict.
    policies = blob.get("agents", blob)
    for name, s in policies.items():  # a checkpoint's agent state holds its policy state too
        agent = make_agent(
            s["algo"], s["obs_dim"], s["act_dim"], json.loads(s["config"]), device=device
        )
        agent.load_policy_state(s)
        agents[name] = agent
    return joint_policy(agents), predictor


def load_policy(run_dir: str | Path, which: str = "best", device: str = "cpu") -> Any:
    """The trained policy of a run directory (``best`` or ``checkpoint``), ready to act."""
    return load_run(run_dir, which, device)[0]


class _FlightLog(gym.Wrapper):
    """Records the ball at every physics step and the first hit of each episode (for figures)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.episodes: list[dict[str, Any]] = []

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        x, y = self.env.unwrapped.physics._ball_values()[:2]
        self.episodes.append({"xy": [(x, y)], "hit": None, "success": False})
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        base = self.env.unwrapped
        x, y, vx, vy, _ = base.physics._ball_values()
        ep = self.episodes[-1]
        ep["xy"].append((x, y))
        if info["hit"] and ep["hit"] is None:
            ep["hit"] = (
                math.hypot(vx, vy),
                math.degrees(math.atan2(vy, vx)),
                abs(x - base.task.target_x),
            )
        ep["success"] = ep["success"] or bool(info["success"])
        return obs, reward, terminated, truncated, info


def _flight_summary(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-step mean/std of the ball's x and y over episodes (thesis Figs. 4.7-4.10, 7.7-7.10)
    and one (speed, angle, distance, success) point per hit (Figs. 5.3-5.4)."""
    longest = max(len(e["xy"]) for e in episodes)
    stats: dict[str, list] = {"n": [], "x_mean": [], "x_std": [], "y_mean": [], "y_std": []}
    for t in range(longest):
        pts = np.array([e["xy"][t] for e in episodes if len(e["xy"]) > t])
        stats["n"].append(len(pts))
        for i, c in enumerate("xy"):
            stats[f"{c}_mean"].append(round(float(pts[:, i].mean()), 2))
            stats[f"{c}_std"].append(round(float(pts[:, i].std()), 2))
    hits = [[round(v, 2) for v in e["hit"]] + [int(e["success"])] for e in episodes if e["hit"]]
    return {
        "trajectory": stats,
        "hits": {"columns": ["speed", "angle", "distance", "success"], "rows": hits},
    }


def final_evaluation(
    cfg: dict[str, Any], policy: Any, dynamics: Any, predictor: Any = None, progress: bool = False
) -> dict[str, Any]:
    """The thesis's evaluation of a trained policy: ``final_eval_episodes`` episodes from seed 0
    (a learnt predictor stays frozen)."""
    episodes = cfg["final_eval_episodes"]
    if cfg["task"] == "rally":
        env = make_env(cfg, dynamics, predictor=predictor)
        m = evaluate(policy, env, episodes, seed=0, progress=progress)
        m.pop("hits", None)
        return m
    base = Tennis2DEnv(
        cfg["task"], reward=cfg["reward"], dynamics=dynamics, distance_scale=cfg["distance_scale"]
    )
    log = _FlightLog(base)
    env = _wrap_single(log, cfg, predictor or make_predictor(cfg), learn=False)
    m = evaluate(policy, env, episodes, seed=0, progress=progress)
    m["flights"] = _flight_summary(log.episodes)
    return m


def execute(
    run: Run, run_dir: Path, progress: bool = False, device: str = "auto"
) -> dict[str, Any]:
    """Train the run (or continue it) and evaluate its best model; the runner's ``execute``."""
    cfg = resolve(run.config)
    run_dir.mkdir(parents=True, exist_ok=True)
    write_text_atomic(run_dir / "run.json", json.dumps(cfg, indent=2, sort_keys=True) + "\n")
    predictor = make_predictor(cfg)
    env = make_env(cfg, predictor=predictor, learn=True)
    eval_env = make_env(cfg, predictor=predictor, learn=False)
    agents = make_agents(cfg, env, device)
    extras = {"predictor": predictor} if hasattr(predictor, "observe") else {}
    score_key = "selection_score"

    def evaluate_fn(policy: Any) -> dict[str, Any]:
        m = evaluate(policy, eval_env, cfg["eval_episodes"], seed=PERIODIC_EVAL_SEED)
        m.pop("hits", None)
        m["selection_score"] = selection_score(m, cfg["select_by"])
        return m

    tc = TrainConfig(
        episodes=cfg["episodes"],
        eval_every=cfg["eval_every"],
        checkpoint_every=cfg["checkpoint_every"],
        seed=cfg["seed"],
        progress=progress,
    )
    summary = train(
        env, agents, tc, run_dir, evaluate_fn, score_key, meta=cfg, extras=extras,
        relabelers=make_relabelers(cfg, env),
    )  # fmt: skip
    if extras:
        summary["predictor_updates"] = predictor.updates
    policy, best_predictor = load_run(run_dir, device=device)
    evaluations = {
        name: final_evaluation(cfg, policy, dyn, best_predictor, progress)
        for name, dyn in cfg["evaluations"].items()
    }
    return {"train": summary, "evaluations": evaluations, "periodic": periodic(run_dir)}


PERIODIC_KEYS = ("episode", "selection_score", "HR", "NPR", "SR", "AR", "SR_40",
                 "landing_error_median", "average_hits")  # fmt: skip


def periodic(run_dir: Path) -> list[dict[str, float]]:
    """The periodic evaluations of a run (its ``evals.csv``), the columns that the reports'
    learning curves and stability need; kept in ``result.json``, which outlives the run dir."""
    import csv

    path = Path(run_dir) / "evals.csv"
    if not path.exists():
        return []
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [{k: float(r[k]) for k in PERIODIC_KEYS if r.get(k) not in (None, "")} for r in rows]
