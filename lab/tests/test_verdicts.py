"""The verdicts page gathers the claims each report stored, counts them and links the reports."""

from __future__ import annotations

import json

from tennis2d_lab.experiments.verdicts import write_verdicts


def _record(verdict: str, learner: str = "thesis") -> dict:
    return {"table": "table-4.1", "claim": "RBF beats linear", "group": "counter",
            "better": "rbf", "worse": "linear", "metric": "SR", "evaluation": "in",
            "learner": learner, "no_worse": False, "thesis": [37.0, 20.3],
            "ours": [12.4, 8.0], "n": [5, 3], "improvement": [0.8, 0.55, 1.0],
            "p": [0.018, 0.99], "verdict": verdict}  # fmt: skip


def test_the_page_counts_each_learners_verdicts_links_reports_and_lists_what_is_missing(tmp_path):
    (tmp_path / "table-4.1").mkdir()
    records = [_record("reproduced"), _record("inconclusive"), _record("not run", "ours")]
    (tmp_path / "table-4.1" / "results.json").write_text(json.dumps({"claims": records}))
    (tmp_path / "table-7.1").mkdir()
    (tmp_path / "table-7.1" / "results.json").write_text("{broken")  # read as missing
    text = write_verdicts(tmp_path).read_text()
    assert "| thesis | 1 | 0 | 1 | 0 | 0 | 0 |" in text
    assert "| ours | 0 | 0 | 0 | 0 | 0 | 1 |" in text
    # the rule's exact error rate at the seed counts used, and the page's multiplicity
    assert "5 v 3: 3.6 % (2)" in text and "about 0.1 of them would still say" in text
    assert "1 of them say so" in text
    assert "Holm's correction over all 2" in text
    assert "## Table 4.1 ([report](table-4.1/report.md))" in text
    assert (
        "| RBF beats linear: RBF vs Linear, Counter | thesis | SR (in-distribution) | "
        "37.0 vs 20.3 | 12.4 vs 8.0 (n = 5, 3) | 0.80 [0.55, 1.00] | 0.018 | reproduced |"
    ) in text
    missing = next(line for line in text.splitlines() if line.startswith("Tables with claims"))
    assert "`table-7.1`" in missing and "`table-5.1`" in missing and "`table-4.1`" not in missing
    # every claim is read by the rule: Table 6.1's t-SNE claim too, with no results yet
    assert (
        "| L2CDM's z separates the parameters better than the vanilla DM's | Table 6.1 | "
        "2 not run | – |"
    ) in text
    # the summary: one line per claim, its comparisons counted per learner; a table with no
    # results counts its claims as not run
    assert "| RBF beats linear | Table 4.1 | 1 reproduced, 1 inconclusive | 1 not run |" in text
    assert "| half-episode beats single-step | Table 5.1 | 2 not run | 2 not run |" in text


def test_goals_are_read_on_the_shipped_row_by_its_iqm_interval_and_listed_until_run(tmp_path):
    from dataclasses import replace

    import pytest

    from tennis2d_lab.experiments.goals import goal_records
    from tennis2d_lab.experiments.reports import write_rl_report
    from tennis2d_lab.experiments.specs import SPECS
    from tennis2d_lab.experiments.table_spec import Goal

    # Serve's goal reads the calibrated row, not the plain one (which scores higher here)
    headline = SPECS["headline"]
    results = {}
    seeds = [(90.1, 99.0), (91.0, 99.5), (90.5, 99.2), (89.9, 99.1), (90.6, 99.4)]
    for seed, (gp, plain) in enumerate(seeds, start=5):
        for row, sr in (("sac-ours-gp", gp), ("sac-ours", plain)):
            results[f"serve-{row}-seed{seed}"] = {
                "group": "serve", "row": row, "seed": seed,
                "evaluations": {"in": {"SR": sr}, "out": {"SR": sr}}}  # fmt: skip
    (serve, *others) = goal_records(headline, results)
    assert serve["row"] == "sac-ours-gp" and serve["n"] == 5
    assert serve["verdict"] == "short" and 90.1 <= serve["iqm"] <= 91.0
    assert serve["p"][1] < 0.025  # below the thesis's 95.5 (1.4) by Welch's test
    assert serve["short_by"] == 95.5 - serve["iqm"]
    assert [r["verdict"] for r in others] == ["not run"] * 3  # no Counter or Smash runs
    # The report writes them (its section and results.json), the page reads them from there;
    # a held-out spec without results lists its goals as not run.
    profile = {"seeds": 5, "episodes": 1, "eval_every": 1, "eval_episodes": 1,
               "final_eval_episodes": 1, "first_seed": 5, "final_eval_seed": 7_000_000}  # fmt: skip
    for r in results.values():
        r |= {"id": f"{r['group']}-{r['row']}-seed{r['seed']}", "train": {}, "periodic": []}
    report = write_rl_report(headline, tmp_path / "headline", "full", profile, [], results, {},
                             "cmd").read_text()  # fmt: skip
    assert "## Goals: the thesis's best rows to beat" in report and "| short |" in report
    assert "(held out: no other RL table of `-v1` trains these seeds" in report
    stored = json.loads((tmp_path / "headline" / "results.json").read_text())["goals"]
    assert stored == json.loads(json.dumps([serve, *others]))
    text = write_verdicts(tmp_path).read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("| Serve |"))
    assert "95.5 (1.4), Table 4.1, DDPG + RBF" in line and "(n = 5)" in line
    assert line.endswith(f"| {serve['short_by']:.1f} | short |")
    rally = next(ln for ln in text.splitlines() if ln.startswith("| Rally, in distribution |"))
    assert rally.endswith("| – (n = 0) | – | not run |") and "76.30 (93.60)" in rally
    with pytest.raises(ValueError, match="goal 'x' names a group or row it does not have"):
        replace(headline, goals=[Goal("x", "serve", "sac", "SR", "in", 1.0, "-")])


def test_the_headline_table_reads_each_figure_from_its_file(tmp_path):
    from tennis2d_lab.experiments.verdicts import headline_table

    evaluation = tmp_path / "evaluation"
    evaluation.mkdir()
    figures = {"serve-heuristic": {"SR": 97.3}, "serve-shipped": {"SR": 98.24},
               "counter-shipped-extrapolation": {"NPR": 88.06},
               "rally-shipped": {"average_hits": 78.281},
               "smash-shipped": {"SR": 48.2}}  # fmt: skip
    for name, value in figures.items():
        (evaluation / f"{name}.json").write_text(json.dumps({"episodes": 1000, **value}))
    (evaluation / "counter-heuristic.json").write_text("{not json")  # unreadable: a dash
    goal = {"table": "headline", "goal": "Serve", "group": "serve", "row": "sac-ours-gp",
            "metric": "SR", "evaluation": "in", "threshold": 95.5, "source": "Table 4.1",
            "n": 5, "iqm": 96.04, "interval": [95.61, 96.5], "short_by": 0.0,
            "verdict": "met"}  # fmt: skip
    (tmp_path / "headline").mkdir()
    (tmp_path / "headline" / "results.json").write_text(json.dumps({"goals": [goal]}))
    lines = headline_table(tmp_path)
    assert lines[2] == ("| Serve | SR | 97.3 | 98.2 | 96.0 [95.6, 96.5] (n = 5), met | "
                        "95.5 (Table 4.1) |")  # fmt: skip
    # the header, Serve, headline-rally's goal from its spec (not run), and the footnotes
    assert len(lines) == 7 and lines[5].startswith("Every row of ours plays `-v1`")
    assert lines[3].startswith("| Rally, in distribution [1] | Average Hits | – | 78.28 |")
    assert lines[6].startswith("[1] ours acts once per return")
    # the in-distribution Smash figure is not the out-of-distribution goal's
    goal2 = {**goal, "goal": "Smash, out", "group": "smash", "evaluation": "out", "iqm": None,
             "verdict": "not run"}  # fmt: skip
    (tmp_path / "headline" / "results.json").write_text(json.dumps({"goals": [goal2]}))
    assert headline_table(tmp_path)[2].startswith("| Smash, out | SR | – | – | not run |")
    # one seed: its IQM without the bootstrap's degenerate interval, and inconclusive
    one = {**goal, "n": 1, "iqm": 96.0, "interval": [96.0, 96.0], "verdict": "inconclusive"}
    (tmp_path / "headline" / "results.json").write_text(json.dumps({"goals": [one]}))
    assert "| 96.0 (n = 1: no interval), inconclusive |" in headline_table(tmp_path)[2]


def test_every_committed_report_equals_its_rebuild_from_the_committed_runs():
    # Each report under results/ rebuilt (report-only, the runs linked, no figure drawn) from
    # its committed runs must say exactly what the committed report says.
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "rebuild_reports.py"
    spec = importlib.util.spec_from_file_location("rebuild_reports", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    root = Path(__file__).resolve().parents[2] / "results"
    assert len(module.committed_reports(root)) >= 12
    assert module.check(root) == []
