"""The page of verdicts: every thesis claim the tables test, read by one rule, on one page.

Each RL table's report stores its claims, read on its finished runs, in its ``results.json``
(``reports.claim_records``); this page gathers them from ``root/<table>/results.json``, says
the rule once (``reports.VERDICT_RULE``), counts the verdicts and links each table's report. The
claims no table reads by the rule yet (Table 6.1's and the convergence figures') are listed with
where their evidence is, so the page never looks more complete than it is.

    tennis2d verdicts --root results --out results/verdicts.md
"""

from __future__ import annotations

import json
import os
from collections import Counter
from pathlib import Path

from tennis2d.experiments.reports import VERDICT_RULE, claims_table
from tennis2d.experiments.specs import SPECS
from tennis2d.files import write_text_atomic

__all__ = ["NOT_BY_RULE", "collect", "write_verdicts"]

# Thesis claims that are not a comparison of two RL rows' final evaluations, with the report
# (relative to the root) where their evidence is.
NOT_BY_RULE = (
    ("L2CDM has the lowest position RMSE (Table 6.1)", "table-6.1/report.md"),
    ("the contrastive loss does not help velocity prediction (Table 6.1)", "table-6.1/report.md"),
    ("L2CDM's latent z separates the physical parameters (Figs. 6.5-6.6)", "table-6.1/report.md"),
    ("DynARL does not converge faster than vanilla (Figs. 7.2-7.4)", "table-7.1/report.md"),
)


def collect(root: Path) -> tuple[list[dict], list[str]]:
    """The claim records of every table under ``root`` that has a ``results.json`` with
    them, and the names of the tables with claims that have none yet."""
    records, missing = [], []
    for name, spec in SPECS.items():
        if spec.kind != "rl" or not spec.claims:
            continue
        path = root / name / "results.json"
        try:
            stored = json.loads(path.read_text())["claims"]
        except (OSError, KeyError, TypeError, json.JSONDecodeError):
            missing.append(name)
            continue
        records += [r for r in stored if isinstance(r, dict)]
    return records, missing


def write_verdicts(root: str | Path, out: str | Path | None = None, command: str = "") -> Path:
    """Write the verdicts page of the tables under ``root`` (default ``root/verdicts.md``)."""
    root = Path(root)
    out = Path(out) if out is not None else root / "verdicts.md"
    records, missing = collect(root)
    labels = {name: spec.labels for name, spec in SPECS.items() if spec.kind == "rl"}
    counts = Counter((r["learner"], r["verdict"]) for r in records)
    rel = Path(os.path.relpath(root, out.parent))  # links from the page to the reports
    lines = [
        "# The thesis's claims: verdicts",
        "",
        f"Read from the tables under `{root}`" + (f" by `{command}`." if command else "."),
        "Each table's report has the rows, the seeds and the evaluation episodes behind them.",
        "",
        "**The rule.** " + VERDICT_RULE,
        "",
        "| learner | reproduced | contradicted | inconclusive | not run |",
        "|---|---|---|---|---|",
    ]
    for learner in ("thesis", "ours"):
        cells = [str(counts[(learner, v)]) for v in
                 ("reproduced", "contradicted", "inconclusive", "not run")]  # fmt: skip
        lines.append(f"| {learner} | " + " | ".join(cells) + " |")
    for name in dict.fromkeys(r["table"] for r in records):
        title = SPECS[name].title.split(":")[0]
        link = (rel / name / "report.md").as_posix()
        lines += ["", f"## {title} ([report]({link}))", ""]
        lines += claims_table([r for r in records if r["table"] == name], labels)
    if missing:
        lines += ["", "Tables with claims but no `results.json` yet: "
                  + ", ".join(f"`{m}`" for m in missing) + "."]  # fmt: skip
    lines += ["", "## Claims not read by the rule yet", ""]
    lines += [f"- {text}: see [{path}]({(rel / path).as_posix()})" for text, path in NOT_BY_RULE]
    write_text_atomic(out, "\n".join(lines) + "\n")
    return out
