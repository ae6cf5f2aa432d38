"""One metric of one run, and over a table's runs: the value a report shows, its digits and its
name, and the thesis's number for the same cell."""

from __future__ import annotations

from typing import Any

from tennis2d_lab.experiments.curves import (
    LATE_INSTRUMENTS,
    PLATEAU_SHARE,
    STABILITY_WINDOW,
    episodes_to_plateau,
    late_mean,
    stability,
)
from tennis2d_lab.experiments.table_spec import RLTable


def metric_digits(metric: str) -> int:
    """The decimals a report prints ``metric`` with."""
    if metric == "episodes_to_plateau":
        return 0
    if metric in ("position_rmse", "velocity_rmse", "separation"):
        return 3
    return 2 if metric in ("AR", "average_hits", "target_slope", *LATE_INSTRUMENTS) else 1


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


METRIC_NAMES = {
    "HR": "HR", "NPR": "NPR", "SR": "SR", "AR": "AR", "average_hits": "Average Hits",
    "max_hits": "Max Hits", "min_hits": "Min Hits", "median_error": "median error (px)",
    "SR_10": "≤ 10 px", "SR_20": "≤ 20 px", "SR_40": "≤ 40 px", "SR_80": "≤ 80 px",
    "stability": f"SR spread, last {STABILITY_WINDOW} ep.",
    "target_slope": "landing / target slope",
    "q_overestimate_late": f"Q(s₀) − return, last {STABILITY_WINDOW} ep.",
    "saturated_late": f"saturated actions, last {STABILITY_WINDOW} ep.",
    "preact_abs_late": f"mean pre-tanh, last {STABILITY_WINDOW} ep.",
    "episodes_to_plateau": f"episodes to {PLATEAU_SHARE * 100:.0f} % of the rise to the peak "
    "(runs that got there within 80 % of the budget)",
    "position_rmse": "position RMSE (px)", "velocity_rmse": "velocity RMSE (px/s)",
    "separation": "z's separation (held-out k-NN accuracy)",
}  # fmt: skip


EVAL_NAMES = {"in": "in-distribution", "out": "out-of-distribution"}


def thesis_numbers(spec: RLTable, group: str, row: str, evaluation: str) -> dict[str, Any]:
    """The thesis's ``{metric: (mean, std)}`` for a row and evaluation (empty where it gives
    none); chapter 7's rows hold one such dict per evaluation."""
    numbers = spec.thesis.get(group, {}).get(row) or {}
    if set(numbers) <= set(EVAL_NAMES):
        numbers = numbers.get(evaluation) or {}
    return numbers


def values_of(results: dict[str, dict], group: str, row: str, metric: str, evaluation: str) -> list:
    """A row's values of ``metric``, in the order of its seeds (the bootstrap's input)."""
    runs = sorted((r for r in results.values() if r["group"] == group and r["row"] == row),
                  key=lambda r: r["seed"])  # fmt: skip
    return [v for v in (run_metric(metric, r, evaluation) for r in runs) if v is not None]


def with_derived_rows(spec: Any, results: dict[str, dict]) -> dict[str, dict]:
    """``results`` and, for each derived row of ``spec`` (``RLTable.derived_rows``), the runs it
    selects: its base row's ``k`` runs with the highest best validation return (the best
    periodic score, ``train.best_score``), in each group, under the derived row's name."""
    out = dict(results)
    for name, (base, k) in spec.derived_rows.items():
        for group in spec.groups:
            runs = [r for r in results.values() if r["group"] == group and r["row"] == base]
            best = sorted(runs, key=lambda r: -float(r["train"]["best_score"]))[:k]
            for r in best:
                out[f"{group}-{name}-seed{r['seed']}"] = {**r, "row": name, "derived": True}
    return out
