"""Reports of the RL tables: Markdown in the thesis's format beside its numbers, and PNG figures.

Cells are mean (std) over seeds of each run's final evaluation; Max / Min Hits (rally) are the
extremes over all episodes and seeds, as in the thesis. Figures: learning curves (the periodic
evaluations, mean ± std over seeds; thesis Figs. 5.1-5.2, 7.2-7.4), ball-flight distributions
(mean ± std of x and y per step; Figs. 4.7-4.10, 7.7-7.10) and hit scatters (speed and angle
of the ball after the hit against its distance to the target; Figs. 5.3-5.4).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.files import write_json_atomic, write_text_atomic
from tennis2d_lab.experiments.claims import (
    claim_records,
    claims_section,
    claims_table,
    read_claim,
)
from tennis2d_lab.experiments.curves import (
    first_reaching,
)
from tennis2d_lab.experiments.goals import (
    goal_records,
    goals_section,
)
from tennis2d_lab.experiments.report_figures import figures_section
from tennis2d_lab.experiments.run_values import (
    EVAL_NAMES,
    METRIC_NAMES,
    metric_digits,
    run_metric,
    thesis_numbers,
    values_of,
    with_derived_rows,
)
from tennis2d_lab.experiments.statistics import StatisticsCache
from tennis2d_lab.experiments.table_spec import RLTable

__all__ = ["claim_records", "claims_table", "read_claim", "write_rl_report"]


def _fmt(values: list[float], digits: int = 1) -> str:
    if not values:
        return "–"
    mean = float(np.mean(values))
    if len(values) == 1:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ({float(np.std(values, ddof=1)):.{digits}f})"


def _cell(metric: str, runs: list[dict], evaluation: str) -> str:
    evals = [r["evaluations"][evaluation] for r in runs if evaluation in r.get("evaluations", {})]
    if not evals:
        return "–"
    if metric == "max_hits":
        return str(max(e["max_hits"] for e in evals))
    if metric == "min_hits":
        return str(min(e["min_hits"] for e in evals))
    values = [v for v in (run_metric(metric, r, evaluation) for r in runs) if v is not None]
    cell = _fmt(values, metric_digits(metric))
    interval = evals[0].get(f"{metric}_interval") if len(evals) == len(values) == 1 else None
    if interval is not None:  # one seed: how far its figure could move with other episodes
        d = metric_digits(metric)
        cell += f" [{interval[0]:.{d}f}, {interval[1]:.{d}f}]"
    return cell


def _thesis_cell(metric: str, value: Any) -> str:
    if value is None:
        return "–"
    mean, std = value
    if std is None:
        return f"{mean:g}"
    d = metric_digits(metric)
    return f"{mean:.{d}f} ({std:.{d}f})"


def _per_seed(spec: RLTable, results: dict[str, dict]) -> list[str]:
    """One line per run: each seed's numbers, so a collapsed seed is seen, not averaged away."""
    labels, evaluation = spec.labels, spec.evaluations[0]
    metrics = [m for m in spec.metrics if m not in ("max_hits", "min_hits")]
    lines = ["", "## Each run", ""]
    # A table that selects runs by their validation shows each run's best validation score.
    scored = bool(spec.derived_rows)
    head = "| run | best at episode | " + ("best validation score | " if scored else "")
    lines.append(head + " | ".join(METRIC_NAMES[m] for m in metrics) + " |")
    lines.append("|---|---|" + ("---|" if scored else "") + "---|" * len(metrics))
    for group in spec.groups:
        for row in spec.rows:
            runs = [r for r in results.values() if r["group"] == group and r["row"] == row]
            for r in sorted(runs, key=lambda r: r["seed"]):
                cells = []
                for m in metrics:
                    v = run_metric(m, r, evaluation)
                    cells.append("–" if v is None else f"{v:.{metric_digits(m)}f}")
                name = f"{labels.get(group, group)}, {labels.get(row, row)}, seed {r['seed']}"
                train = r.get("train", {})
                score = train.get("best_score")
                score = "" if not scored else "– | " if score is None else f"{score:.3f} | "
                lines.append(f"| {name} | {train.get('best_episode', '–')} | {score}"
                             + " | ".join(cells) + " |")  # fmt: skip
    return lines


CRITIC_WINDOW = 100  # training episodes at the end of a run over which its critic is read


def _late_critic_value(run_dir: Path, algo: str) -> tuple[float, float] | None:
    """``(Q, return)``: the critic's mean value of the actor's actions (−actor loss: DDPG and
    TD3 only; SAC's holds its entropy term) and the mean training return, over the run's last
    ``CRITIC_WINDOW`` training episodes; None where not available."""
    path = run_dir / "episodes.csv"
    if algo not in ("ddpg", "td3") or not path.exists():
        return None
    with open(path) as fh:
        rows = list(csv.DictReader(fh))[-CRITIC_WINDOW:]
    q = [-float(r["actor_loss"]) for r in rows if r.get("actor_loss")]
    if not q:
        return None
    return float(np.mean(q)), float(np.mean([float(r["return"]) for r in rows]))


def _collapse_check(spec: RLTable, results: dict[str, dict], out_dir: Path) -> list[str]:
    """Per group and row: how many seeds beat the random policy's AR by the spec's margin
    (``spec.collapse_check``: ``reference_ar`` per group, ``margin``, ``source``), and the
    critics' late value estimates beside the returns they estimate."""
    check = spec.collapse_check
    labels, evaluation, margin = spec.labels, spec.evaluations[0], check["margin"]
    lines = ["", "## Collapse check", "",
             f"A seed has collapsed when its AR is below the random policy's AR + {margin} "
             f"({check['source']}). *Critic's Q*: the critic's mean value of the actor's own "
             f"actions over the last {CRITIC_WINDOW} training episodes (DDPG and TD3), beside "
             "the mean training return over them; no return exceeds 1 (one reward ≤ 1, γ = 1), "
             "so a Q above 1 is overestimation. Lowest over seeds – highest.", "",
             "| task | method | threshold | seeds above it | lowest AR (seed) | critic's Q "
             "| training return |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for group in spec.groups:
        threshold = check["reference_ar"][group] + margin
        for row in spec.rows:
            runs = sorted(
                (r for r in results.values() if r["group"] == group and r["row"] == row),
                key=lambda r: r["seed"],
            )
            if not runs:
                continue
            ars = [(run_metric("AR", r, evaluation), r["seed"]) for r in runs]
            above = sum(ar is not None and ar >= threshold for ar, _ in ars)
            low, seed = min(ars, key=lambda a: -math.inf if a[0] is None else a[0])
            lowest = "–" if low is None else f"{low:.2f} ({seed})"
            late = [
                v for r in runs
                if (v := _late_critic_value(out_dir / "runs" / r["id"], r["config"]["algo"]))
            ]  # fmt: skip
            q = _span([v[0] for v in late])
            ret = _span([v[1] for v in late])
            lines.append(f"| {labels.get(group, group)} | {labels.get(row, row)} | "
                         f"{threshold:.2f} | {above} of {len(runs)} | {lowest} | {q} | "
                         f"{ret} |")  # fmt: skip
    return lines


def _by_target(spec: RLTable, results: dict[str, dict]) -> list[str]:
    """Per group and row: SR (%) per band of the target's x, mean over the seeds whose final
    evaluation has it (``by_target``; runs evaluated before it was added have none)."""
    labels, evaluation, lines = spec.labels, spec.evaluations[0], []
    for group in spec.groups:
        rows = []
        for row in spec.rows:
            bands = [
                e["by_target"]
                for r in results.values()
                if r["group"] == group and r["row"] == row
                and (e := r["evaluations"].get(evaluation)) and e.get("by_target")
            ]  # fmt: skip
            if bands:
                rows.append((row, bands))
        if not rows:
            continue
        names = sorted({b for _, bands in rows for run in bands for b in run},
                       key=lambda b: float(b.split("-")[0]))  # fmt: skip
        if not lines:
            lines = ["", "## Where they miss", "",
                     "SR (%) by the target's x (px; the net at 400), mean over the seeds whose "
                     "evaluation has it (n); the median landing error and its bias (+ = long) "
                     "are in each run's result.json (`by_target`)."]  # fmt: skip
        lines += ["", f"**{labels.get(group, group)}**", "",
                  "| method | n | " + " | ".join(names) + " |",
                  "|---|---|" + "---|" * len(names)]  # fmt: skip
        for row, bands in rows:
            cells = []
            for name in names:
                values = [run[name]["SR"] for run in bands if name in run]
                cells.append(f"{np.mean(values):.1f}" if values else "–")
            lines.append(f"| {labels.get(row, row)} | {len(bands)} | " + " | ".join(cells) + " |")
    return lines


def _sample_efficiency(spec: RLTable, results: dict[str, dict]) -> list[str]:
    """For each (treated row → its baseline row) of ``spec.sample_efficiency``, seed by
    seed: the baseline's final SR, the episode its kept model comes from (by definition the
    one that scored it), and the first periodic evaluation of the treated run at that SR or
    above; the treated run's final SR beside it. A treated run that reaches the baseline's
    final SR in at most half the episodes is marked ✓ (issue 10's goal for relabeling)."""
    labels, evaluation = spec.labels, spec.evaluations[0]
    lines = [
        "",
        "## Episodes to the baseline's final SR",
        "",
        "Seed by seed: the baseline's final SR, the training episode of its kept model (the "
        "one that scored it), and the first periodic evaluation of the treated run with an SR "
        "at least that (periodic evaluations are smaller samples than the final one, so this is "
        "a noisy reading). ✓: in at most half the baseline's episodes.",
        "",
        "| task | treated / baseline | seed | baseline final SR | at episode "
        "| treated reaches it at | ≤ half | treated final SR |",
        "|---|---|---|---|---|---|---|---|",
    ]
    rows = 0
    for group in spec.groups:
        for treated, baseline in spec.sample_efficiency.items():
            by_seed = {
                row: {r["seed"]: r for r in results.values()
                      if r.get("group") == group and r.get("row") == row}
                for row in (treated, baseline)
            }  # fmt: skip
            for seed in sorted(set(by_seed[treated]) & set(by_seed[baseline])):
                base, mine = by_seed[baseline][seed], by_seed[treated][seed]
                base_sr = run_metric("SR", base, evaluation)
                mine_sr = run_metric("SR", mine, evaluation)
                at = (base.get("train") or {}).get("best_episode")
                if base_sr is None or mine_sr is None or at is None:
                    continue
                reached = first_reaching(mine, base_sr)
                half = "–" if reached is None else ("✓" if reached <= at / 2 else "✗")
                pair = f"{labels.get(treated, treated)} / {labels.get(baseline, baseline)}"
                lines.append(
                    f"| {labels.get(group, group)} | {pair} | {seed} | {base_sr:.1f} | {at} | "
                    f"{'never' if reached is None else reached} | {half} | {mine_sr:.1f} |"
                )
                rows += 1
    return lines if rows else []


def _span(values: list[float]) -> str:
    return f"{min(values):.2f} – {max(values):.2f}" if values else "–"


def _summary_tables(spec: RLTable, results: dict[str, dict]) -> list[str]:
    """One Markdown table per group and evaluation: our rows (mean (std) over seeds) beside
    the thesis's."""
    labels, lines = spec.labels, []
    for group in spec.groups:
        for evaluation in spec.evaluations:
            title = labels.get(group, group)
            if len(spec.evaluations) > 1:
                title += f", {EVAL_NAMES.get(evaluation, evaluation)}"
            lines += ["", f"## {title}", ""]
            lines.append("| method | " + " | ".join(METRIC_NAMES[m] for m in spec.metrics) + " |")
            lines.append("|---|" + "---|" * len(spec.metrics))
            for row in spec.rows:
                mine = [r for r in results.values() if r["group"] == group and r["row"] == row]
                name = labels.get(row, row)
                if mine:
                    cells = [_cell(m, mine, evaluation) for m in spec.metrics]
                    lines.append(f"| {name} (ours, n={len(mine)}) | " + " | ".join(cells) + " |")
                thesis = thesis_numbers(spec, group, row, evaluation)
                if thesis:
                    cells = [_thesis_cell(m, thesis.get(m)) for m in spec.metrics]
                    lines.append(f"| {name} (thesis) | " + " | ".join(cells) + " |")
    return lines


STATISTICS_CACHE = "statistics-cache.json"  # beside report.md: what its bootstraps computed


def _over_seeds(spec: RLTable, results: dict[str, dict], cache: Any) -> list[str]:
    """Per row, the headline metric over seeds: n, mean (std, ddof 1), IQM and its 95 %
    stratified-bootstrap interval (rliable)."""
    from tennis2d_lab.experiments.statistics import over_seeds

    metric, labels = spec.headline, spec.labels
    d = metric_digits(metric)
    lines = [
        "", f"## {METRIC_NAMES[metric]} over seeds (rliable)", "",
        "IQM: the interquartile mean over seeds; its 95 % stratified-bootstrap interval in "
        "brackets (none for n = 1: one seed says nothing of another). Std: ddof 1.", "",
        "| row | n | mean (std) | IQM [95 % CI] |", "|---|---|---|---|",
    ]  # fmt: skip
    for group in spec.groups:
        for evaluation in spec.evaluations:
            where = labels.get(group, group)
            if len(spec.evaluations) > 1:
                where += f", {EVAL_NAMES.get(evaluation, evaluation)}"
            for row in spec.rows:
                values = values_of(results, group, row, metric, evaluation)
                if not values:
                    continue
                s = over_seeds(values, cache=cache)
                ci = f" [{s.low:.{d}f}, {s.high:.{d}f}]" if s.n > 1 else " (n = 1)"
                lines.append(f"| {where}: {labels.get(row, row)} | {s.n} | "
                             f"{_fmt(values, d)} | {s.iqm:.{d}f}{ci} |")  # fmt: skip
    return lines


def _results_json(
    spec: RLTable, profile_name: str, profile: dict[str, Any], results: dict[str, dict]
) -> dict[str, Any]:
    """``results.json``: every finished run, without the bulky flight statistics."""
    slim = []
    for r in sorted(results.values(), key=lambda r: r["id"]):
        evals = {
            k: {m: v for m, v in e.items() if m != "flights"} for k, e in r["evaluations"].items()
        }
        slim.append({"id": r["id"], "group": r["group"], "row": r["row"], "seed": r["seed"],
                     "train": r["train"], "evaluations": evals,
                     "periodic": r.get("periodic", [])})  # fmt: skip
    return {"table": spec.name, "profile": profile_name, **profile, "runs": slim}


def failures_section(failures: dict[str, str]) -> list[str]:
    """The report's list of runs left out (not finished, or failed: the error's last line)."""
    if not failures:
        return []
    lines = ["", "## Runs not in this report", ""]
    return lines + [
        f"- `{k}`: {str(v).strip().splitlines()[-1]}" for k, v in sorted(failures.items())
    ]


def _budget(runs: list[Any], episodes: int) -> tuple[str, list[str]]:
    """The header's training budget and a line naming the rows that train another number of
    episodes than the profile's (a spec row's ``episodes_factor``), if any. Where every run
    has the same own budget (the held-out rally), the header names that budget itself."""
    own = sorted({(run_tags(r.id)[1], r.config["episodes"]) for r in runs
                  if r.config.get("episodes", episodes) != episodes})  # fmt: skip
    if not own:
        return str(episodes), []
    budgets = {r.config.get("episodes", episodes) for r in runs}
    if len(budgets) == 1:
        (n,) = budgets
        return f"{n:,} (the spec's `episodes_factor` × the profile's {episodes})", []
    rows = ", ".join(f"`{row}` {n:,}" for row, n in own)
    line = f"Rows with their own training budget (the spec's `episodes_factor`): {rows}."
    return str(episodes), ["", line]


def run_tags(run_id: str) -> tuple[str, str]:
    """``(group, row)`` of a run id ``{group}-{row}-seed{n}`` (rows may contain dashes,
    groups may not)."""
    stem = run_id.rsplit("-", 1)[0]
    group, row = stem.split("-", 1)
    return group, row


def compute_line(results: dict[str, dict]) -> str:
    """The compute the report's finished runs recorded: CPU and wall hours, the CPU models."""
    records = [r["compute"] for r in results.values() if isinstance(r.get("compute"), dict)]
    if not records:
        return "Compute: none of these runs recorded its compute (they predate the record)."
    cpu = sum(float(c.get("cpu_seconds", 0.0)) for c in records) / 3600
    wall = sum(float(c.get("wall_seconds", 0.0)) for c in records) / 3600
    models = sorted({str(c.get("cpu_model", "unknown")) for c in records})
    over = "the run" if len(records) == 1 else f"the {len(records)} runs"
    line = (f"Compute: {cpu:.1f} CPU-hours ({wall:.1f} wall-hours) over {over} that recorded "
            f"it, on {', '.join(models)}")  # fmt: skip
    unrecorded = len(results) - len(records)
    return line + (f"; {unrecorded} older runs did not record it." if unrecorded else ".")


def _ranges(profile: dict[str, Any], held_out: bool = False) -> str:
    """Which training seeds and which evaluation episodes the report's figures come from."""
    first = int(profile.get("first_seed", 0))
    episode = int(profile.get("final_eval_seed", 0))
    n = int(profile["final_eval_episodes"])
    if held_out:
        why = (
            " (held out: no other RL table of `-v1` trains these seeds or plays these "
            "episodes; Table 6.1's dynamics models count seeds 0-9 and `table-4.1-thesis` "
            "seeds 0-29 of the thesis preset, other kinds of run that share no episode, "
            "network or data with these)."
        )
    elif episode == 0:
        why = " (the protocol's evaluation episodes)."
    else:
        why = " (a tuning range of its own: no thesis table reports these episodes)."
    last = first + profile["seeds"] - 1
    seeds = f"Training seed {first}" if last == first else f"Training seeds {first}–{last}"
    return (
        f"{seeds}; the final evaluation plays the episodes of reset seeds "
        f"{episode:,}–{episode + n - 1:,}{why}"
    )


def write_rl_report(
    spec: RLTable,
    out_dir: Path,
    profile_name: str,
    profile: dict[str, Any],
    runs: list[Any],
    results: dict[str, dict],
    failures: dict[str, str],
    command: str,
) -> Path:
    """Write ``report.md`` and ``results.json`` of an RL table into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    budget, own_budgets = _budget(runs, profile["episodes"])
    lines = [
        f"# {spec.title}",
        "",
        f"Profile `{profile_name}`: {profile['seeds']} seeds × {budget} training "
        f"episodes, best model (by {profile['eval_episodes']}-episode evaluations every "
        f"{profile['eval_every']} episodes) evaluated on {profile['final_eval_episodes']} "
        f"episodes. {len(results)} of {len(runs)} runs finished. Command: `{command}`.",
        "",
        _ranges(profile, spec.held_out),
        *own_budgets,
        "",
        compute_line(results),
        "",
        "Mean (std, ddof 1) over seeds; the thesis's numbers in the rows marked *thesis*. A row of "
        "one seed gives, where its result has it, the 95 % interval of its figure over its "
        "evaluation episodes in brackets (SR: Wilson; Average Hits: bootstrap).",
    ]
    notes = out_dir / spec.notes if spec.notes else None
    if notes is not None and notes.exists():  # the study's own prose, kept beside its results
        lines += ["", notes.read_text().strip()]
    selected = with_derived_rows(spec, results)  # and the rows that select others' runs
    lines += _summary_tables(spec, selected)
    cache = StatisticsCache.load(out_dir / STATISTICS_CACHE)
    lines += _over_seeds(spec, selected, cache)
    claims = claim_records(spec, selected, cache)
    lines += claims_section(claims, spec)
    goals = goal_records(spec, selected, cache)
    lines += goals_section(goals, spec)
    lines += _per_seed(spec, results)  # every run, so a collapsed seed is seen
    if spec.collapse_check:
        lines += _collapse_check(spec, results, out_dir)
    if spec.sample_efficiency:
        lines += _sample_efficiency(spec, results)
    if spec.protocol == "single":
        lines += _by_target(spec, results)
    lines += figures_section(spec, results, out_dir)
    lines += failures_section(failures)
    path = out_dir / "report.md"
    write_text_atomic(path, "\n".join(lines) + "\n")
    cache.save()
    summary = {**_results_json(spec, profile_name, profile, results), "claims": claims}
    if goals:
        summary["goals"] = goals
    write_json_atomic(out_dir / "results.json", summary)
    return path
