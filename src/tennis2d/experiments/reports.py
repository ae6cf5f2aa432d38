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
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.experiments.statistics import MIN_SEEDS, StatisticsCache
from tennis2d.experiments.table_spec import LOWER_IS_BETTER, Claim, RLTable
from tennis2d.files import atomic_path, write_json_atomic, write_text_atomic

__all__ = ["claim_records", "claims_table", "read_claim", "write_rl_report"]


def _fmt(values: list[float], digits: int = 1) -> str:
    if not values:
        return "–"
    mean = float(np.mean(values))
    if len(values) == 1:
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ({float(np.std(values, ddof=1)):.{digits}f})"


def metric_digits(metric: str) -> int:
    """The decimals a report prints ``metric`` with."""
    if metric == "episodes_to_plateau":
        return 0
    if metric in ("position_rmse", "velocity_rmse", "separation"):
        return 3
    return 2 if metric in ("AR", "average_hits", "target_slope", *LATE_INSTRUMENTS) else 1


STABILITY_WINDOW = 250  # training episodes at the end of a run whose evaluations' SR spread


def stability(run: dict, window: int = STABILITY_WINDOW) -> float | None:
    """The std of the periodic evaluations' SR over the last ``window`` training episodes of a
    run (percentage points; low: the policy settled), or None without enough evaluations."""
    rows = run.get("periodic") or []
    if not rows:
        return None
    last = max(r["episode"] for r in rows)
    sr = [r["SR"] for r in rows if r["episode"] >= last - window and "SR" in r]
    # The spread of one run's own evaluations over a window (all of them, not a sample of
    # seeds): the population std, ddof 0.
    return float(np.std(sr)) if len(sr) >= 2 else None


# The learner's instruments, read from the periodic evaluations: mean over the last
# ``STABILITY_WINDOW`` training episodes (agent_training.evaluation_diagnostics).
LATE_INSTRUMENTS = {"q_overestimate_late": "q_overestimate", "saturated_late": "saturated",
                    "preact_abs_late": "preact_abs"}  # fmt: skip


def late_mean(run: dict, key: str, window: int = STABILITY_WINDOW) -> float | None:
    """The mean of periodic entry ``key`` over the last ``window`` training episodes, or None
    where the run's evaluations do not have it (runs from before the instruments)."""
    rows = [r for r in run.get("periodic") or [] if key in r]
    if not rows:
        return None
    last = max(r["episode"] for r in rows)
    return float(np.mean([r[key] for r in rows if r["episode"] >= last - window]))


# How fast a run converges (thesis Figs. 7.2-7.4 compare learning curves by eye): the first
# periodic evaluation at which the curve, smoothed over PLATEAU_WINDOW evaluations, has made
# PLATEAU_SHARE of its rise from its first evaluation to its peak. The rise, not the peak:
# an untrained rally player already returns the ball about once, and a curve that starts
# within a tenth of its peak would otherwise be timed at episode 0. Where the first
# evaluation scores 0 (every SR curve of Tables 7.1-7.2) the two are the same.
PLATEAU_WINDOW = 5
PLATEAU_SHARE = 0.9


def episodes_to_plateau(run: dict) -> float | None:
    """Training episodes until a run's smoothed periodic SR (the rally's: average hits) first
    makes ``PLATEAU_SHARE`` of its rise from its first evaluation to its peak; None without
    evaluations, or where the curve never rises above its first evaluation (nothing learned:
    no plateau to time)."""
    rows = sorted(run.get("periodic") or [], key=lambda r: r["episode"])
    key = "SR" if any("SR" in r for r in rows) else "average_hits"
    rows = [r for r in rows if key in r]
    if not rows:
        return None
    values = np.array([float(r[key]) for r in rows])
    # a trailing mean: each evaluation with up to PLATEAU_WINDOW - 1 before it
    smoothed = np.array([values[max(0, i - PLATEAU_WINDOW + 1): i + 1].mean()
                         for i in range(len(values))])  # fmt: skip
    start, peak = float(smoothed[0]), float(smoothed.max())
    if peak <= start:
        return None
    first = int(np.argmax(smoothed >= start + PLATEAU_SHARE * (peak - start)))
    return float(rows[first]["episode"])


def run_metric(metric: str, run: dict, evaluation: str) -> float | None:
    """One number of one run: a final-evaluation metric, ``median_error`` (px),
    ``stability``, ``episodes_to_plateau`` or a late instrument (``LATE_INSTRUMENTS``); None
    where the run has none."""
    if metric == "stability":
        return stability(run)
    if metric == "episodes_to_plateau":
        return episodes_to_plateau(run)
    if metric in LATE_INSTRUMENTS:
        return late_mean(run, LATE_INSTRUMENTS[metric])
    e = run.get("evaluations", {}).get(evaluation)
    if e is None:
        return None
    if metric == "median_error":
        return (e.get("landing_error") or {}).get("median")
    value = e.get(metric)
    return None if value is None else float(value)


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


METRIC_NAMES = {
    "HR": "HR", "NPR": "NPR", "SR": "SR", "AR": "AR", "average_hits": "Average Hits",
    "max_hits": "Max Hits", "min_hits": "Min Hits", "median_error": "median error (px)",
    "SR_10": "≤ 10 px", "SR_20": "≤ 20 px", "SR_40": "≤ 40 px", "SR_80": "≤ 80 px",
    "stability": f"SR spread, last {STABILITY_WINDOW} ep.",
    "target_slope": "landing / target slope",
    "q_overestimate_late": f"Q(s₀) − return, last {STABILITY_WINDOW} ep.",
    "saturated_late": f"saturated actions, last {STABILITY_WINDOW} ep.",
    "preact_abs_late": f"mean pre-tanh, last {STABILITY_WINDOW} ep.",
    "episodes_to_plateau": f"episodes to {PLATEAU_SHARE * 100:.0f} % of the rise to the peak",
    "position_rmse": "position RMSE (px)", "velocity_rmse": "velocity RMSE (px/s)",
    "separation": "z's separation (held-out k-NN accuracy)",
}  # fmt: skip
EVAL_NAMES = {"in": "in-distribution", "out": "out-of-distribution"}


def _learning_curves(
    spec: RLTable, group: str, by_row: dict[str, list[dict]], out_dir: Path, path: Path
) -> bool:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    many = len(spec.rows) > 6  # a study: more rows than a colour cycle, legend beside
    fig, ax = plt.subplots(figsize=(10, 4.2) if many else (6, 3.6))
    colours = plt.cm.tab20(np.linspace(0, 1, 20)) if many else [None] * len(spec.rows)
    drawn = False
    for row, runs in by_row.items():
        curves = []
        for r in runs:
            f = out_dir / "runs" / r["id"] / "evals.csv"
            if f.exists():
                with open(f) as fh:
                    rows = list(csv.DictReader(fh))
                column = spec.curve
                curves.append({int(x["episode"]): float(x[column]) for x in rows if x.get(column)})
        if not curves:
            continue
        episodes = sorted(set.intersection(*(set(c) for c in curves)))
        if not episodes:
            continue
        values = np.array([[c[e] for e in episodes] for c in curves])
        mean = values.mean(0)
        std = values.std(0, ddof=1) if len(values) > 1 else np.zeros_like(mean)
        colour = colours[list(spec.rows).index(row) % len(colours)]
        label = f"{spec.labels.get(row, row)} (n={len(curves)})"
        ax.plot(episodes, mean, label=label, color=colour)
        ax.fill_between(episodes, mean - std, mean + std, alpha=0.2, color=colour)
        drawn = True
    if not drawn:
        plt.close(fig)
        return False
    score = "average hits" if spec.protocol == "rally" else "average return"
    score = {"SR": "success rate (%)"}.get(spec.curve, score)
    ax.set_xlabel("training episode")
    ax.set_ylabel(f"evaluation {score}")
    ax.set_title(f"{spec.labels.get(group, group)}: learning curves (mean ± std over seeds)")
    if many:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    else:
        ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return True


INSTRUMENT_PANELS = (
    ("SR", "evaluation SR (%)"),
    ("target_slope", "landing / target slope (1: follows the target)"),
    ("q_overestimate", "Q(s₀, μ(s₀)) − realised return"),
    ("saturated", "share of actions at ±1"),
)


def _instruments(spec: RLTable, group: str, by_row: dict[str, list[dict]], path: Path) -> bool:
    """The periodic evaluations' instruments beside the SR: one line per row (mean over its
    seeds), a panel each. False (nothing drawn) where no run has them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not any("q_first" in p for rs in by_row.values() for r in rs for p in r.get("periodic", [])):
        return False
    fig, axes = plt.subplots(1, len(INSTRUMENT_PANELS), figsize=(17, 3.8))
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for i, (row, runs) in enumerate(by_row.items()):
        for ax, (key, _) in zip(axes, INSTRUMENT_PANELS, strict=True):
            curves = [{p["episode"]: p[key] for p in r.get("periodic", []) if key in p}
                      for r in runs]  # fmt: skip
            curves = [c for c in curves if c]
            if not curves:
                continue
            episodes = sorted(set.intersection(*(set(c) for c in curves)))
            mean = [float(np.mean([c[e] for c in curves])) for e in episodes]
            label = f"{spec.labels.get(row, row)} (n={len(curves)})"
            ax.plot(episodes, mean, color=colours[i % len(colours)], label=label, lw=1.2)
    for ax, (_, title) in zip(axes, INSTRUMENT_PANELS, strict=True):
        ax.set_xlabel("training episode")
        ax.set_title(title, fontsize=9)
    axes[2].axhline(0.0, color="k", lw=0.6)
    axes[1].axhline(1.0, color="k", lw=0.6)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, fontsize=7, loc="center left", bbox_to_anchor=(0.83, 0.5))
    fig.suptitle(f"{spec.labels.get(group, group)}: the learner's instruments at each "
                 "periodic evaluation (mean over seeds)", fontsize=10)  # fmt: skip
    fig.tight_layout(rect=(0, 0, 0.82, 1))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    return True


def _flights(label: str, runs_by_eval: dict[str, list[dict]], path: Path) -> bool:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    drawn = False
    for evaluation, runs in runs_by_eval.items():
        for r in runs[:1]:  # one seed's evaluation episodes: the distribution is the task's
            fl = r["evaluations"].get(evaluation, {}).get("flights")
            if not fl:
                continue
            tr = fl["trajectory"]
            t = np.arange(len(tr["n"])) / 15.0
            for ax, c in zip(axes, "xy", strict=True):
                m, s = np.array(tr[f"{c}_mean"]), np.array(tr[f"{c}_std"])
                ax.plot(t, m, label=EVAL_NAMES.get(evaluation, evaluation))
                ax.fill_between(t, m - s, m + s, alpha=0.25)
                ax.set_xlabel("time (s)")
                ax.set_ylabel(f"ball {c} (px)")
            drawn = True
    if not drawn:
        plt.close(fig)
        return False
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{label}: ball position per step, mean ± std over evaluation episodes")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return True


def _hits(label: str, runs: list[dict], evaluation: str, path: Path) -> bool:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = []
    for r in runs:
        fl = r["evaluations"].get(evaluation, {}).get("flights")
        if fl:
            rows += fl["hits"]["rows"]
    if not rows:
        return False
    a = np.array(rows, dtype=float)
    ok = a[:, 3] > 0
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, col, name in ((axes[0], 0, "ball speed after the hit (px/s)"),
                          (axes[1], 1, "ball angle after the hit (deg)")):  # fmt: skip
        ax.scatter(a[~ok, 2], a[~ok, col], s=4, c="tab:red", alpha=0.5, label="miss")
        ax.scatter(a[ok, 2], a[ok, col], s=4, c="tab:green", alpha=0.5, label="success")
        ax.set_xlabel("distance ball – target at the hit (px)")
        ax.set_ylabel(name)
    axes[0].legend(fontsize=8, markerscale=3)
    fig.suptitle(f"{label}: hits of the evaluation episodes, all seeds")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return True


def _per_seed(spec: RLTable, results: dict[str, dict]) -> list[str]:
    """One line per run: each seed's numbers, so a collapsed seed is seen, not averaged away."""
    labels, evaluation = spec.labels, spec.evaluations[0]
    metrics = [m for m in spec.metrics if m not in ("max_hits", "min_hits")]
    lines = ["", "## Each run", ""]
    lines.append("| run | best at episode | " + " | ".join(METRIC_NAMES[m] for m in metrics) + " |")
    lines.append("|---|---|" + "---|" * len(metrics))
    for group in spec.groups:
        for row in spec.rows:
            runs = [r for r in results.values() if r["group"] == group and r["row"] == row]
            for r in sorted(runs, key=lambda r: r["seed"]):
                cells = []
                for m in metrics:
                    v = run_metric(m, r, evaluation)
                    cells.append("–" if v is None else f"{v:.{metric_digits(m)}f}")
                name = f"{labels.get(group, group)}, {labels.get(row, row)}, seed {r['seed']}"
                best = r.get("train", {}).get("best_episode", "–")
                lines.append(f"| {name} | {best} | " + " | ".join(cells) + " |")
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


def first_reaching(run: dict, level: float) -> int | None:
    """The first training episode whose periodic evaluation has SR ≥ ``level``, or None."""
    for row in sorted(run.get("periodic") or [], key=lambda r: r["episode"]):
        if row.get("SR") is not None and row["SR"] >= level:
            return int(row["episode"])
    return None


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


def thesis_numbers(spec: RLTable, group: str, row: str, evaluation: str) -> dict[str, Any]:
    """The thesis's ``{metric: (mean, std)}`` for a row and evaluation (empty where it gives
    none); chapter 7's rows hold one such dict per evaluation."""
    numbers = spec.thesis.get(group, {}).get(row) or {}
    if set(numbers) <= set(EVAL_NAMES):
        numbers = numbers.get(evaluation) or {}
    return numbers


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


def _values(results: dict[str, dict], group: str, row: str, metric: str, evaluation: str) -> list:
    """A row's values of ``metric``, in the order of its seeds (the bootstrap's input)."""
    runs = sorted((r for r in results.values() if r["group"] == group and r["row"] == row),
                  key=lambda r: r["seed"])  # fmt: skip
    return [v for v in (run_metric(metric, r, evaluation) for r in runs) if v is not None]


STATISTICS_CACHE = "statistics-cache.json"  # beside report.md: what its bootstraps computed


def _over_seeds(spec: RLTable, results: dict[str, dict], cache: Any) -> list[str]:
    """Per row, the headline metric over seeds: n, mean (std, ddof 1), IQM and its 95 %
    stratified-bootstrap interval (rliable)."""
    from tennis2d.experiments.statistics import over_seeds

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
                values = _values(results, group, row, metric, evaluation)
                if not values:
                    continue
                s = over_seeds(values, cache=cache)
                ci = f" [{s.low:.{d}f}, {s.high:.{d}f}]" if s.n > 1 else " (n = 1)"
                lines.append(f"| {where}: {labels.get(row, row)} | {s.n} | "
                             f"{_fmt(values, d)} | {s.iqm:.{d}f}{ci} |")  # fmt: skip
    return lines


def read_claim(
    claim: Claim, thesis: list[float | None], x: list[float], y: list[float], cache: Any = None
) -> dict[str, Any]:
    """One claim read on its two rows' values over seeds (``x``: the better row's): the
    thesis's two figures, our means and seed counts, P(better > worse) with its 95 % bootstrap
    interval and the verdict (statistics.verdict's rule; ``not run`` while a row has no value).
    On a metric of ``LOWER_IS_BETTER`` the probability is of the lower value."""
    from tennis2d.experiments.statistics import improvement, verdict

    c = claim
    record: dict[str, Any] = {
        "claim": c.text, "group": c.group, "worse_group": c.against, "better": c.better,
        "worse": c.worse, "metric": c.metric, "evaluation": c.evaluation,
        "learner": c.learner, "no_worse": c.no_worse, "thesis": thesis,
        "ours": [float(np.mean(v)) if v else None for v in (x, y)],
        "n": [len(x), len(y)], "improvement": None, "verdict": "not run",
    }  # fmt: skip
    if x and y:
        sign = -1.0 if c.metric in LOWER_IS_BETTER else 1.0
        p = improvement([sign * v for v in x], [sign * v for v in y], cache=cache)
        record["improvement"] = [p.probability, p.low, p.high]
        record["verdict"] = verdict(p)
    return record


def claim_records(spec: RLTable, results: dict[str, dict], cache: Any = None) -> list[dict]:
    """Each thesis claim of the table read on ``results`` (:func:`read_claim`)."""
    records = []
    for c in spec.claims:
        thesis = []
        for group, row in ((c.group, c.better), (c.against, c.worse)):
            v = thesis_numbers(spec, group, row, c.evaluation).get(c.metric)
            thesis.append(None if v is None else float(v[0]))
        x = _values(results, c.group, c.better, c.metric, c.evaluation)
        y = _values(results, c.against, c.worse, c.metric, c.evaluation)
        records.append({"table": spec.name, **read_claim(c, thesis, x, y, cache)})
    return records


VERDICT_RULE = (
    "P(X > Y): the probability that a run of the first row scores above a run of the second "
    "(rliable's probability of improvement), with its 95 % bootstrap interval over seeds. "
    "Verdict: *reproduced* when the interval lies above 1/2, *contradicted* when it lies "
    f"below, *inconclusive* otherwise or with n < {MIN_SEEDS} (a claim of *no worse* that is "
    "inconclusive is at least not contradicted)."
)


def claims_table(records: list[dict], labels: dict[str, dict[str, str]]) -> list[str]:
    """Markdown rows of claim records (``labels``: per table, its spec's labels)."""
    lines = ["| claim | learner | metric | thesis | ours (mean, n) | P(X > Y) [95 % CI] | "
             "verdict |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in records:
        names = labels.get(r["table"], {})
        d = metric_digits(r["metric"])
        thesis = " vs ".join("–" if v is None else f"{v:.{d}f}" for v in r["thesis"])
        ours = " vs ".join("–" if m is None else f"{m:.{d}f}" for m in r["ours"])
        ours += f" (n = {r['n'][0]}, {r['n'][1]})"
        one_seed = min(r["n"]) == 1  # a bootstrap over one seed is that seed: no interval
        if r["improvement"] is None:
            poi = "–"
        elif one_seed:
            poi = f"{r['improvement'][0]:.2f} (no interval: n = 1)"
        else:
            poi = "{:.2f} [{:.2f}, {:.2f}]".format(*r["improvement"])
        said = r["verdict"]
        if said == "inconclusive" and min(r["n"]) < MIN_SEEDS:
            said += f" (n = {min(r['n'])})"
        elif said == "inconclusive" and r["no_worse"]:
            said += " (not contradicted)"
        rows = f"{names.get(r['better'], r['better'])} vs {names.get(r['worse'], r['worse'])}"
        where = names.get(r["group"], r["group"])
        against = r.get("worse_group") or r["group"]  # records from before cross-task claims
        if against != r["group"]:
            where += f" vs {names.get(against, against)}"
        metric = METRIC_NAMES[r["metric"]]
        if r["evaluation"] is not None:  # Table 6.1's claims have a set, not an evaluation
            metric += f" ({EVAL_NAMES.get(r['evaluation'], r['evaluation'])})"
        lines.append(f"| {r['claim']}: {rows}, {where} | {r['learner']} | {metric} | {thesis} | "
                     f"{ours} | {poi} | {said} |")  # fmt: skip
    return lines


def _claims(records: list[dict], spec: RLTable) -> list[str]:
    if not records:
        return []
    return ["", "## The thesis's claims", "", VERDICT_RULE, "",
            *claims_table(records, {spec.name: spec.labels})]  # fmt: skip


GOAL_RULE = (
    "Each goal names the row we ship for that task, fixed before its runs: its IQM over "
    "seeds with the 95 % stratified-bootstrap interval (rliable). Verdict: *met* when the "
    "interval lies above the figure to beat, *short* when it lies below (by the figure less the "
    f"IQM), *inconclusive* otherwise or with n < {MIN_SEEDS}."
)


def goal_records(spec: RLTable, results: dict[str, dict], cache: Any = None) -> list[dict]:
    """Each goal of the table read on ``results``: the row's IQM and interval over seeds,
    the verdict (statistics.goal_verdict; ``not run`` while the row has no finished run) and
    how far the IQM falls short of the figure, where it does."""
    from tennis2d.experiments.statistics import goal_verdict, over_seeds

    records = []
    for g in spec.goals:
        values = _values(results, g.group, g.row, g.metric, g.evaluation)
        record: dict[str, Any] = {
            "table": spec.name, "goal": g.text, "group": g.group, "row": g.row,
            "metric": g.metric, "evaluation": g.evaluation, "threshold": g.threshold,
            "source": g.source, "n": len(values), "iqm": None, "interval": None,
            "short_by": None, "verdict": "not run",
        }  # fmt: skip
        if values:
            stats = over_seeds(values, cache=cache)
            record |= {"iqm": stats.iqm, "interval": [stats.low, stats.high],
                       "short_by": max(0.0, g.threshold - stats.iqm),
                       "verdict": goal_verdict(stats, g.threshold)}  # fmt: skip
        records.append(record)
    return records


def iqm_cell(iqm: float, interval: Sequence[float], n: int, digits: int) -> str:
    """A row's IQM over its ``n`` seeds with its 95 % interval; one seed has no interval (a
    bootstrap over one seed is that seed), so it says n = 1 instead."""
    if n == 1:
        return f"{iqm:.{digits}f} (n = 1: no interval)"
    low, high = interval
    return f"{iqm:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}] (n = {n})"


def goals_table(records: list[dict], labels: dict[str, dict[str, str]]) -> list[str]:
    """Markdown rows of goal records (``labels``: per table, its spec's labels)."""
    lines = ["| goal | row | metric | to beat | ours: IQM [95 % CI] (n) | short by | verdict |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in records:
        names = labels.get(r["table"], {})
        d = metric_digits(r["metric"])
        metric = f"{METRIC_NAMES[r['metric']]} ({EVAL_NAMES.get(r['evaluation'], r['evaluation'])})"
        if r["iqm"] is None:
            ours, short = "– (n = 0)", "–"
        else:
            ours = iqm_cell(r["iqm"], r["interval"], r["n"], d)
            short = f"{r['short_by']:.{d}f}" if r["short_by"] else "–"
        lines.append(f"| {r['goal']} | {names.get(r['row'], r['row'])} | {metric} | "
                     f"{r['threshold']:.{d}f} ({r['source']}) | {ours} | {short} | "
                     f"{r['verdict']} |")  # fmt: skip
    return lines


def _goals(records: list[dict], spec: RLTable) -> list[str]:
    if not records:
        return []
    return ["", "## Goals: the thesis's best rows to beat", "", GOAL_RULE, "",
            *goals_table(records, {spec.name: spec.labels})]  # fmt: skip


def _figures(spec: RLTable, results: dict[str, dict], out_dir: Path) -> list[str]:
    """Draw the spec's figures (learning curves, flights, hits); their Markdown lines."""
    labels, figures, fig_lines = spec.labels, spec.figures, []
    for group in spec.groups:
        by_row = {
            row: [r for r in results.values() if r["group"] == group and r["row"] == row]
            for row in spec.rows
        }
        if figures.get("learning_curves"):
            name = f"learning-{group}.png"
            if _learning_curves(spec, group, by_row, out_dir, out_dir / name):
                fig_lines.append(f"![learning curves, {labels.get(group, group)}]({name})")
            name = f"instruments-{group}.png"
            if _instruments(spec, group, by_row, out_dir / name):
                fig_lines.append(f"![instruments, {labels.get(group, group)}]({name})")
        if group in figures.get("flights", []):
            for row, rs in by_row.items():
                if rs:
                    name = f"flights-{group}-{row}.png"
                    if _flights(f"{labels.get(group, group)}, {labels.get(row, row)}",
                                {e: rs for e in spec.evaluations}, out_dir / name):  # fmt: skip
                        fig_lines.append(f"![ball flights, {group}, {row}]({name})")
                    break  # the incoming flights are the task's: one row shows them
        hit_row = figures.get("hits", {}).get(group)
        if hit_row and by_row.get(hit_row):
            name = f"hits-{group}-{hit_row}.png"
            label = f"{labels.get(group, group)}, {labels.get(hit_row, hit_row)}"
            if _hits(label, by_row[hit_row], spec.evaluations[0], out_dir / name):
                fig_lines.append(f"![hits, {group}]({name})")
    return ["", "## Figures", "", *fig_lines] if fig_lines else []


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
        why = " (held out: no other table trains these seeds or plays these episodes)."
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
    lines += _summary_tables(spec, results)
    cache = StatisticsCache.load(out_dir / STATISTICS_CACHE)
    lines += _over_seeds(spec, results, cache)
    claims = claim_records(spec, results, cache)
    lines += _claims(claims, spec)
    goals = goal_records(spec, results, cache)
    lines += _goals(goals, spec)
    lines += _per_seed(spec, results)  # every run, so a collapsed seed is seen
    if spec.collapse_check:
        lines += _collapse_check(spec, results, out_dir)
    if spec.sample_efficiency:
        lines += _sample_efficiency(spec, results)
    if spec.protocol == "single":
        lines += _by_target(spec, results)
    lines += _figures(spec, results, out_dir)
    lines += failures_section(failures)
    path = out_dir / "report.md"
    write_text_atomic(path, "\n".join(lines) + "\n")
    cache.save()
    summary = {**_results_json(spec, profile_name, profile, results), "claims": claims}
    if goals:
        summary["goals"] = goals
    write_json_atomic(out_dir / "results.json", summary)
    return path
