"""The thesis's claims a table tests: each read from its rows' per-seed values by the verdict
rule (:mod:`tennis2d_lab.experiments.rule`), and the claims table of a report."""

from __future__ import annotations

from typing import Any

import numpy as np

from tennis2d_lab.experiments.rule import rank_test
from tennis2d_lab.experiments.run_values import (
    EVAL_NAMES,
    METRIC_NAMES,
    metric_digits,
    thesis_numbers,
    values_of,
)
from tennis2d_lab.experiments.table_spec import LOWER_IS_BETTER, Claim, RLTable


def read_claim(
    claim: Claim, thesis: list[float | None], x: list[float], y: list[float], cache: Any = None
) -> dict[str, Any]:
    """One claim read on its two rows' values over seeds (``x``: the better row's): the
    thesis's two figures, our means and seed counts, P(better > worse) with its 95 % bootstrap
    interval (how far apart the rows are), the exact rank test's one-sided p-values and the
    verdict (:func:`~tennis2d_lab.experiments.rule.rank_test`; ``not run`` while a row has no
    value). On a metric of ``LOWER_IS_BETTER`` both read the lower value as the better."""
    from tennis2d_lab.experiments.statistics import improvement

    c = claim
    record: dict[str, Any] = {
        "claim": c.text, "group": c.group, "worse_group": c.against, "better": c.better,
        "worse": c.worse, "metric": c.metric, "evaluation": c.evaluation,
        "learner": c.learner, "no_worse": c.no_worse, "thesis": thesis,
        "ours": [float(np.mean(v)) if v else None for v in (x, y)],
        "n": [len(x), len(y)], "improvement": None, "p": None, "verdict": "not run",
    }  # fmt: skip
    if x and y:
        sign = -1.0 if c.metric in LOWER_IS_BETTER else 1.0
        sx, sy = [sign * v for v in x], [sign * v for v in y]
        p = improvement(sx, sy, cache=cache)
        record["improvement"] = [p.probability, p.low, p.high]
        test = rank_test(sx, sy)
        record["p"] = [test.p_greater, test.p_less]  # one-sided: better > worse, and below
        record["verdict"] = test.verdict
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
        record = {"table": spec.name, **read_claim(c, thesis, x, y, cache)}
        ran = [any(r["group"] == g and r["row"] == row for r in results.values())
               for g, row in ((c.group, c.better), (c.against, c.worse))]  # fmt: skip
        if record["verdict"] == "not run" and all(ran):
            # runs, but no value: a curve that never reached its plateau within the budget
            record["verdict"] = "not measurable"
        records.append(record)
    return records


VERDICT_RULE = (
    'Each claim "X beats Y" is read on the two rows\' per-seed values (one final evaluation '
    "per training seed) by the exact Wilcoxon-Mann-Whitney rank-sum test: *reproduced* when X's "
    "values rank high (one-sided p ≤ 0.025), *contradicted* when they rank low (p ≤ 0.025 the "
    "other way), *inconclusive* otherwise, *too few seeds* where n and m seeds can never reach "
    "p ≤ 0.025 (1 / C(n + m, n) > 0.025, e.g. 3 against 3). A two-sided test at level 0.05: "
    "under no difference it says *reproduced* or *contradicted* at most 5 % of the time (the "
    "exact rate at each n, m is on the verdicts page). P(X > Y) (rliable's probability of "
    "improvement, 95 % bootstrap interval) is shown for how far apart the rows are; it decides "
    "nothing. A claim of *no worse* that is inconclusive is at least not contradicted. Episodes "
    "to plateau count only runs whose curve got there within the first 80 % of its budget; "
    "where a row has none, the comparison is *not measurable*."
)


def claims_table(records: list[dict], labels: dict[str, dict[str, str]]) -> list[str]:
    """Markdown rows of claim records (``labels``: per table, its spec's labels)."""
    lines = ["| claim | learner | metric | thesis | ours (mean, n) | P(X > Y) [95 % CI] | "
             "p (one-sided) | verdict |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip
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
        if said == "inconclusive" and r["no_worse"]:
            said += " (not contradicted)"
        if r.get("holm"):  # set by the verdicts page: survives Holm's correction there
            said += ", Holm ✓"
        pv = r.get("p")
        pcell = "–" if pv is None else f"{pv[0]:.3f}"
        rows = f"{names.get(r['better'], r['better'])} vs {names.get(r['worse'], r['worse'])}"
        where = names.get(r["group"], r["group"])
        against = r.get("worse_group") or r["group"]  # records from before cross-task claims
        if against != r["group"]:
            where += f" vs {names.get(against, against)}"
        metric = METRIC_NAMES[r["metric"]]
        if r["evaluation"] is not None:  # Table 6.1's claims have a set, not an evaluation
            metric += f" ({EVAL_NAMES.get(r['evaluation'], r['evaluation'])})"
        lines.append(f"| {r['claim']}: {rows}, {where} | {r['learner']} | {metric} | {thesis} | "
                     f"{ours} | {poi} | {pcell} | {said} |")  # fmt: skip
    return lines


def claims_section(records: list[dict], spec: RLTable) -> list[str]:
    if not records:
        return []
    return ["", "## The thesis's claims", "", VERDICT_RULE, "",
            *claims_table(records, {spec.name: spec.labels})]  # fmt: skip
