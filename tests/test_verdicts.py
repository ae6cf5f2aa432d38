"""The verdicts page gathers the claims each report stored, counts them and links the reports."""

from __future__ import annotations

import json

from tennis2d.experiments.verdicts import write_verdicts


def _record(verdict: str, learner: str = "thesis") -> dict:
    return {"table": "table-4.1", "claim": "RBF beats linear", "group": "counter",
            "better": "rbf", "worse": "linear", "metric": "SR", "evaluation": "in",
            "learner": learner, "no_worse": False, "thesis": [37.0, 20.3],
            "ours": [12.4, 8.0], "n": [5, 3], "improvement": [0.8, 0.55, 1.0],
            "verdict": verdict}  # fmt: skip


def test_the_page_counts_each_learners_verdicts_links_reports_and_lists_what_is_missing(tmp_path):
    (tmp_path / "table-4.1").mkdir()
    records = [_record("reproduced"), _record("inconclusive"), _record("not run", "ours")]
    (tmp_path / "table-4.1" / "results.json").write_text(json.dumps({"claims": records}))
    (tmp_path / "table-7.1").mkdir()
    (tmp_path / "table-7.1" / "results.json").write_text("{broken")  # read as missing
    text = write_verdicts(tmp_path).read_text()
    assert "| thesis | 1 | 0 | 1 | 0 |" in text and "| ours | 0 | 0 | 0 | 1 |" in text
    assert "## Table 4.1 ([report](table-4.1/report.md))" in text
    assert (
        "| RBF beats linear: RBF vs Linear, Counter | thesis | SR (in-distribution) | "
        "37.0 vs 20.3 | 12.4 vs 8.0 (n = 5, 3) | 0.80 [0.55, 1.00] | reproduced |"
    ) in text
    missing = next(line for line in text.splitlines() if line.startswith("Tables with claims"))
    assert "`table-7.1`" in missing and "`table-5.1`" in missing and "table-4.1" not in missing
    # every claim is read by the rule: Table 6.1's t-SNE claim too, with no results yet
    assert (
        "| L2CDM's z separates the parameters better than the vanilla DM's | Table 6.1 | "
        "2 not run | – |"
    ) in text
    # the summary: one line per claim, its comparisons counted per learner; a table with no
    # results counts its claims as not run
    assert "| RBF beats linear | Table 4.1 | 1 reproduced, 1 inconclusive | 1 not run |" in text
    assert "| half-episode beats single-step | Table 5.1 | 2 not run | 2 not run |" in text
