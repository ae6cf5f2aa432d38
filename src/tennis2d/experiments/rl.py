"""One RL training run from a config dict: the environment stack, the agents, the evaluations.

A run's config (all JSON) is what a table spec lists and what ``tennis2d train`` builds from its
flags; :func:`resolve` fills the defaults and refuses unknown keys. :func:`execute` trains it in
``run_dir`` (resumable, see :mod:`tennis2d.agents.training`), then evaluates the best model
under each named dynamics of ``evaluations`` and returns the result the runner stores.

Evaluation seeds: periodic evaluations use episodes ``10**6 + i``; the final one uses ``0 + i``,
the same episodes ``tennis2d evaluate`` plays by default, so a trained agent, the heuristic and
the random policy are compared on the very same serves.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from tennis2d.agents import ALGOS, make_agent
from tennis2d.agents.training import TrainConfig, joint_policy, load_checkpoint, train
from tennis2d.envs.rally import MAX_CYCLES, RallyEnv
from tennis2d.envs.single import MAX_EPISODE_STEPS, Tennis2DEnv
from tennis2d.experiments.runner import Run
from tennis2d.metrics import evaluate
from tennis2d.wrappers import STYLES, FrameStack, PlanningStyle, RallyFrameStack

__all__ = ["DEFAULTS", "execute", "load_policy", "make_env", "resolve"]

PERIODIC_EVAL_SEED = 10**6

DEFAULTS: dict[str, Any] = {
    "task": "counter",
    "algo": "ddpg",
    "reward": None,  # None: rbf for single tasks, counter_hit for the rally
    "style": "fe",
    "dynamics": None,  # training dynamics (a tennis2d.params.make_schedule spec)
    "episodes": 1000,
    "seed": 0,
    "frame_stack": 4,
    "eval_every": 50,
    "eval_episodes": 50,
    "final_eval_episodes": 1000,
    "evaluations": {"in": None},  # name -> dynamics of a final evaluation of the best model
    "agent": {},  # overrides of the algorithm's config dataclass
    "max_cycles": MAX_CYCLES,  # rally only
    "checkpoint_every": 25,
}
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
    if rally and cfg["style"] != "fe":
        raise ValueError("planning styles are for the single-agent tasks; the rally is 'fe'")
    if cfg["reward"] is None:
        cfg["reward"] = "counter_hit" if rally else "rbf"
    if rally and "tau" not in cfg["agent"]:
        cfg["agent"] = {**cfg["agent"], "tau": 0.001}  # the thesis's rally setting
    for key in ("episodes", "frame_stack", "final_eval_episodes", "eval_episodes"):
        if int(cfg[key]) != cfg[key] or cfg[key] < 1:
            raise ValueError(f"run config {key!r} must be a positive integer, got {cfg[key]!r}")
    if not isinstance(cfg["evaluations"], dict) or not cfg["evaluations"]:
        raise ValueError("run config 'evaluations' must be a non-empty dict name -> dynamics")
    return cfg


def make_env(cfg: dict[str, Any], dynamics: Any = "train", render_mode: str | None = None) -> Any:
    """The environment stack the agent of ``cfg`` sees; ``dynamics="train"``: the training one.

    Single tasks: ``Tennis2DEnv`` → time limit → planning style → frame stack. Rally:
    ``RallyEnv`` → frame stack.
    """
    dyn = cfg["dynamics"] if dynamics == "train" else dynamics
    if cfg["task"] == "rally":
        env: Any = RallyEnv(
            reward=cfg["reward"],
            dynamics=dyn,
            render_mode=render_mode,
            max_cycles=cfg["max_cycles"],
        )
        return RallyFrameStack(env, cfg["frame_stack"])
    env = Tennis2DEnv(cfg["task"], reward=cfg["reward"], dynamics=dyn, render_mode=render_mode)
    env = gym.wrappers.TimeLimit(env, MAX_EPISODE_STEPS)
    env = PlanningStyle(env, cfg["style"])
    return FrameStack(env, cfg["frame_stack"])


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


def load_policy(run_dir: str | Path, which: str = "best", device: str = "cpu") -> Any:
    """The trained policy of a run directory (``best`` or ``checkpoint``), ready to act."""
    run_dir = Path(run_dir)
    path = run_dir / f"{which}.pt"
    if not path.exists():
        raise FileNotFoundError(
            f"no {path.name} in {run_dir}: is it a tennis2d train --out directory?"
        )
    state = load_checkpoint(path)
    if which == "checkpoint":
        state = state["agents"]
    agents = {}
    for name, s in state.items():
        agent = make_agent(
            s["algo"], s["obs_dim"], s["act_dim"], json.loads(s["config"]), device=device
        )
        agent.load_policy_state(s)
        agents[name] = agent
    return joint_policy(agents)


def read_run_config(run_dir: str | Path) -> dict[str, Any]:
    path = Path(run_dir) / "run.json"
    if not path.exists():
        raise FileNotFoundError(
            f"no run.json in {run_dir}: is it a tennis2d train --out directory?"
        )
    return resolve(json.loads(path.read_text()))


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
    cfg: dict[str, Any], policy: Any, dynamics: Any, progress: bool = False
) -> dict[str, Any]:
    """The thesis's evaluation of a trained policy: ``final_eval_episodes`` episodes from seed 0."""
    episodes = cfg["final_eval_episodes"]
    if cfg["task"] == "rally":
        env = make_env(cfg, dynamics)
        m = evaluate(policy, env, episodes, seed=0, progress=progress)
        m.pop("hits", None)
        return m
    base = Tennis2DEnv(cfg["task"], reward=cfg["reward"], dynamics=dynamics)
    log = _FlightLog(base)
    env = FrameStack(
        PlanningStyle(gym.wrappers.TimeLimit(log, MAX_EPISODE_STEPS), cfg["style"]),
        cfg["frame_stack"],
    )
    m = evaluate(policy, env, episodes, seed=0, progress=progress)
    m["flights"] = _flight_summary(log.episodes)
    return m


def execute(
    run: Run, run_dir: Path, progress: bool = False, device: str = "auto"
) -> dict[str, Any]:
    """Train the run (or continue it) and evaluate its best model; the runner's ``execute``."""
    cfg = resolve(run.config)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "run.json").write_text(json.dumps(cfg, indent=2, sort_keys=True) + "\n")
    env, eval_env = make_env(cfg), make_env(cfg)
    agents = make_agents(cfg, env, device)
    rally = cfg["task"] == "rally"
    score_key = "average_hits" if rally else "AR"

    def evaluate_fn(policy: Any) -> dict[str, Any]:
        m = evaluate(policy, eval_env, cfg["eval_episodes"], seed=PERIODIC_EVAL_SEED)
        m.pop("hits", None)
        return m

    tc = TrainConfig(
        episodes=cfg["episodes"],
        eval_every=cfg["eval_every"],
        checkpoint_every=cfg["checkpoint_every"],
        seed=cfg["seed"],
        progress=progress,
    )
    summary = train(env, agents, tc, run_dir, evaluate_fn, score_key, meta=cfg)
    policy = load_policy(run_dir, device=device)
    evaluations = {
        name: final_evaluation(cfg, policy, dyn, progress)
        for name, dyn in cfg["evaluations"].items()
    }
    return {"train": summary, "evaluations": evaluations}
