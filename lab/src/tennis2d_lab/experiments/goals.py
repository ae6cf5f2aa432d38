"""Headline goals: a held-out row against the thesis's best figure (the rule's goal test), with
its IQM and interval, and the goals table of a report."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from tennis2d_lab.experiments.rule import GOAL_MIN_SEEDS, goal_test
from tennis2d_lab.experiments.run_values import (
    EVAL_NAMES,
    METRIC_NAMES,
    metric_digits,
    values_of,
)
from tennis2d_lab.experiments.table_spec import RLTable

GOAL_RULE = (
    "Each goal names the row we ship for that task, fixed before its runs. Verdict (needs "
    f"n ≥ {GOAL_MIN_SEEDS} seeds, else *too few seeds*): Welch's t-test of our seeds against the "
    "thesis's mean and standard deviation over its 5 seeds (a one-sample t-test where the "
    "thesis gives no spread), one-sided at 0.025 each way: *met* when ours is higher, *short* "
    "when lower (by the figure less our IQM), *inconclusive* otherwise. Shown beside it: the "
    "IQM and its 95 % stratified-bootstrap interval (rliable); with fewer than 5 seeds that "
    "interval is little more than the seeds' range, which is what it says."
)


def goal_records(spec: RLTable, results: dict[str, dict], cache: Any = None) -> list[dict]:
    """Each goal of the table read on ``results``: the row's IQM and interval over seeds,
    the verdict (rule.goal_test; ``not run`` while the row has no finished run) and
    how far the IQM falls short of the figure, where it does."""
    from tennis2d_lab.experiments.statistics import over_seeds

    records = []
    for g in spec.goals:
        values = values_of(results, g.group, g.row, g.metric, g.evaluation)
        record: dict[str, Any] = {
            "table": spec.name, "goal": g.text, "group": g.group, "row": g.row,
            "metric": g.metric, "evaluation": g.evaluation, "threshold": g.threshold,
            "source": g.source, "threshold_std": g.threshold_std, "n": len(values),
            "iqm": None, "interval": None, "short_by": None, "p": None, "verdict": "not run",
        }  # fmt: skip
        if values:
            stats = over_seeds(values, cache=cache)
            said, above, below = goal_test(values, g.threshold, g.threshold_std)
            record |= {"iqm": stats.iqm, "interval": [stats.low, stats.high],
                       "short_by": max(0.0, g.threshold - stats.iqm),
                       "p": None if said == "too few seeds" else [above, below],
                       "verdict": said}  # fmt: skip
        records.append(record)
    return records


def iqm_cell(iqm: float, interval: Sequence[float], n: int, digits: int) -> str:
    """A row's IQM over its ``n`` seeds with its 95 % interval; one seed has no interval (a
    bootstrap over one seed is that seed), so it says n = 1 instead."""
    if n == 1:
        return f"{iqm:.{digits}f} (n = 1: no interval)"
    low, high = interval
    what = "" if n >= GOAL_MIN_SEEDS else ": about the seeds' range"
    return f"{iqm:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}] (n = {n}{what})"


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
        spread = r.get("threshold_std")
        to_beat = f"{r['threshold']:.{d}f}" + ("" if spread is None else f" ({spread:.{d}f})")
        lines.append(f"| {r['goal']} | {names.get(r['row'], r['row'])} | {metric} | "
                     f"{to_beat}, {r['source']} | {ours} | {short} | {r['verdict']} |")  # fmt: skip
    return lines


def goals_section(records: list[dict], spec: RLTable) -> list[str]:
    if not records:
        return []
    return ["", "## Goals: the thesis's best rows to beat", "", GOAL_RULE, "",
            *goals_table(records, {spec.name: spec.labels})]  # fmt: skip
