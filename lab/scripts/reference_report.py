"""The thesis author's code run as the reference, beside the thesis preset (results/author-
reference).

Reads every run of ``lab/scripts/author_reference.py`` (``<reference>/runs/*/result.json``) and
every finished run of the preset's Table 4.1 (``<preset>/runs/<task>-<reward>-seed*/``), and
writes ``<reference>/README.md`` and ``comparison.json``: per task and reward, both systems'
distributions over runs (median and quartiles of HR, NPR, SR and the best validation return),
each metric read by the verdicts' rule (the exact rank-sum test, two-sided at 0.05:
``rule.rank_test``; *not different* where neither side's one-sided p reaches 0.025) beside
P(preset > reference) and its interval, the top 5 of each system by best
validation return beside the thesis's figure, and a figure of best validation return against
SR. The replay check of the environments (``env-check.json``) is summarised too.

    .venv/bin/python lab/scripts/reference_report.py [--reference results/author-reference]
        [--preset results/table-4.1-thesis]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.files import atomic_path, write_json_atomic, write_text_atomic
from tennis2d_lab.experiments.rule import rank_test
from tennis2d_lab.experiments.specs import TABLE_4_1
from tennis2d_lab.experiments.statistics import improvement

METRICS = ("HR", "NPR", "SR", "best_validation")
REWARD_NAMES = {"rbf": "rbf", "linear": "linear", "poly": "polynomial"}  # the author's → ours


def reference_runs(root: Path) -> list[dict[str, Any]]:
    runs = []
    for path in sorted((root / "runs").glob("*/result.json")):
        r = json.loads(path.read_text())
        if not r.get("protocol", False):
            continue  # a smoke test of fewer episodes
        runs.append({"task": r["task"], "reward": REWARD_NAMES[r["reward"]], "seed": r["seed"],
                     "HR": r["HR"], "NPR": r["NPR"], "SR": r["SR"], "AR": r["AR"],
                     "best_validation": r["best_validation_return"]})  # fmt: skip
    return runs


def preset_runs(root: Path) -> list[dict[str, Any]]:
    runs = []
    for path in sorted((root / "runs").glob("*/result.json")):
        r = json.loads(path.read_text())
        task, reward = r["config"]["task"], r["config"]["reward"]
        e = r["evaluations"]["in"]
        runs.append({"task": task, "reward": reward, "seed": r["config"]["seed"],
                     "HR": e["HR"], "NPR": e["NPR"], "SR": e["SR"], "AR": e["AR"],
                     "best_validation": r["train"]["best_score"]})  # fmt: skip
    return runs


def _quartiles(values: list[float]) -> list[float]:
    return [float(v) for v in np.percentile(values, [25, 50, 75])]


def _top5(runs: list[dict[str, Any]]) -> dict[str, float]:
    top = sorted(runs, key=lambda r: -r["best_validation"])[:5]
    sr = [r["SR"] for r in top]
    return {"n": len(top), "SR_mean": float(np.mean(sr)),
            "SR_std": float(np.std(sr, ddof=1)) if len(sr) > 1 else None}  # fmt: skip


def compare(ref: list[dict[str, Any]], ours: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {"n_reference": len(ref), "n_preset": len(ours)}
    for m in METRICS:
        x, y = [r[m] for r in ours], [r[m] for r in ref]
        row: dict[str, Any] = {"reference": _quartiles(y) if y else None,
                               "preset": _quartiles(x) if x else None}  # fmt: skip
        if len(x) >= 2 and len(y) >= 2:
            p = improvement(x, y)
            row["P(preset > reference)"] = [p.probability, p.low, p.high]
            test = rank_test(x, y)
            row["rule"] = {"reproduced": "preset higher", "contradicted": "preset lower",
                           "inconclusive": "not different",
                           "too few seeds": "too few runs"}[test.verdict]  # fmt: skip
            row["p_two_sided"] = min(1.0, 2 * min(test.p_greater, test.p_less))
        out[m] = row
    out["top5_reference"] = _top5(ref) if ref else None
    out["top5_preset"] = _top5(ours) if ours else None
    return out


def _cell(q: list[float] | None, digits: int) -> str:
    return "–" if q is None else f"{q[1]:.{digits}f} [{q[0]:.{digits}f}, {q[2]:.{digits}f}]"


def _top5_cell(t: dict[str, Any] | None) -> str:
    if t is None:
        return "–"
    std = "–" if t["SR_std"] is None else f"{t['SR_std']:.1f}"
    return f"{t['SR_mean']:.1f} ({std}), n = {t['n']}"


def _figure(ref: list[dict], ours: list[dict], tasks: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tasks), figsize=(5 * len(tasks), 4), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        for runs, label, marker in ((ref, "the author's code", "o"), (ours, "preset", "x")):
            pts = [(r["best_validation"], r["SR"]) for r in runs if r["task"] == task]
            if pts:
                ax.scatter(*zip(*pts, strict=True), label=label, marker=marker)
        ax.set(title=task.capitalize(), xlabel="best validation return", ylabel="SR (%)")
        ax.legend()
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)


def _replay_lines(reference: Path) -> list[str]:
    """The replay check of the environments (``env-check.json``), as report lines."""
    check = reference / "env-check.json"
    if not check.exists():
        return []
    env = json.loads(check.read_text())
    lines = ["", "## The environments, replayed", "",
             f"`lab/scripts/author_env_check.py`: {env['episodes_per_task']} episodes per "
             f"task of the author's `tennis2d.py` (pymunk 6.2.1), {env['policy']}, "
             "each replayed in the preset from the same start with the same actions.",
             ""]  # fmt: skip
    for task in ("serve", "counter", "smash"):
        if task in env:
            e = env[task]
            lines.append(
                f"- {task}: {e['same_end']} of {env['episodes_per_task']} end alike "
                f"(decision and reward); positions within {e['drift_px_max']:.2g} px; "
                f"HR / NPR / SR {e['author']['HR']:.1f} / {e['author']['NPR']:.1f} / "
                f"{e['author']['SR']:.1f} (author) and {e['preset']['HR']:.1f} / "
                f"{e['preset']['NPR']:.1f} / {e['preset']['SR']:.1f} (preset)."
            )
    for task, what in (("rally", "random rackets"),
                       ("rally-long", "ball-tracking rackets, the wind switched")):  # fmt: skip
        if task not in env:
            continue
        e = env[task]
        length = (f", {e['decisions_mean']:.0f} decisions a rally on average (at most "
                  f"{e['decisions_max']}), {e['wind_changes']} wind changes"
                  if "decisions_mean" in e else "")  # fmt: skip
        lines.append(
            f"- {task} (`tennis2d_multi.py`, {what}): {e['same_end']} of "
            f"{env['episodes_per_task']} end alike (decision and rewards){length}; positions "
            f"within {e['drift_px_max']:.2g} px (median {e['drift_px_median']:.2g}); "
            f"counter-hits a rally {e['author']['average_hits']:.2f} (author) and "
            f"{e['preset']['average_hits']:.2f} (preset)."
        )
    return lines


def _learner_lines(reference: Path) -> list[str]:
    """The update-by-update check of the learner (``learner-check.json``), as report lines."""
    learner = reference / "learner-check.json"
    if not learner.exists():
        return []
    lc = json.loads(learner.read_text())
    # (the JSON's keys are sorted as strings)
    updates = sorted(lc["thesis_ddpg"]["distance"], key=int)
    rows = {"`thesis_ddpg`": lc["thesis_ddpg"],
            "the author's, rows reversed": lc["author_against_itself_rows_reversed"],
            **{f"ours, {k}": v for k, v in lc["variants"].items()}}  # fmt: skip
    lines = ["", "## The learner, update by update", "",
             "`lab/scripts/author_learner_check.py`: the author's `optimize_model` and "
             "`thesis_ddpg`'s update from the same weights on the same batches; the largest "
             "parameter difference over the largest parameter after each listed update. "
             "*the author's, rows reversed*: the author's learner against itself, each "
             "batch's rows in reverse order (float summation order alone).", "",
             "| after update | " + " | ".join(updates) + " |",
             "|---|" + "---|" * len(updates)]  # fmt: skip
    for name, row in rows.items():
        cells = " | ".join(f"{row['distance'][u]:.1e}" for u in updates)
        lines.append(f"| {name} | {cells} |")
    lines += ["", "Explored actions, the same normal draws: largest difference "
             f"{lc['noise_max_action_difference']:.1e}."]  # fmt: skip
    return lines


def write(reference: Path, preset: Path) -> Path:
    ref_all, ours_all = reference_runs(reference), preset_runs(preset)
    keys = sorted({(r["task"], r["reward"]) for r in ref_all + ours_all})
    table = {f"{t}/{w}": compare([r for r in ref_all if (r["task"], r["reward"]) == (t, w)],
                                 [r for r in ours_all if (r["task"], r["reward"]) == (t, w)])
             for t, w in keys}  # fmt: skip
    lines = [
        "# The thesis author's code, run here, beside the thesis preset",
        "",
        "Written by `.venv/bin/python lab/scripts/reference_report.py` from "
        f"`{reference}/runs/*/result.json` (the author's code: `lab/scripts/author_reference.py`) "
        f"and `{preset}/runs/*/result.json` (`tennis2d reproduce table-4.1-thesis --profile "
        "full`). Each system's runs: median [first, third quartile] of its 1,000-episode HR / "
        "NPR / SR (%) and of its best validation return (the author's ranking of runs). *rule*: "
        "the verdicts' exact rank-sum test, two-sided at 0.05 (`rule.rank_test`), and its p; "
        "P(a preset run > a reference run) with its 95 % bootstrap interval, how far apart the "
        "two are. A reference run is "
        "one draw: the author's code seeds numpy and torch, not `random`, so its seed fixes no "
        "run; ours seeds `random` too (each run records its seed and changes).",
        "",
        "| task, reward | metric | reference (n) | preset (n) | P(preset > reference) [95 %] "
        "| rule | p (two-sided) |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, c in table.items():
        for m in METRICS:
            row, digits = c[m], 3 if m == "best_validation" else 1
            p = row.get("P(preset > reference)")
            pcell = "–" if p is None else f"{p[0]:.2f} [{p[1]:.2f}, {p[2]:.2f}]"
            mw = row.get("p_two_sided")
            lines.append(
                f"| {key} | {m} | {_cell(row['reference'], digits)} ({c['n_reference']}) | "
                f"{_cell(row['preset'], digits)} ({c['n_preset']}) | {pcell} | "
                f"{row.get('rule', '–')} | {'–' if mw is None else f'{mw:.2f}'} |"
            )
    lines += ["", "## The top 5 by best validation return (the author's protocol)", "",
              "| task, reward | reference: SR of its top 5 | preset: SR of its top 5 | thesis |",
              "|---|---|---|---|"]  # fmt: skip
    for key, c in table.items():
        task, reward = key.split("/")
        thesis = TABLE_4_1.thesis.get(task, {}).get(reward, {}).get("SR")
        cells = [_top5_cell(c[side]) for side in ("top5_reference", "top5_preset")]
        th = "–" if thesis is None else f"{thesis[0]:.1f} ({thesis[1]:.1f})"
        lines.append(f"| {key} | {cells[0]} | {cells[1]} | {th} |")
    lines += _replay_lines(reference) + _learner_lines(reference)
    tasks = sorted({t for t, _ in keys})
    if tasks:
        _figure(ref_all, ours_all, tasks, reference / "validation-vs-sr.png")
        lines += ["", "![best validation return against SR](validation-vs-sr.png)"]
    write_json_atomic(reference / "comparison.json", table)
    path = reference / "README.md"
    write_text_atomic(path, "\n".join(lines) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--reference", type=Path, default=Path("results/author-reference"))
    parser.add_argument("--preset", type=Path, default=Path("results/table-4.1-thesis"))
    ns = parser.parse_args(argv)
    print(f"wrote {write(ns.reference, ns.preset)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
