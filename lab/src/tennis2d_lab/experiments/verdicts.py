"""The page of verdicts: every thesis claim the tables test, read by one rule, on one page.

Each RL table's report stores its claims, read on its finished runs, in its ``results.json``
(``claims.claim_records``); this page gathers them from ``root/<table>/results.json``, says
the rule once (``claims.VERDICT_RULE``), counts the verdicts and links each table's report
(Table 6.1's claims too: its report stores them the same way; its t-SNE claim is read on z's
separation score).

    tennis2d verdicts --root results --out results/verdicts.md
"""

from __future__ import annotations

import json
import os
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from tennis2d.files import write_text_atomic
from tennis2d_lab.experiments.claims import VERDICT_RULE, claims_table
from tennis2d_lab.experiments.goals import GOAL_RULE, goal_records, goals_table, iqm_cell
from tennis2d_lab.experiments.rule import false_verdict_rate, holm
from tennis2d_lab.experiments.run_values import METRIC_NAMES, metric_digits
from tennis2d_lab.experiments.specs import SPECS

__all__ = [
    "VERDICTS", "by_claim", "collect", "collect_goals", "headline_table", "systems_table",
    "write_verdicts",
]  # fmt: skip

VERDICTS = (
    "reproduced", "contradicted", "inconclusive", "too few seeds", "not measurable", "not run",
)  # fmt: skip


def collect(root: Path) -> tuple[list[dict], list[str]]:
    """The claim records of every table under ``root`` that has a ``results.json`` with
    them, and the names of the tables with claims that have none yet."""
    records, missing = [], []
    for name, spec in SPECS.items():
        if not spec.claims:
            continue
        path = root / name / "results.json"
        try:
            stored = json.loads(path.read_text())["claims"]
        except (OSError, KeyError, TypeError, json.JSONDecodeError):
            missing.append(name)
            continue
        records += [r for r in stored if isinstance(r, dict)]
    return records, missing


def collect_goals(root: Path) -> list[dict]:
    """The goal records of every spec with goals: from its ``results.json`` under ``root``,
    or, for a spec with none yet, each goal as not run."""
    records = []
    for name, spec in SPECS.items():
        if not getattr(spec, "goals", ()):
            continue
        try:
            stored = json.loads((root / name / "results.json").read_text())["goals"]
        except (OSError, KeyError, TypeError, json.JSONDecodeError):
            stored = goal_records(spec, {})
        records += [r for r in stored if isinstance(r, dict)]
    return records


def _evaluation_file(root: Path, task: str, policy: str, dynamics: object) -> dict | None:
    """What `tennis2d evaluate TASK ... --json` wrote for ``policy`` under ``dynamics`` (None:
    the training dynamics) to ``root/evaluation/<task>-<policy>[-<dynamics>].json``; None when
    there is no such file, it does not parse, or ``dynamics`` is not a set's name."""
    if dynamics is not None and not isinstance(dynamics, str):
        return None
    suffix = "" if dynamics is None else "-" + dynamics.replace(":", "-")
    try:
        figures = json.loads((root / "evaluation" / f"{task}-{policy}{suffix}.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return figures if isinstance(figures, dict) else None


def headline_table(root: str | Path) -> list[str]:
    """The README's headline table: per goal of the held-out specs, the privileged heuristic,
    the shipped agent's development figure (seed 0 of the learning study's row, on the
    episodes that study used: ``root/evaluation/<task>-shipped[-extrapolation].json``), the
    held-out IQM with its interval and verdict (``collect_goals``) and the figure to beat."""
    root = Path(root)
    notes: list[str] = []
    lines = ["| goal | metric | heuristic (privileged oracle) | shipped agent, development "
             "(n = 1) | held out: IQM [95 % CI] (n), verdict | the thesis's best row |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    for g in collect_goals(root):
        d = metric_digits(g["metric"])
        # the dynamics the held-out runs are scored under (their spec's), e.g. "extrapolation"
        spec = SPECS.get(g.get("table"))
        dynamics = ((spec.evaluation_dynamics if spec else None) or {}).get(g["evaluation"])
        cells = []
        for policy in ("heuristic", "shipped"):
            figures = _evaluation_file(root, g["group"], policy, dynamics) or {}
            value = figures.get(g["metric"])
            cells.append("–" if value is None else f"{value:.{d}f}")
        if g["iqm"] is None:
            held_out = "not run"
        else:
            held_out = f"{iqm_cell(g['iqm'], g['interval'], g['n'], d)}, {g['verdict']}"
        goal = SPECS[g["table"]].goal(g["goal"]) if g.get("table") in SPECS else None
        mark = ""
        if goal is not None and goal.note:
            notes.append(goal.note)
            mark = f" [{len(notes)}]"
        to_beat = f"{g['threshold']:.{d}f} ({g['source']})"
        lines.append(f"| {g['goal']}{mark} | {METRIC_NAMES[g['metric']]} | {cells[0]} | "
                     f"{cells[1]} | {held_out} | {to_beat} |")  # fmt: skip
    lines += ["", "Every row of ours plays `-v1`, our system; the thesis's figures were made in "
              "its author's (docs/thesis-preset.md: other physics, target, reward and episode "
              "end)."]  # fmt: skip
    lines += [f"[{i}] {note}." for i, note in enumerate(notes, start=1)]
    return lines


def _counts(records: list[dict]) -> str:
    counts = Counter(r["verdict"] for r in records)
    return ", ".join(f"{counts[v]} {v}" for v in VERDICTS if counts[v]) or "–"


def systems_table(records: list[dict]) -> list[str]:
    """Table 4.1's two claims (C1: RBF beats linear and polynomial; C2: Serve is easy) for each
    system they are read on — the thesis's DDPG at its published settings on ``-v1``, the
    author's DDPG on the thesis preset over all seeds and over its top 5 by validation, our
    agent on ``-v1`` — then every claim of the page by learner."""
    systems = (
        ("DDPG, published settings, `-v1`", "table-4.1", "thesis", False),
        ("the author's DDPG, thesis preset, all seeds", "table-4.1-thesis", "thesis", False),
        ("the same, its top 5 by validation (the thesis's protocol)", "table-4.1-thesis",
         "thesis", True),
        ("our agent (SAC), `-v1`", "table-4.1", "ours", False),
    )  # fmt: skip

    def pick(table: str, learner: str, top: bool, claim: str) -> list[dict]:
        return [r for r in records if r["table"] == table and r["learner"] == learner
                and r["claim"].removesuffix(" (top 5)").startswith(claim)
                and r["claim"].endswith(" (top 5)") == top]  # fmt: skip

    lines = ["| claim | " + " | ".join(s[0] for s in systems) + " |",
             "|---|" + "---|" * len(systems)]  # fmt: skip
    for text, claim in (("RBF beats linear and polynomial (C1)", "RBF beats"),
                        ("Serve is easy (C2)", "Serve is easy")):  # fmt: skip
        lines.append(f"| {text} | "
                     + " | ".join(_counts(pick(t, lr, top, claim)) for _, t, lr, top in systems)
                     + " |")  # fmt: skip
    for learner, name in (("thesis", "the thesis's DDPG (either system)"), ("ours", "our agent")):
        mine = [r for r in records if r["learner"] == learner]
        lines.append(f"| every claim of the page, {name} | {_counts(mine)} | | | |")
    return lines


def by_claim(records: list[dict], missing: Sequence[str] = ()) -> list[str]:
    """One line per thesis claim (a table's claim text): its comparisons' verdicts counted for
    each learner — the page's summary; the tables below have each comparison. The claims of
    the ``missing`` tables (no results yet) count as not run."""
    claims: dict[tuple[str, str], dict[str, Counter]] = {}
    for r in records:
        learners = claims.setdefault((r["table"], r["claim"]), {})
        learners.setdefault(r["learner"], Counter())[r["verdict"]] += 1
    for name in missing:
        for c in SPECS[name].claims:
            learners = claims.setdefault((name, c.text), {})
            learners.setdefault(c.learner, Counter())["not run"] += 1

    def cell(counts: Counter | None) -> str:
        if not counts:
            return "–"
        return ", ".join(f"{counts[v]} {v}" for v in VERDICTS if counts[v])

    lines = ["## By claim", "",
             "Each claim's comparisons (rows, tasks, evaluation sets), by verdict; – where the "
             "claim is not asked of that learner.", "",
             "| claim | table | thesis's learner | our agent |", "|---|---|---|---|"]  # fmt: skip
    for (table, text), learners in claims.items():
        title = SPECS[table].title.split(":")[0] if table in SPECS else table
        lines.append(f"| {text} | {title} | {cell(learners.get('thesis'))} | "
                     f"{cell(learners.get('ours'))} |")  # fmt: skip
    return lines


def error_rates(records: list[dict]) -> list[str]:
    """The rule's exact false-verdict rate at each (n, m) of ``records``, the expected number of
    false verdicts among them were nothing different anywhere, and Holm's correction over them
    (each record that survives it is marked ``holm``)."""
    decided = [r for r in records if r.get("p")
               and r["verdict"] in ("reproduced", "contradicted", "inconclusive")]  # fmt: skip
    pairs = Counter(tuple(r["n"]) for r in decided)
    expected = sum(false_verdict_rate(*pair) * count for pair, count in pairs.items())
    two_sided = [min(1.0, 2 * min(r["p"])) for r in decided]
    for r, survives in zip(decided, holm(two_sided), strict=True):
        r["holm"] = survives and r["verdict"] in ("reproduced", "contradicted")
    given = sum(r["verdict"] in ("reproduced", "contradicted") for r in decided)
    kept = sum(bool(r["holm"]) for r in decided)
    cells = ", ".join(f"{n} v {m}: {100 * false_verdict_rate(n, m):.1f} % ({c})"
                      for (n, m), c in sorted(pairs.items()))  # fmt: skip
    return [
        "**Its error rate.** Counted exactly at each seed count the comparisons below use "
        "(n v m: the rate of a verdict other than *inconclusive* when the rows do not differ; "
        "in brackets, how many comparisons): " + (cells or "none yet") + ".",
        "",
        f"**Many comparisons.** {len(decided)} comparisons can decide; were no row different "
        f"from any other, about {expected:.1f} of them would still say *reproduced* or "
        f"*contradicted* by chance; {given} of them say so. Holm's correction over all "
        f"{len(decided)} (two-sided p, family-wise 5 %) keeps {kept} of those {given}, marked "
        "*Holm ✓* below; the others are what one comparison says on its own.",
    ]


def write_verdicts(root: str | Path, out: str | Path | None = None, command: str = "") -> Path:
    """Write the verdicts page of the tables under ``root`` (default ``root/verdicts.md``)."""
    root = Path(root)
    out = Path(out) if out is not None else root / "verdicts.md"
    records, missing = collect(root)
    labels = {name: spec.labels for name, spec in SPECS.items()}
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
        *error_rates(records),
        "",
        "| learner | " + " | ".join(VERDICTS) + " |",
        "|---|" + "---|" * len(VERDICTS),
    ]
    for learner in ("thesis", "ours"):
        cells = [str(counts[(learner, v)]) for v in VERDICTS]
        lines.append(f"| {learner} | " + " | ".join(cells) + " |")
    goals = collect_goals(root)
    if goals:
        lines += ["", "## Our agents against the thesis's best rows (held out)", "",
                  "On seeds and evaluation episodes no other table uses (the `headline` specs; "
                  "what they still need to run: results/README.md). " + GOAL_RULE, "",
                  *goals_table(goals, labels)]  # fmt: skip
    lines += ["", *by_claim(records, missing)]
    for name in dict.fromkeys(r["table"] for r in records):
        title = SPECS[name].title.split(":")[0]
        link = (rel / name / "report.md").as_posix()
        lines += ["", f"## {title} ([report]({link}))", ""]
        lines += claims_table([r for r in records if r["table"] == name], labels)
    if missing:
        lines += ["", "Tables with claims but no `results.json` yet: "
                  + ", ".join(f"`{m}`" for m in missing) + "."]  # fmt: skip
    write_text_atomic(out, "\n".join(lines) + "\n")
    return out
