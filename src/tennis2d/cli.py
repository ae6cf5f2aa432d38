"""The ``tennis2d`` command line: the benchmark's commands, and the lab's when it is installed.

tennis2d evaluate counter --policy heuristic --episodes 1000 --seed 0 [--json]
tennis2d record serve --policy heuristic --out serve.gif
tennis2d play counter
tennis2d demo --out results/demo

The lab (``tennis2d-lab``, ``lab/`` in the repository) adds its commands — ``train``,
``reproduce``, ``verdicts``, ``calibrate``, ``watch``, ``dynamics`` — and a ``--checkpoint``
option to ``evaluate`` and ``record``, through the ``tennis2d.commands`` entry point: each
entry is a function given the subcommands (:data:`Commands`) to add to.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
from collections.abc import Callable
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from tennis2d import __version__
from tennis2d.envs import PRESETS, ThesisEnv, make_env
from tennis2d.episodes import SINGLE, is_multi_agent, parallel_policy, parallel_view, play
from tennis2d.files import write_text_atomic
from tennis2d.machine import cpu_model
from tennis2d.markdown import metrics_table
from tennis2d.metrics import evaluate, evaluate_parallel
from tennis2d.policies import HeuristicPolicy, KeyboardPolicy, RallyHeuristic, RandomPolicy
from tennis2d.tasks import TASK_NAMES

__all__ = ["PLUGIN_GROUP", "POLICIES", "Commands", "build_parser", "main", "make_policy"]

POLICIES = ("heuristic", "random")
PLUGIN_GROUP = "tennis2d.commands"
# The lab's commands, named so that ``tennis2d train`` without the lab says what to install.
LAB_COMMANDS = ("train", "reproduce", "verdicts", "calibrate", "watch", "dynamics")


class Commands:
    """The subcommands a plugin extends: ``sub`` to add parsers to, ``parsers`` by name."""

    def __init__(self, sub: Any) -> None:
        self.sub = sub
        self.parsers: dict[str, argparse.ArgumentParser] = {}

    def add(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        self.parsers[name] = parser = self.sub.add_parser(name, **kwargs)
        return parser


def make_policy(name: str, env: Any, seed: int) -> Any:
    """A policy by name for ``env``: single-agent ones take an observation, rally ones a dict."""
    rally = is_multi_agent(env)
    if name == "heuristic" and isinstance(getattr(env, "unwrapped", env), ThesisEnv):
        raise ValueError("the heuristic plans in -v1's physics: the thesis preset has none")
    if name == "heuristic":
        return RallyHeuristic(env, seed=seed) if rally else HeuristicPolicy(env, seed=seed)
    if name == "random":
        if rally:
            policies = {
                a: RandomPolicy(env.action_space(a), seed + i)
                for i, a in enumerate(env.possible_agents)
            }
            return lambda obs: {a: policies[a](o) for a, o in obs.items()}
        return RandomPolicy(env.action_space, seed)
    raise ValueError(f"unknown policy {name!r}; known: {list(POLICIES)}")


def task_name(name: str) -> str:
    """An argparse type: a task's name, lower-cased and checked."""
    name = name.lower()
    if name not in TASK_NAMES:
        raise argparse.ArgumentTypeError(
            f"unknown task {name!r}; choose from {', '.join(TASK_NAMES)}"
        )
    return name


def built_reference(
    task: str, reward: str | None, dynamics: str | None, policy: str,
    max_cycles: int | None = None, preset: str | None = None,
) -> tuple[Any, Callable[[int], Any]]:  # fmt: skip
    """(env, policy_for) of a reference policy: the policy of an episode seeded by its seed."""
    env = make_env(task, reward, dynamics, None, max_cycles=max_cycles, preset=preset)
    return env, functools.partial(make_policy, policy, env)


def cmd_evaluate(args: argparse.Namespace, factory: Any = None) -> int:
    """Evaluate a reference policy, or (from the lab) the policy ``factory`` builds."""
    if args.max_cycles is not None and (args.task != "rally" or args.max_cycles < 1):
        print("tennis2d: error: --max-cycles is the rally's time limit, >= 1", file=sys.stderr)
        return 2
    if factory is None:
        factory = functools.partial(
            built_reference, args.task, args.reward, args.dynamics, args.policy, args.max_cycles,
            args.preset,
        )  # fmt: skip
    m = evaluate_parallel(
        factory, args.episodes, seed=args.seed, workers=args.workers,
        progress=not args.json and sys.stderr.isatty(),
    )  # fmt: skip
    m = {"task": args.task, "policy": args.policy, "dynamics": args.dynamics, "seed": args.seed,
         **m}  # fmt: skip
    if not args.json:
        m.pop("hits", None)
    else:  # a file a reader may quote: a policy plays differently in the last bits on another CPU
        m["cpu_model"] = cpu_model()
    print(json.dumps(m, indent=2) if args.json else metrics_table([(args.task, args.policy, m)]))
    return 0


def cmd_record(args: argparse.Namespace, env_policy: Any = None) -> int:
    """Episodes to a GIF or MP4: a reference policy's, or the ``(env, policy)`` given."""
    from tennis2d.video import record_episode

    if env_policy is None:
        env = make_env(args.task, args.reward, args.dynamics, "rgb_array", preset=args.preset)
        env_policy = env, make_policy(args.policy, env, args.seed)
    env, policy = env_policy
    out = record_episode(
        env, policy, args.out, seed=args.seed, episodes=args.episodes, scale=args.scale
    )
    print(json.dumps(out, indent=2))
    return 0


def quit_requested(_step: Any = None) -> bool:
    """Whether the viewer closed the window or pressed Esc (drains PyGame's event queue)."""
    import pygame

    return any(
        event.type == pygame.QUIT or (event.type == pygame.KEYDOWN and event.key == pygame.K_ESCAPE)
        for event in pygame.event.get()
    )


def cmd_play(args: argparse.Namespace) -> int:
    if args.task == "rally":
        print("play supports the single-agent tasks (serve, counter, smash)", file=sys.stderr)
        return 2
    env = make_env(args.task, args.reward, args.dynamics, "human", preset=args.preset)
    view, act = parallel_view(env), parallel_policy(KeyboardPolicy(), env)
    print("←/→ move the racket, ↑/↓ turn it (↑ clockwise); Esc or close the window to quit.")
    episode = 0
    try:
        while True:
            played = play(view, act, args.seed + episode, on_step=quit_requested)
            if played.stopped:
                return 0
            reward = played.returns[SINGLE]
            print(
                f"episode {episode}: {played.info['outcome'] or 'time limit'}, reward {reward:.3f}"
            )
            episode += 1
    finally:
        env.close()


def _demo_evaluations(args: argparse.Namespace) -> list[tuple[str, str, dict[str, Any]]]:
    rows = []
    for task in TASK_NAMES:
        episodes = args.rally_episodes if task == "rally" else args.episodes
        for name in POLICIES:
            # Rallies are capped at 60 s (900 control steps) to keep the demo short.
            env = make_env(task, max_cycles=900 if task == "rally" else None)
            m = evaluate(
                make_policy(name, env, args.seed), env, episodes, seed=args.seed, progress=True
            )
            m.pop("hits", None)
            rows.append((task, name, m))
            print(metrics_table([(task, name, m)]), "\n", flush=True)
    return rows


def cmd_demo(args: argparse.Namespace) -> int:
    """Evaluate the heuristic and the random policy on every task; a GIF of each task."""
    from tennis2d.video import record_episode

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = _demo_evaluations(args)
    for task in TASK_NAMES:
        # one rally, at most 30 s of it, keeps the GIF small
        env = make_env(task, render_mode="rgb_array", max_cycles=450 if task == "rally" else None)
        record_episode(
            env,
            make_policy("heuristic", env, args.seed),
            out / f"{task}.gif",
            seed=args.seed,
            episodes=1 if task == "rally" else args.gif_episodes,
            scale=2,
        )
    results = [{"task": t, "policy": p, "seed": args.seed, **m} for t, p, m in rows]
    write_text_atomic(out / "metrics.json", json.dumps(results, indent=2) + "\n")
    write_text_atomic(
        out / "metrics.md",
        "# Heuristic and random policies on every task\n\n"
        "Rallies capped at 900 control steps (60 s); "
        "`tennis2d evaluate rally` runs them in full.\n\n"
        f"Command: `tennis2d demo --out {args.out} --episodes {args.episodes} "
        f"--rally-episodes {args.rally_episodes} --seed {args.seed}`\n\n"
        + metrics_table(rows)
        + "\n",
    )
    print(f"wrote {out / 'metrics.md'}, {out / 'metrics.json'} and a GIF per task")
    return 0


def task_options(sp: argparse.ArgumentParser) -> None:
    """The options every command about one task takes: the task, reward, dynamics and seed."""
    sp.add_argument("task", type=task_name, help=f"one of {', '.join(TASK_NAMES)}")
    sp.add_argument("--reward", help="linear|polynomial|rbf (single), counter_hit|drop (rally)")
    sp.add_argument("--dynamics", help="nominal|training|interpolation|extrapolation|gusts[:SET]")
    sp.add_argument("--seed", type=int, default=0)
    sp.add_argument("--preset", choices=PRESETS, default=None,
                    help="v1 (ours, the default) or thesis (the author's system)")  # fmt: skip


def _add_evaluate(commands: Commands) -> None:
    e = commands.add("evaluate", help="evaluate a policy and print HR/NPR/SR/AR (or hits)")
    task_options(e)
    e.add_argument("--policy", choices=POLICIES, default="heuristic")
    e.add_argument("--episodes", type=int, default=100)
    e.add_argument("--json", action="store_true", help="print JSON instead of a table")
    e.add_argument(
        "--max-cycles", type=int,
        help="rally: its time limit in control steps (default: the run's, 3000 = 200 s); "
        "longer lets a rally that goes on count its returns past 200 s",
    )  # fmt: skip
    e.add_argument(
        "--workers", type=int, default=1,
        help="processes to play the episodes in (the result does not depend on it: a "
        "reference policy is seeded anew for each episode, by the episode's seed)",
    )  # fmt: skip
    e.set_defaults(func=cmd_evaluate)


def _add_record_play_demo(commands: Commands) -> None:
    r = commands.add("record", help="write episodes of a policy to a GIF or MP4")
    task_options(r)
    r.add_argument("--policy", choices=POLICIES, default="heuristic")
    r.add_argument("--out", required=True, help="FILE.gif or FILE.mp4")
    r.add_argument("--episodes", type=int, default=1)
    r.add_argument("--scale", type=int, default=1, help="2 halves the picture")
    r.set_defaults(func=cmd_record)

    pl = commands.add("play", help="play a task with the keyboard")
    task_options(pl)
    pl.set_defaults(func=cmd_play)

    d = commands.add("demo", help="the heuristic and random policy on every task, with GIFs")
    d.add_argument("--out", default="results/demo")
    d.add_argument("--episodes", type=int, default=100)
    d.add_argument("--rally-episodes", type=int, default=3)
    d.add_argument("--gif-episodes", type=int, default=2)
    d.add_argument("--seed", type=int, default=0)
    d.set_defaults(func=cmd_demo)


def _parser_and_commands() -> tuple[argparse.ArgumentParser, Commands]:
    p = argparse.ArgumentParser(
        prog="tennis2d", description="Tennis2D: tennis for RL research under changing dynamics"
    )
    p.add_argument("--version", action="version", version=f"tennis2d {__version__}")
    commands = Commands(p.add_subparsers(dest="command", required=True))
    _add_evaluate(commands)
    _add_record_play_demo(commands)
    for plugin in entry_points(group=PLUGIN_GROUP):
        plugin.load()(commands)
    return p, commands


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command: the benchmark's and the installed plugins'."""
    return _parser_and_commands()[0]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser, commands = _parser_and_commands()
    if argv and argv[0] in LAB_COMMANDS and argv[0] not in commands.parsers:
        print(f"tennis2d: error: {argv[0]!r} is a command of the lab, which is not installed "
              "(pip install tennis2d-lab; in the repository: pip install -e lab)",
              file=sys.stderr)  # fmt: skip
        return 2
    args = parser.parse_args(argv)
    for name in ("episodes", "rally_episodes", "gif_episodes", "scale", "trajectories", "workers",
                 "fit_steps", "ensemble"):  # fmt: skip
        value = getattr(args, name, 1)
        if value is not None and value < 1:  # (None: the option's default is the run's)
            print(f"tennis2d: error: --{name.replace('_', '-')} must be >= 1", file=sys.stderr)
            return 2
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as e:
        print(f"tennis2d: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
