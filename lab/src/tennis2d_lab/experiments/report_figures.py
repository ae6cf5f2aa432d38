"""The PNG figures of an RL report: learning curves (mean ± std over seeds; thesis Figs. 5.1-5.2,
7.2-7.4), the learner's instruments, ball-flight distributions (Figs. 4.7-4.10, 7.7-7.10) and
hit scatters (Figs. 5.3-5.4)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from tennis2d.files import atomic_path
from tennis2d_lab.experiments.run_values import EVAL_NAMES
from tennis2d_lab.experiments.table_spec import RLTable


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


def figures_section(spec: RLTable, results: dict[str, dict], out_dir: Path) -> list[str]:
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
