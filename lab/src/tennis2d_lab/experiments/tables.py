"""Reproducing an RL table: its spec and profile give the runs, the runner runs them, a report.

``reproduce("table-4.1", out_dir, "quick")`` runs what is missing and writes
``out_dir/report.md``; started again it skips finished runs, so a ``full`` sweep can be
continued across days and machines (``backend="ray"``).
"""

from __future__ import annotations

import fnmatch
import json
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.files import write_json_atomic, write_text_atomic
from tennis2d_lab.agents.agent_training import checkpointed_episode, logged_episode_lengths
from tennis2d_lab.experiments import rl
from tennis2d_lab.experiments.planning import plan_runs
from tennis2d_lab.experiments.reports import run_tags, write_rl_report
from tennis2d_lab.experiments.runner import Run, finished_result, load_result, run_all, run_dir
from tennis2d_lab.experiments.specs import RL_PROFILES, SPECS
from tennis2d_lab.experiments.table_spec import RLTable

__all__ = [
    "execute", "finished_result", "plan_runs", "reproduce", "reproduce_all", "rl_spec",
    "run_order", "select_runs", "start_from_twin", "twin_config", "unfinished_state",
]  # fmt: skip


def profile_of(spec: RLTable, profile_name: str) -> dict[str, Any]:
    profiles = spec.profiles or RL_PROFILES
    if profile_name not in profiles:
        raise ValueError(f"unknown profile {profile_name!r}; known: {sorted(profiles)}")
    p = profiles[profile_name]
    return dict(p[spec.protocol])


def rl_spec(name: str) -> RLTable:
    """The spec of RL table ``name``; an unknown name is a clear error listing the known ones."""
    if name not in SPECS or SPECS[name].kind != "rl":
        rl_tables = sorted(k for k, s in SPECS.items() if s.kind == "rl")
        raise ValueError(f"unknown RL table {name!r}; known: {rl_tables}")
    return SPECS[name]


def unfinished_state(out_dir: str | Path, run: Run) -> str:
    """How far an unfinished ``run`` got, for the report's list of runs not in it."""
    directory = run_dir(out_dir, run)
    at = checkpointed_episode(directory)
    if at is not None:
        return f"not finished yet (checkpoint at episode {at:,} of {run.config['episodes']:,})"
    if (directory / "episodes.csv").exists():
        return "not finished yet (logs but no checkpoint: it starts again at episode 0)"
    return "not finished yet"


def projected_steps(lengths: Sequence[int], episodes: int) -> int:
    """The agent steps of a run of ``episodes`` episodes, projected from its first episodes'
    ``lengths``: those logged, and the rest along the straight line fitted to the later half
    of them (never falling, and never under the last tenth's mean). A rally's episodes grow as
    its players learn to return, so an ETA by episodes read a swing run's end hours early.
    Made half-way through the 15 one-swing rally runs committed by 2026-12-24, this projection
    came to 0.73-1.22 of the steps they took, the count by episodes to 0.29-0.77."""
    logged = [int(n) for n in lengths[:episodes]]
    k = len(logged)
    if k == 0:
        raise ValueError("nothing to project from: no episode logged")
    left = np.arange(k, episodes, dtype=float)
    recent = float(np.mean(logged[k - max(1, k // 10) :]))
    if k < 4:
        return sum(logged) + round(recent * len(left))
    x = np.arange(k // 2, k, dtype=float)
    slope, intercept = np.polyfit(x, np.asarray(logged[k // 2 :], dtype=float), 1)
    # a falling trend is not followed (a flat line at its intercept would overshoot): the
    # last tenth's mean stands in for it
    line = float(np.sum(intercept + slope * left)) if slope > 0 else 0.0
    return sum(logged) + round(max(line, recent * len(left)))


def training_progress(run: Run, directory: Path) -> tuple[int, int | None]:
    """``(agent steps checkpointed, agent steps projected to the run's end)`` of an RL run, for
    the sweep's bar (:func:`projected_steps`; None: no checkpoint yet, nothing to project
    from; a finished run counts the steps it logged). A run with a post-training phase counts
    none: it mostly starts from its twin's finished training (``start_from_twin``), and a
    copied checkpoint is not work this sweep's rate should count."""
    if twin_config(run) is not None:
        return 0, 0
    finished = (directory / "result.json").exists()  # (its checkpoint is not committed)
    if not finished and checkpointed_episode(directory) is None:
        return 0, None
    lengths = logged_episode_lengths(directory)
    if not lengths:
        return 0, None
    return sum(lengths), projected_steps(lengths, int(run.config["episodes"]))


def execute(run: Run, run_dir: Path) -> dict[str, Any]:
    """The runner's execute: one training run and its evaluations, tagged for the report."""
    group, row = run_tags(run.id)
    seed = rl.resolve(run.config).seed
    twin = start_from_twin(run, run_dir)
    result = rl.execute(run, run_dir)
    if twin is not None:
        result["train"]["trained_by"] = twin
        result["earlier_compute"] = None  # the twin's training, counted in the twin's record
    return {"group": group, "row": row, "seed": seed, **result}


TWIN_MARK = "trained-by.json"
_TWIN_FILES = ("best.pt", "episodes.csv", "evals.csv")


def twin_config(run: Run) -> dict[str, Any] | None:
    """The config of ``run``'s plain twin — its own without the post-training phases — or None
    for a run with no phase (it has no twin to start from)."""
    if not any(key in run.config for key in rl.PHASES):
        return None
    return {k: v for k, v in run.config.items() if k not in rl.PHASES}


def start_from_twin(run: Run, run_dir: Path) -> str | None:
    """A run that differs from a finished run of its table only by a post-training phase (the
    headline's GP-calibrated row beside its plain one) starts from that run's training: the
    twin's checkpoint and logs are copied in, the trainer finds its checkpoint at the last
    episode, and only the phase and the evaluations run. Same settings and seed, so on one
    machine the numbers are those of training again (tested), at a fraction of the cost; the
    trainer still checks the checkpoint's identity. Returns the twin's id (also after a restart:
    ``trained-by.json`` says so), None where the run trains itself: no phase, a start of its own
    already there, or no finished twin with its checkpoint in the same directory of runs."""
    mark = run_dir / TWIN_MARK
    if mark.exists():
        if (run_dir / "checkpoint.pt").exists():
            return str(json.loads(mark.read_text())["run"])
        # a copy cut short (the checkpoint comes last): undo it and copy again
        for name in (*_TWIN_FILES, TWIN_MARK):
            (run_dir / name).unlink(missing_ok=True)
    plain = twin_config(run)
    if plain is None or any((run_dir / name).exists() for name in ("checkpoint.pt", *_TWIN_FILES)):
        return None
    for other in sorted(p for p in run_dir.parent.iterdir() if p.is_dir() and p != run_dir):
        done = load_result(run_dir.parent.parent, Run(other.name, plain))
        if done is None or done.get("config") != plain or not (other / "checkpoint.pt").exists():
            continue
        if not all((other / name).exists() for name in _TWIN_FILES):
            continue
        run_dir.mkdir(parents=True, exist_ok=True)
        write_json_atomic(mark, {"run": other.name})
        for name in _TWIN_FILES:
            shutil.copyfile(other / name, run_dir / name)
        # The checkpoint last, through a temporary name: a copy cut short leaves no checkpoint
        # (the logs are then set aside and the run trains itself).
        partial = run_dir / "checkpoint.pt.copying"
        shutil.copyfile(other / "checkpoint.pt", partial)
        os.replace(partial, run_dir / "checkpoint.pt")
        return other.name
    return None


def run_order(runs: list[Run], out_dir: str | Path) -> list[Run]:
    """The order a sweep starts ``runs`` in: runs with a post-training phase after the others,
    so each finds its twin finished (``start_from_twin``); within each kind, part-way runs
    first, the furthest along first — a sweep restarted with more runs than workers finishes
    what it has invested in before it opens new runs — then plan order."""

    def key(run: Run) -> tuple[bool, int]:
        episode = checkpointed_episode(run_dir(out_dir, run))
        return twin_config(run) is not None, -1 if episode is None else -1 - episode

    return sorted(runs, key=key)


def select_runs(runs: list[Run], only: str, table: str = "the table") -> list[Run]:
    """The runs whose id matches one of ``only``'s comma-separated globs, in plan order (so
    one sweep of two workers keeps both busy over several rows). A glob that matches no run is
    a clear error: a typo would otherwise run nothing, or less than was asked."""
    globs = [g.strip() for g in only.split(",")]
    for glob in globs:
        if not glob or not any(fnmatch.fnmatchcase(r.id, glob) for r in runs):
            raise ValueError(
                f"--only {glob!r} matches no run of {table}; ids look like {runs[0].id}"
            )
    return [r for r in runs if any(fnmatch.fnmatchcase(r.id, g) for g in globs)]


def reproduce(
    name: str,
    out_dir: str | Path,
    profile_name: str = "quick",
    workers: int = 2,
    progress: bool = True,
    command: str = "",
    report_only: bool = False,
    backend: str = "local",
    address: str | None = None,
    only: str | None = None,
) -> Path:
    """Run what is missing of table ``name`` and write its report (``report_only``: run nothing).

    ``only``: globs over run ids, comma-separated (``counter-dynarl-true-seed*``; see
    :func:`select_runs`) to run a part of the table — a shard for one machine, or the runs that
    matter first; the report covers every finished run.
    """
    spec = rl_spec(name)
    profile = profile_of(spec, profile_name)
    runs = plan_runs(spec, profile, profile_name)
    out_dir = Path(out_dir)
    todo = runs if only is None else select_runs(runs, only, name)
    if report_only or only is not None:
        results, failures = {}, {}
        for run in runs:
            done = finished_result(out_dir, run)
            if done is not None:
                results[run.id] = done
            elif run not in todo or report_only:
                # The report says only that it is not finished: how far a run got lives in its
                # checkpoint, which a clone may not have, and a report is what its committed
                # runs say (lab/scripts/rebuild_reports.py checks it). The console says more.
                failures[run.id] = "not finished yet"
                if progress:
                    print(f"{run.id}: {unfinished_state(out_dir, run)}", flush=True)
        if not report_only:
            new, failed = run_all(
                run_order([r for r in todo if r.id not in results], out_dir), execute, out_dir,
                workers, progress, backend=backend, address=address, work=training_progress,
            )  # fmt: skip
            results |= new
            failures |= failed
        if not results:
            raise ValueError(f"no finished runs of {name} ({profile_name}) in {out_dir}")
    else:
        results, failures = run_all(
            run_order(runs, out_dir), execute, out_dir, workers, progress, backend=backend,
            address=address, work=training_progress,
        )  # fmt: skip
    path = write_rl_report(spec, out_dir, profile_name, profile, runs, results, failures, command)
    if progress:
        print(f"{name}: report rewritten from {len(results)} of {len(runs)} runs: {path}")
    return path


def reproduce_all(
    out_root: str | Path, profile_name: str = "quick", dataset_seed: int = 0, **kwargs: Any
) -> list[Path]:
    """Every table, each into ``out_root/<table>`` (Table 6.1 through its own pipeline, its
    datasets drawn from ``dataset_seed``); the reports' paths."""
    from tennis2d_lab.experiments.dynamics import reproduce_table_6_1

    out_root = Path(out_root)
    paths = []
    for name, spec in SPECS.items():
        if not spec.in_all:
            continue
        out = out_root / name
        try:
            if spec.kind == "rl":
                paths.append(reproduce(name, out, profile_name, **kwargs))
            else:
                keep = ("workers", "progress", "command", "report_only")
                options = {k: v for k, v in kwargs.items() if k in keep}
                paths.append(reproduce_table_6_1(out, profile_name, seed=dataset_seed, **options))
        except ValueError as e:
            if not kwargs.get("report_only"):
                raise
            print(f"{name}: {e}; skipped")  # a report-only pass over tables not run yet
    return paths


def write_index(
    out_root: str | Path, profile_name: str, command: str, paths: list[Path]
) -> tuple[Path, Path]:
    """``out_root/README.md``: a line per report in ``paths`` and the verdicts page, which it
    writes too; ``(index, verdicts)``."""
    from tennis2d_lab.experiments.verdicts import write_verdicts

    lines = [f"# The thesis's tables, profile `{profile_name}`", "", f"Written by `{command}`.", ""]
    for p in paths:
        title = p.read_text().splitlines()[0].lstrip("# ")
        lines.append(f"- [{title}]({p.parent.name}/report.md)")
    verdicts = write_verdicts(out_root, command=command)
    lines.append(f"- [The thesis's claims: verdicts]({verdicts.name})")
    index = Path(out_root) / "README.md"
    write_text_atomic(index, "\n".join(lines) + "\n")
    return index, verdicts
