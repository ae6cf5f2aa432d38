"""The ``tennis2d`` command line.

tennis2d evaluate counter --policy heuristic --episodes 1000 --seed 0 [--json]
tennis2d record serve --policy heuristic --out serve.gif
tennis2d play counter
tennis2d demo --out results/demo
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import sys
from pathlib import Path
from typing import Any

from tennis2d import __version__
from tennis2d.episodes import SINGLE, is_multi_agent, parallel_policy, parallel_view, play
from tennis2d.files import write_text_atomic
from tennis2d.metrics import SR_TOLERANCES, evaluate, evaluate_parallel
from tennis2d.policies import HeuristicPolicy, KeyboardPolicy, RallyHeuristic, RandomPolicy
from tennis2d.tasks import TASK_NAMES

POLICIES = ("heuristic", "random")


def make_env(
    task: str,
    reward: str | None,
    dynamics: str | None,
    render_mode: str | None,
    max_cycles: int | None = None,
) -> Any:
    """The environment a reference policy plays ``task`` in: the run stack of
    :mod:`tennis2d.experiments.stack` with one frame and no planning style (the task env and
    its time limit)."""
    from tennis2d.experiments.config import RunConfig
    from tennis2d.experiments.stack import make_env as make_stack

    cfg = RunConfig(task=task, reward=reward, dynamics=dynamics, frame_stack=1)
    if max_cycles is not None:  # the rally's length cap
        cfg = dataclasses.replace(cfg, max_cycles=max_cycles)
    return make_stack(cfg, render_mode=render_mode)


def make_policy(name: str, env: Any, seed: int) -> Any:
    """A policy by name for ``env``: single-agent ones take an observation, rally ones a dict."""
    rally = is_multi_agent(env)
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


def metrics_table(rows: list[tuple[str, str, dict[str, Any]]]) -> str:
    """Markdown tables of evaluations ``(task, policy, metrics)``: single-agent, then rally."""

    def outcomes(m: dict[str, Any]) -> str:
        return ", ".join(f"{k} {v}" for k, v in m["outcomes"].items())

    def landing(m: dict[str, Any]) -> str:
        e = m.get("landing_error") or {}
        if e.get("median") is None:
            return "–"
        return f"{e['median']:.1f} [{e['q25']:.1f}, {e['q75']:.1f}]"

    def within(m: dict[str, Any]) -> str:
        if "SR_10" not in m:
            return "–"
        return " / ".join(f"{m[f'SR_{tol}']:.1f}" for tol in SR_TOLERANCES)

    def interval(m: dict[str, Any], metric: str, digits: int) -> str:
        ci = m.get(f"{metric}_interval")
        return "" if ci is None else f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"

    single = [r for r in rows if "average_hits" not in r[2]]
    rally = [r for r in rows if "average_hits" in r[2]]
    parts = []
    if single:
        lines = [
            "| task | policy | episodes | HR (%) | NPR (%) | SR (%) [95 % interval] | AR | "
            "landing error (px): median [q25, q75] | within 10 / 20 / 40 / 80 px (%) | outcomes |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        lines += [
            f"| {t} | {p} | {m['episodes']} | {m['HR']:.1f} | {m['NPR']:.1f} | "
            f"{m['SR']:.1f}{interval(m, 'SR', 1)} | "
            f"{m['AR']:.3f} | {landing(m)} | {within(m)} | {outcomes(m)} |"
            for t, p, m in single
        ]
        parts.append("\n".join(lines))
    if rally:
        lines = [
            "| task | policy | rallies | Average Hits [95 % interval] | Max Hits | Min Hits | "
            "outcomes |",
            "|---|---|---|---|---|---|---|",
        ]
        lines += [
            f"| {t} | {p} | {m['episodes']} | "
            f"{m['average_hits']:.2f}{interval(m, 'average_hits', 2)} | {m['max_hits']} | "
            f"{m['min_hits']} | {outcomes(m)} |"
            for t, p, m in rally
        ]
        parts.append("\n".join(lines))
    return "\n\n".join(parts)


def _task(name: str) -> str:
    name = name.lower()
    if name not in TASK_NAMES:
        raise argparse.ArgumentTypeError(
            f"unknown task {name!r}; choose from {', '.join(TASK_NAMES)}"
        )
    return name


def _checkpoint_name(checkpoint: str) -> str:
    from tennis2d.experiments import loading

    return f"{loading.read_run_config(checkpoint).algo} ({Path(checkpoint).name})"


def _checkpoint_env_policy(
    args: argparse.Namespace, render_mode: str | None
) -> tuple[Any, Any, str]:
    """The environment a trained agent was trained in (its dynamics replaceable) and its policy."""
    from tennis2d.experiments import loading, stack

    cfg = loading.read_run_config(args.checkpoint)
    if cfg.task != args.task:
        raise ValueError(f"{args.checkpoint} holds a {cfg.task} agent, not a {args.task} one")
    if args.reward is not None and args.reward != cfg.reward:
        cfg = dataclasses.replace(cfg, reward=args.reward)
    max_cycles = getattr(args, "max_cycles", None)
    if max_cycles is not None:
        cfg = dataclasses.replace(cfg, max_cycles=max_cycles)
    dynamics = args.dynamics if args.dynamics is not None else "train"
    name = _checkpoint_name(args.checkpoint)
    # the last training checkpoint's policy, beside the kept one: what selection gained or lost
    which = "checkpoint" if getattr(args, "model", "best") == "last" else "best"
    name = name if which == "best" else f"{name}, last"
    policy, predictor = loading.load_run(args.checkpoint, which=which, cfg=cfg)
    env = stack.make_env(cfg, dynamics, render_mode, predictor=predictor)
    return env, policy, name


def _built_reference(
    task: str, reward: str | None, dynamics: str | None, policy: str,
    max_cycles: int | None = None,
) -> tuple[Any, Any]:  # fmt: skip
    """(env, policy_for) of a reference policy: the policy of an episode seeded by its seed."""
    env = make_env(task, reward, dynamics, None, max_cycles=max_cycles)
    return env, functools.partial(make_policy, policy, env)


def _built_checkpoint(args: argparse.Namespace) -> tuple[Any, Any]:
    """(env, policy_for) of a trained agent, which plays every episode alike."""
    env, policy, _ = _checkpoint_env_policy(args, None)
    return env, lambda _seed: policy


def cmd_evaluate(args: argparse.Namespace) -> int:
    if args.max_cycles is not None and (args.task != "rally" or args.max_cycles < 1):
        print("tennis2d: error: --max-cycles is the rally's time limit, >= 1", file=sys.stderr)
        return 2
    if args.model != "best" and not args.checkpoint:
        print("tennis2d: error: --model picks a --checkpoint directory's model", file=sys.stderr)
        return 2
    if args.checkpoint:
        factory = functools.partial(_built_checkpoint, args)
        args.policy = _checkpoint_name(args.checkpoint)
        args.policy += "" if args.model == "best" else ", last"
    else:
        factory = functools.partial(
            _built_reference, args.task, args.reward, args.dynamics, args.policy,
            args.max_cycles,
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
        from tennis2d.experiments.runner import cpu_model

        m["cpu_model"] = cpu_model()
    print(json.dumps(m, indent=2) if args.json else metrics_table([(args.task, args.policy, m)]))
    return 0


def cmd_record(args: argparse.Namespace) -> int:
    from tennis2d.video import record_episode

    if args.checkpoint:
        env, policy, _ = _checkpoint_env_policy(args, "rgb_array")
    else:
        env = make_env(args.task, args.reward, args.dynamics, "rgb_array")
        policy = make_policy(args.policy, env, args.seed)
    out = record_episode(
        env, policy, args.out, seed=args.seed, episodes=args.episodes, scale=args.scale
    )
    print(json.dumps(out, indent=2))
    return 0


def _quit_requested(_step: Any = None) -> bool:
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
    env = make_env(args.task, args.reward, args.dynamics, "human")
    view, act = parallel_view(env), parallel_policy(KeyboardPolicy(), env)
    print("←/→ move the racket, ↑/↓ turn it (↑ clockwise); Esc or close the window to quit.")
    episode = 0
    try:
        while True:
            played = play(view, act, args.seed + episode, on_step=_quit_requested)
            if played.stopped:
                return 0
            reward = played.returns[SINGLE]
            print(
                f"episode {episode}: {played.info['outcome'] or 'time limit'}, reward {reward:.3f}"
            )
            episode += 1
    finally:
        env.close()


def cmd_watch(args: argparse.Namespace) -> int:
    """A shipped pretrained agent playing: a window, or a GIF/MP4 with ``--out``."""
    from tennis2d.experiments import loading, rl, stack
    from tennis2d.video import record_episode

    run_dir = rl.PRETRAINED / "agents" / args.task
    if not (run_dir / "best.pt").exists():
        shipped = sorted(p.name for p in (rl.PRETRAINED / "agents").glob("*") if p.is_dir())
        raise ValueError(f"no pretrained {args.task} agent; shipped: {shipped}")
    cfg = loading.read_run_config(run_dir)
    dynamics = args.dynamics if args.dynamics is not None else "train"
    policy, predictor = loading.load_run(run_dir, cfg=cfg)
    note = (
        (run_dir / "ABOUT.md").read_text().splitlines()[0]
        if (run_dir / "ABOUT.md").exists()
        else ""
    )
    print(f"{args.task}: {note or cfg.algo}")
    if args.out:
        env = stack.make_env(cfg, dynamics, "rgb_array", predictor=predictor)
        out = record_episode(env, policy, args.out, seed=args.seed, episodes=args.episodes)
        print(json.dumps(out, indent=2))
        return 0

    env = stack.make_env(cfg, dynamics, "human", predictor=predictor)

    view, act = parallel_view(env), parallel_policy(policy, env)
    try:
        for episode in range(args.episodes):
            played = play(
                view, act, args.seed + episode, on_step=_quit_requested, reset_policy=policy
            )
            if played.stopped:
                return 0
            info = played.info
            print(
                f"episode {episode}: {info.get('outcome') or 'time limit'}, hits {info.get('hits')}"
            )
    finally:
        env.close()
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """Evaluate the heuristic and the random policy on every task; a GIF of each task."""
    from tennis2d.video import record_episode

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results, rows = [], []
    for task in TASK_NAMES:
        episodes = args.rally_episodes if task == "rally" else args.episodes
        for name in POLICIES:
            # Rallies are capped at 60 s (900 control steps) to keep the demo short.
            env = make_env(task, None, None, None, max_cycles=900 if task == "rally" else None)
            m = evaluate(
                make_policy(name, env, args.seed), env, episodes, seed=args.seed, progress=True
            )
            m.pop("hits", None)
            results.append({"task": task, "policy": name, "seed": args.seed, **m})
            rows.append((task, name, m))
            print(metrics_table([(task, name, m)]), "\n", flush=True)
        if task == "rally":  # one rally, at most 30 s of it, keeps the GIF small
            env = make_env(task, None, None, "rgb_array", max_cycles=450)
            gif_episodes = 1
        else:
            env = make_env(task, None, None, "rgb_array")
            gif_episodes = args.gif_episodes
        record_episode(
            env,
            make_policy("heuristic", env, args.seed),
            out / f"{task}.gif",
            seed=args.seed,
            episodes=gif_episodes,
            scale=2,
        )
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


def cmd_dynamics_dataset(args: argparse.Namespace) -> int:
    from tennis2d.experiments.dynamics import make_data

    make_data(Path(args.out), args.trajectories, args.seed, args.workers, progress=True)
    print(f"wrote train.npz and eval-{{training,interpolation,extrapolation}}.npz to {args.out}")
    return 0


def cmd_dynamics_train(args: argparse.Namespace) -> int:
    from tennis2d.dynamics import datasets
    from tennis2d.dynamics.model_training import ModelTrainingConfig, evaluate_model, train_model

    config = ModelTrainingConfig(variant=args.model, seed=args.seed, epochs=args.epochs)
    data = Path(args.data)
    model, _ = train_model(config, datasets.load(data / "train.npz"), args.out, progress=True)
    report = {}
    for name in ("training", "interpolation", "extrapolation"):
        path = data / f"eval-{name}.npz"
        if path.exists():
            m = evaluate_model(model, datasets.load(path))
            report[name] = {k: m[k] for k in ("position_rmse", "velocity_rmse")}
    print(json.dumps({"model": str(Path(args.out) / "model.pt"), "rmse": report}, indent=2))
    return 0


def train_config(args: argparse.Namespace) -> dict[str, Any]:
    """The run config (JSON form) that ``train``'s parsed flags give."""
    config: dict[str, Any] = {"task": args.task}
    agent: dict[str, Any] = {}
    for dest, (where, key) in args.config_flags.items():
        value = getattr(args, dest)
        if value is None or value is False:
            continue  # not given: the config's default
        (agent if where == "agent" else config)[key] = value
    if args.agent_json:
        agent = {**args.agent_json, **agent}
    if agent:
        config["agent"] = agent
    if args.augment:
        augment = args.augment if isinstance(args.augment, dict) else {"predictor": args.augment}
        config["augment"] = {**augment, **({"finetune": True} if args.finetune else {})}
    elif args.finetune:
        raise ValueError("--finetune needs --augment dm|l2cdm|FILE")
    return config


def cmd_train(args: argparse.Namespace) -> int:
    from tennis2d.experiments import rl
    from tennis2d.experiments.runner import Run

    config = train_config(args)
    cfg = rl.resolve(config).to_dict()  # a bad key or value fails now, before anything is built
    out = Path(args.out)
    result = rl.execute(Run(out.name, cfg), out, progress=True, device=args.device)
    # the runner's to add to its compute record; here ``train`` has every process's seconds
    result.pop("earlier_compute", None)
    result = {"config": cfg, **result}
    for e in result["evaluations"].values():
        e.pop("flights", None)
    write_text_atomic(out / "result.json", json.dumps(result, indent=2, sort_keys=True) + "\n")
    m = result["evaluations"]["in"]
    print(metrics_table([(args.task, f"{cfg['algo']} ({out.name})", {"task": args.task, **m})]))
    print(f"best model: {out / 'best.pt'}; logs: {out}/episodes.csv, evals.csv, tb/")
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from tennis2d.experiments import rl

    settings = {"episodes": args.calibration_episodes, "fit_steps": args.fit_steps,
                "ensemble": args.ensemble, "model": args.model}  # fmt: skip
    progress = sys.stderr.isatty()
    r = rl.post_hoc_evaluation(
        Path(args.run), Path(args.out), "goal_calibration", settings, args.episodes, progress
    )
    rows = [(Path(args.run).name, name, r[name]) for name in ("plain", "calibrated") if name in r]
    print(metrics_table(rows))
    figures = r["calibration"]
    if figures.get("fitted"):
        print(
            f"calibrated on {figures['landed']:.0f} landed of {figures['episodes']:.0f} "
            f"episodes: held-out error of the shown target (median) "
            f"{figures['held_out_median_error_px']:.1f} px (the policy's own: "
            f"{figures['policy_median_error_px']:.1f} px); written to {args.out}"
        )
    else:
        print(f"too few landed episodes ({figures['landed']:.0f}) to calibrate: none fitted")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from tennis2d.experiments import tables
    from tennis2d.experiments.dynamics import reproduce_table_6_1
    from tennis2d.experiments.specs import SPECS

    if args.table != "all" and args.table not in SPECS:
        raise ValueError(f"unknown table {args.table!r}; known: {sorted(SPECS)} or all")
    command = f"tennis2d reproduce {args.table} --profile {args.profile} --out {args.out}"
    if args.report_only:
        command += " --report-only"
    if args.only:
        if args.table == "all" or SPECS[args.table].kind != "rl":
            raise ValueError("--only selects runs of one RL table")
        command += f" --only '{args.only}'"
    if args.table == "all":
        paths = tables.reproduce_all(
            args.out, args.profile, workers=args.workers, progress=True, command=command,
            report_only=args.report_only, backend=args.backend, address=args.address,
        )  # fmt: skip
        index = Path(args.out) / "README.md"
        lines = [
            f"# The thesis's tables, profile `{args.profile}`",
            "",
            f"Written by `{command}`.",
            "",
        ]
        for p in paths:
            title = p.read_text().splitlines()[0].lstrip("# ")
            lines.append(f"- [{title}]({p.parent.name}/report.md)")
        from tennis2d.experiments.verdicts import write_verdicts

        verdicts = write_verdicts(args.out, command=command)
        lines.append(f"- [The thesis's claims: verdicts]({verdicts.name})")
        write_text_atomic(index, "\n".join(lines) + "\n")
        print(f"wrote {verdicts} and {index}")
        return 0
    if SPECS[args.table].kind == "rl":
        path = tables.reproduce(
            args.table, args.out, args.profile, args.workers, True, command, args.report_only,
            args.backend, args.address, args.only,
        )  # fmt: skip
    else:
        path = reproduce_table_6_1(
            args.out, args.profile, args.workers, args.seed, True, command, args.report_only
        )
    print(f"wrote {path}")
    return 0


def cmd_verdicts(args: argparse.Namespace) -> int:
    from tennis2d.experiments.verdicts import write_verdicts

    command = f"tennis2d verdicts --root {args.root}" + (f" --out {args.out}" if args.out else "")
    print(f"wrote {write_verdicts(args.root, args.out, command)}")
    return 0


def _task_options(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("task", type=_task, help=f"one of {', '.join(TASK_NAMES)}")
    sp.add_argument("--reward", help="linear|polynomial|rbf (single), counter_hit|drop (rally)")
    sp.add_argument("--dynamics", help="nominal|training|interpolation|extrapolation|gusts[:SET]")
    sp.add_argument("--seed", type=int, default=0)


def _add_evaluate(sub: Any) -> None:
    e = sub.add_parser("evaluate", help="evaluate a policy and print HR/NPR/SR/AR (or hits)")
    _task_options(e)
    e.add_argument("--policy", choices=POLICIES, default="heuristic")
    e.add_argument("--episodes", type=int, default=100)
    e.add_argument("--json", action="store_true", help="print JSON instead of a table")
    e.add_argument("--checkpoint", help="a `tennis2d train --out` directory: its best model")
    e.add_argument(
        "--model", choices=["best", "last"], default="best",
        help="with --checkpoint: the kept model (best.pt) or the last checkpoint's policy",
    )  # fmt: skip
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


def _json_flag(text: str) -> Any:
    """A JSON value; a bare word that is not JSON (``extrapolation``) is that string."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        if text.strip()[:1] in ("{", "[", '"') or not text.strip():
            raise argparse.ArgumentTypeError(f"not JSON ({e}): {text!r}") from None
        return text


def _json_object(text: str) -> dict[str, Any]:
    value = _json_flag(text)
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object, got {text!r}")
    return value


def _augment_flag(text: str) -> str | dict[str, Any]:
    return _json_object(text) if text.lstrip().startswith("{") else text


# Scalar annotations a flag parses; any other field takes JSON (a list, an object, null).
_FLAG_TYPES = {"int": int, "float": float, "str": str}


def _shown(default: Any) -> str:
    return json.dumps(list(default) if isinstance(default, tuple) else default)


def _add_config_flag(
    t: argparse.ArgumentParser, flag: str, dest: str, type_: str, default_text: str, doc: str
) -> None:
    """One flag of ``train`` from a config field: its type, default (as shown) and comment."""
    base = type_.replace(" | None", "").strip()
    shown = doc.replace("%", "%%")
    if base == "bool":
        t.add_argument(flag, dest=dest, action="store_true", help=shown or None)
        return
    kind = _FLAG_TYPES.get(base, _json_flag)
    t.add_argument(flag, dest=dest, type=kind, default=None,
                   metavar=base.upper() if kind is not _json_flag else "JSON",
                   help=f"{shown} (default {default_text})".strip())  # fmt: skip


def _add_train(sub: Any) -> None:
    """``train``'s flags are the run config's fields and every algorithm's config fields
    (``--agent.FIELD``), each with its type, default and comment (RunConfig.documented_keys,
    validation.field_docs): a new field needs no hand-written flag. By hand: the task, the run
    directory, the device, and DynARL's ``--augment`` / ``--finetune`` shorthands."""
    from tennis2d.agents import ALGOS
    from tennis2d.experiments.config import RunConfig
    from tennis2d.validation import field_docs

    t = sub.add_parser("train", help="train an agent (resumes an interrupted run in --out)")
    t.add_argument("task", type=_task, help=f"one of {', '.join(TASK_NAMES)}")
    flags: dict[str, tuple[str, str]] = {}
    run = t.add_argument_group("run config (RunConfig; a run.json's keys)")
    for key, (type_, default, doc) in RunConfig.documented_keys().items():
        if key in ("task", "agent", "augment", "env_version"):
            continue  # the positional task; the agent below; --augment by hand; fixed
        dest = f"run.{key}"
        _add_config_flag(run, f"--{key.replace('_', '-')}", dest, type_, _shown(default), doc)
        flags[dest] = ("run", key)
    agent = t.add_argument_group("agent config (--agent.FIELD; the algorithm's config class)")
    seen: dict[str, tuple[str, str, dict[str, Any]]] = {}  # field: type, doc, algo: default
    for name, cls in ALGOS.items():
        docs = field_docs(cls.config_class)
        for f in dataclasses.fields(cls.config_class):
            seen.setdefault(f.name, (str(f.type), docs.get(f.name, ""), {}))[2][name] = f.default
    for field_name, (type_, doc, defaults) in sorted(seen.items()):
        dest = f"agent.{field_name}"
        only = "" if len(defaults) == len(ALGOS) else f"[{', '.join(defaults)}] "
        shown = {a: _shown(v) for a, v in defaults.items()}
        default_text = next(iter(shown.values()))
        if len(set(shown.values())) > 1:  # e.g. the noise: OU for DDPG, Gaussian for TD3
            default_text = ", ".join(f"{a}: {v}" for a, v in shown.items())
        _add_config_flag(agent, f"--agent.{field_name.replace('_', '-')}", dest, type_,
                         default_text, only + doc)  # fmt: skip
        flags[dest] = ("agent", field_name)
    agent.add_argument("--agent", dest="agent_json", type=_json_object,
                       help="agent config overrides as one JSON object, e.g. "
                            "'{\"hidden\": [256, 128]}' (the --agent.FIELD flags win)")  # fmt: skip
    t.add_argument("--augment", type=_augment_flag,
                   help="DynARL: true | dm | l2cdm | a dynamics model file, or the whole "
                        "augmentation as JSON")  # fmt: skip
    t.add_argument("--finetune", action="store_true", help="fine-tune the --augment model online")
    t.add_argument("--device", default="auto", help="auto (GPU if present) | cpu | cuda")
    t.add_argument("--out", required=True, help="run directory (checkpoints, logs, best.pt)")
    t.set_defaults(func=cmd_train, config_flags=flags)


def _add_record_play_watch(sub: Any) -> None:
    r = sub.add_parser("record", help="write episodes of a policy to a GIF or MP4")
    _task_options(r)
    r.add_argument("--policy", choices=POLICIES, default="heuristic")
    r.add_argument("--out", required=True, help="FILE.gif or FILE.mp4")
    r.add_argument("--episodes", type=int, default=1)
    r.add_argument("--scale", type=int, default=1, help="2 halves the picture")
    r.add_argument("--checkpoint", help="a `tennis2d train --out` directory: its best model")
    r.set_defaults(func=cmd_record)

    pl = sub.add_parser("play", help="play a task with the keyboard")
    _task_options(pl)
    pl.set_defaults(func=cmd_play)

    w = sub.add_parser("watch", help="a shipped pretrained agent playing (window, or --out GIF)")
    w.add_argument("task", type=_task, help=f"one of {', '.join(TASK_NAMES)}")
    w.add_argument("--out", help="write FILE.gif or FILE.mp4 instead of opening a window")
    w.add_argument("--episodes", type=int, default=3)
    w.add_argument("--seed", type=int, default=0)
    w.add_argument("--dynamics", help="play under other dynamics, e.g. extrapolation")
    w.set_defaults(func=cmd_watch)


def _add_demo_and_dynamics(sub: Any) -> None:
    d = sub.add_parser("demo", help="the heuristic and random policy on every task, with GIFs")
    d.add_argument("--out", default="results/demo")
    d.add_argument("--episodes", type=int, default=100)
    d.add_argument("--rally-episodes", type=int, default=3)
    d.add_argument("--gif-episodes", type=int, default=2)
    d.add_argument("--seed", type=int, default=0)
    d.set_defaults(func=cmd_demo)

    dyn = sub.add_parser("dynamics", help="datasets and models of the flying ball (chapter 6)")
    dsub = dyn.add_subparsers(dest="dynamics_command", required=True)
    dd = dsub.add_parser("dataset", help="simulate the training and evaluation flights")
    dd.add_argument("--out", required=True, help="directory for the .npz files")
    dd.add_argument("--trajectories", type=int, default=100, help="flights per parameter")
    dd.add_argument("--seed", type=int, default=0)
    dd.add_argument("--workers", type=int, default=2)
    dd.set_defaults(func=cmd_dynamics_dataset)
    dt = dsub.add_parser("train", help="train one dynamics model")
    dt.add_argument("--model", choices=["dm", "bilinear-cdm", "l2cdm"], default="l2cdm")
    dt.add_argument("--seed", type=int, default=0)
    dt.add_argument("--epochs", type=int, default=200)
    dt.add_argument("--data", required=True, help="a directory made by `tennis2d dynamics dataset`")
    dt.add_argument("--out", required=True, help="checkpoints and model.pt go here (resumes)")
    dt.set_defaults(func=cmd_dynamics_train)


def _add_reproduce(sub: Any) -> None:
    rp = sub.add_parser("reproduce", help="reproduce a thesis table into a report")
    rp.add_argument(
        "table",
        help="table-4.1 | table-4.2 | table-5.1 | table-6.1 | "
        "table-7.1 | table-7.2 | table-7.3 | calibration | agents | all (the thesis's tables)",
    )
    rp.add_argument("--profile", choices=["quick", "full"], default="quick")
    rp.add_argument("--out", required=True)
    rp.add_argument("--workers", type=int, default=2)
    rp.add_argument("--seed", type=int, default=0, help="seed of the datasets")
    rp.add_argument("--report-only", action="store_true", help="report on finished runs; run none")
    rp.add_argument(
        "--only",
        help="run only the runs whose id matches one of these comma-separated globs (RL tables)",
    )
    rp.add_argument("--backend", choices=["local", "ray"], default="local")
    rp.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    rp.set_defaults(func=cmd_reproduce)
    v = sub.add_parser("verdicts", help="the page of the thesis's claims, read from the reports")
    v.add_argument("--root", default="results", help="the folder holding table-4.1/ ... (results)")
    v.add_argument("--out", help="the page (default ROOT/verdicts.md)")
    v.set_defaults(func=cmd_verdicts)


def _add_calibrate(sub: Any) -> None:
    c = sub.add_parser(
        "calibrate",
        help="fit the target to show a finished single-task run's policy so that it lands on "
        "the one wanted, and evaluate it with and without (beyond the thesis; "
        "tennis2d.agents.goal_calibration)",
    )
    c.add_argument("run", help="a finished `tennis2d train --out` or table run directory")
    c.add_argument("--out", required=True, help="calibration.pt and result.json go here")
    c.add_argument("--calibration-episodes", type=int, default=1000,
                   help="episodes of the trained policy to fit the calibration on")  # fmt: skip
    c.add_argument("--fit-steps", type=int, default=3000,
                   help="Adam steps (batches of 256) of the calibrator")  # fmt: skip
    c.add_argument("--ensemble", type=int, default=1,
                   help="calibrators fitted alike; the shown target is their mean")  # fmt: skip
    c.add_argument("--model", choices=("mlp", "gp"), default="gp",
                   help="the calibrator: a Gaussian process (default; above one MLP on all 15 "
                   "trained policies of results/goal-calibration) or an MLP (--fit-steps and "
                   "--ensemble are the MLP's)")  # fmt: skip
    c.add_argument("--episodes", type=int, default=None,
                   help="evaluation episodes (default: the run's final evaluation's)")  # fmt: skip
    c.set_defaults(func=cmd_calibrate)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="tennis2d", description="Tennis2D: tennis for RL research under changing dynamics"
    )
    p.add_argument("--version", action="version", version=f"tennis2d {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for add in (_add_evaluate, _add_train, _add_record_play_watch, _add_demo_and_dynamics,
                _add_reproduce, _add_calibrate):  # fmt: skip
        add(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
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
