"""The thesis's claims a table tests: each read from its rows' per-seed values by the verdict
rule (statistics.verdict), and the claims table of a report."""

from __future__ import annotations

from typing import Any

import numpy as np

from tennis2d_lab.experiments.run_values import (
    EVAL_NAMES,
    METRIC_NAMES,
    metric_digits,
    thesis_numbers,
    values_of,
)
from tennis2d_lab.experiments.statistics import MIN_SEEDS
from tennis2d_lab.experiments.table_spec import LOWER_IS_BETTER, Claim, RLTable


def read_claim(
    claim: Claim, thesis: list[float | None], x: list[float], y: list[float], cache: Any = None
) -> dict[str, Any]:
    """One claim read on its two rows' values over seeds (``x``: the better row's): the
    thesis's two figures, our means and seed counts, P(better > worse) with its 95 % bootstrap
    interval and the verdict (statistics.verdict's rule; ``not run`` while a row has no value).
    On a metric of ``LOWER_IS_BETTER`` the probability is of the lower value."""
    from tennis2d_lab.experiments.statistics import improvement, verdict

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
        x = values_of(results, c.group, c.better, c.metric, c.evaluation)
        y = values_of(results, c.against, c.worse, c.metric, c.evaluation)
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


def claims_section(records: list[dict], spec: RLTable) -> list[str]:
    if not records:
        return []
    return ["", "## The thesis's claims", "", VERDICT_RULE, "",
            *claims_table(records, {spec.name: spec.labels})]  # fmt: skip
