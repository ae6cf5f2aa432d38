"""The lab's commands, added to ``tennis2d`` through the ``tennis2d.commands`` entry point.

tennis2d train counter --algo sac --episodes 1000 --out runs/counter   # resumes if killed
tennis2d reproduce table-4.1 --profile full --out results/table-4.1 --workers 2
tennis2d verdicts --root results
tennis2d calibrate runs/counter --out runs/counter-gp
tennis2d watch counter [--out counter.gif]
tennis2d dynamics dataset|train ...
tennis2d evaluate|record TASK --checkpoint RUN_DIR     # a trained agent, not a reference policy
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import sys
from pathlib import Path
from typing import Any

from tennis2d.cli import Commands, cmd_evaluate, cmd_record, quit_requested, task_name
from tennis2d.episodes import parallel_policy, parallel_view, play
from tennis2d.files import write_text_atomic
from tennis2d.markdown import metrics_table
from tennis2d.tasks import TASK_NAMES

__all__ = ["register"]


def _checkpoint_name(checkpoint: str) -> str:
    from tennis2d_lab.experiments import loading

    return f"{loading.read_run_config(checkpoint).algo} ({Path(checkpoint).name})"


def _checkpoint_env_policy(
    args: argparse.Namespace, render_mode: str | None
) -> tuple[Any, Any, str]:
    """The environment a trained agent was trained in (its dynamics replaceable) and its policy."""
    from tennis2d_lab.experiments import loading, stack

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


def _built_checkpoint(args: argparse.Namespace) -> tuple[Any, Any]:
    """(env, policy_for) of a trained agent, which plays every episode alike."""
    env, policy, _ = _checkpoint_env_policy(args, None)
    return env, lambda _seed: policy


def cmd_evaluate_checkpoint(args: argparse.Namespace) -> int:
    """``evaluate`` with ``--checkpoint``: a trained agent; without it, the benchmark's own."""
    if args.model != "best" and not args.checkpoint:
        print("tennis2d: error: --model picks a --checkpoint directory's model", file=sys.stderr)
        return 2
    if not args.checkpoint:
        return cmd_evaluate(args)
    args.policy = _checkpoint_name(args.checkpoint) + ("" if args.model == "best" else ", last")
    return cmd_evaluate(args, factory=functools.partial(_built_checkpoint, args))


def cmd_record_checkpoint(args: argparse.Namespace) -> int:
    """``record`` with ``--checkpoint``: a trained agent's episodes."""
    if not args.checkpoint:
        return cmd_record(args)
    env, policy, _ = _checkpoint_env_policy(args, "rgb_array")
    return cmd_record(args, env_policy=(env, policy))


def cmd_watch(args: argparse.Namespace) -> int:
    """A shipped pretrained agent playing: a window, or a GIF/MP4 with ``--out``."""
    from tennis2d.video import record_episode
    from tennis2d_lab.experiments import loading, rl, stack

    run_dir = rl.PRETRAINED / "agents" / args.task
    if not (run_dir / "best.pt").exists():
        shipped = sorted(p.name for p in (rl.PRETRAINED / "agents").glob("*") if p.is_dir())
        raise ValueError(f"no pretrained {args.task} agent; shipped: {shipped}")
    cfg = loading.read_run_config(run_dir)
    if args.max_cycles is not None:
        if not cfg.rally or args.max_cycles < 1:
            raise ValueError("--max-cycles is the rally's time limit, >= 1")
        cfg = dataclasses.replace(cfg, max_cycles=args.max_cycles)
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
                view, act, args.seed + episode, on_step=quit_requested, reset_policy=policy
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


def cmd_dynamics_dataset(args: argparse.Namespace) -> int:
    from tennis2d_lab.experiments.dynamics import make_data

    make_data(Path(args.out), args.trajectories, args.seed, args.workers, progress=True)
    print(f"wrote train.npz and eval-{{training,interpolation,extrapolation}}.npz to {args.out}")
    return 0


def cmd_dynamics_train(args: argparse.Namespace) -> int:
    from tennis2d_lab.dynamics import datasets
    from tennis2d_lab.dynamics.model_training import (
        ModelTrainingConfig,
        evaluate_model,
        train_model,
    )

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
    from tennis2d_lab.experiments import rl
    from tennis2d_lab.experiments.runner import Run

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
    from tennis2d_lab.experiments import rl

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


def _reproduce_command(args: argparse.Namespace) -> str:
    """The command line a report says wrote it."""
    command = f"tennis2d reproduce {args.table} --profile {args.profile} --out {args.out}"
    if args.seed is not None:
        command += f" --seed {args.seed}"
    if args.report_only:
        command += " --report-only"
    if args.only:
        command += f" --only '{args.only}'"
    return command


def cmd_reproduce(args: argparse.Namespace) -> int:
    from tennis2d_lab.experiments import tables
    from tennis2d_lab.experiments.dynamics import reproduce_table_6_1
    from tennis2d_lab.experiments.specs import SPECS

    if args.table != "all" and args.table not in SPECS:
        raise ValueError(f"unknown table {args.table!r}; known: {sorted(SPECS)} or all")
    rl_table = args.table != "all" and SPECS[args.table].kind == "rl"
    if args.only and not rl_table:
        raise ValueError("--only selects runs of one RL table")
    if args.seed is not None and rl_table:
        raise ValueError(
            f"--seed is the seed of Table 6.1's datasets; {args.table}'s run seeds are its "
            "spec's (each profile lists them; --only picks runs)"
        )
    command = _reproduce_command(args)
    dataset_seed = 0 if args.seed is None else args.seed
    if args.table == "all":
        paths = tables.reproduce_all(
            args.out, args.profile, workers=args.workers, progress=True, command=command,
            report_only=args.report_only, backend=args.backend, address=args.address,
            dataset_seed=dataset_seed,
        )  # fmt: skip
        index, verdicts = tables.write_index(args.out, args.profile, command, paths)
        print(f"wrote {verdicts} and {index}")
        return 0
    if rl_table:
        path = tables.reproduce(
            args.table, args.out, args.profile, args.workers, True, command, args.report_only,
            args.backend, args.address, args.only,
        )  # fmt: skip
    else:
        path = reproduce_table_6_1(
            args.out, args.profile, args.workers, dataset_seed, True, command, args.report_only
        )
    print(f"wrote {path}")
    return 0


def cmd_verdicts(args: argparse.Namespace) -> int:
    from tennis2d_lab.experiments.verdicts import write_verdicts

    command = f"tennis2d verdicts --root {args.root}" + (f" --out {args.out}" if args.out else "")
    print(f"wrote {write_verdicts(args.root, args.out, command)}")
    return 0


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


def _add_train(commands: Commands) -> None:
    """``train``'s flags are the run config's fields and every algorithm's config fields
    (``--agent.FIELD``), each with its type, default and comment (RunConfig.documented_keys,
    validation.field_docs): a new field needs no hand-written flag. By hand: the task, the run
    directory, the device, and DynARL's ``--augment`` / ``--finetune`` shorthands."""
    from tennis2d.validation import field_docs
    from tennis2d_lab.agents import ALGOS
    from tennis2d_lab.experiments.config import RunConfig

    t = commands.add("train", help="train an agent (resumes an interrupted run in --out)")
    t.add_argument("task", type=task_name, help=f"one of {', '.join(TASK_NAMES)}")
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


def _add_checkpoint_options(commands: Commands) -> None:
    e = commands.parsers["evaluate"]
    e.add_argument("--checkpoint", help="a `tennis2d train --out` directory: its best model")
    e.add_argument(
        "--model", choices=["best", "last"], default="best",
        help="with --checkpoint: the kept model (best.pt) or the last checkpoint's policy",
    )  # fmt: skip
    e.set_defaults(func=cmd_evaluate_checkpoint)
    r = commands.parsers["record"]
    r.add_argument("--checkpoint", help="a `tennis2d train --out` directory: its best model")
    r.set_defaults(func=cmd_record_checkpoint)


def _add_watch_and_dynamics(commands: Commands) -> None:
    w = commands.add("watch", help="a shipped pretrained agent playing (window, or --out GIF)")
    w.add_argument("task", type=task_name, help=f"one of {', '.join(TASK_NAMES)}")
    w.add_argument("--out", help="write FILE.gif or FILE.mp4 instead of opening a window")
    w.add_argument("--episodes", type=int, default=3)
    w.add_argument("--seed", type=int, default=0)
    w.add_argument("--dynamics", help="play under other dynamics, e.g. extrapolation")
    w.add_argument(
        "--max-cycles", type=int, help="rally: its time limit in control steps (default 3000)"
    )
    w.set_defaults(func=cmd_watch)

    dyn = commands.add("dynamics", help="datasets and models of the flying ball (chapter 6)")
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


def _add_reproduce(commands: Commands) -> None:
    rp = commands.add("reproduce", help="reproduce a thesis table into a report")
    rp.add_argument(
        "table",
        help="table-4.1 | table-4.2 | table-5.1 | table-6.1 | "
        "table-7.1 | table-7.2 | table-7.3 | calibration | agents | all (the thesis's tables)",
    )
    rp.add_argument("--profile", choices=["quick", "full"], default="quick")
    rp.add_argument("--out", required=True)
    rp.add_argument("--workers", type=int, default=2)
    rp.add_argument(
        "--seed", type=int, default=None,
        help="the seed of Table 6.1's datasets (table-6.1 and all; default 0); refused for an "
        "RL table, whose run seeds are its spec's",
    )  # fmt: skip
    rp.add_argument("--report-only", action="store_true", help="report on finished runs; run none")
    rp.add_argument(
        "--only",
        help="run only the runs whose id matches one of these comma-separated globs (RL tables)",
    )
    rp.add_argument("--backend", choices=["local", "ray"], default="local")
    rp.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    rp.set_defaults(func=cmd_reproduce)
    v = commands.add("verdicts", help="the page of the thesis's claims, read from the reports")
    v.add_argument("--root", default="results", help="the folder holding table-4.1/ ... (results)")
    v.add_argument("--out", help="the page (default ROOT/verdicts.md)")
    v.set_defaults(func=cmd_verdicts)


def _add_calibrate(commands: Commands) -> None:
    c = commands.add(
        "calibrate",
        help="fit the target to show a finished single-task run's policy so that it lands on "
        "the one wanted, and evaluate it with and without (beyond the thesis; "
        "tennis2d_lab.agents.goal_calibration)",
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


def register(commands: Commands) -> None:
    """Add the lab's commands to ``tennis2d``'s (the ``tennis2d.commands`` entry point)."""
    _add_checkpoint_options(commands)
    for add in (_add_train, _add_watch_and_dynamics, _add_reproduce, _add_calibrate):
        add(commands)
