"""The reports of the RL tables: cells over seeds, claims, goals, curves, instruments, compute."""

import json
from dataclasses import replace

import numpy as np
import pytest

from tennis2d.metrics import (
    summarize_rally,
)
from tennis2d_lab.experiments import rl
from tennis2d_lab.experiments.curves import stability
from tennis2d_lab.experiments.reports import write_rl_report
from tennis2d_lab.experiments.run_values import run_metric
from tennis2d_lab.experiments.table_spec import RLTable

# The reports these tests write read their statistics with fewer bootstrap resamples.
pytestmark = pytest.mark.usefixtures("few_resamples")


def _table(**parts) -> RLTable:
    """A one-table spec for a report test: name and title "t", nothing fixed."""
    return RLTable(name="t", title="t", fixed={}, **parts)


def test_a_rally_summary_and_a_one_seed_report_row_carry_the_interval(tmp_path):
    records = [{"hits": h, "returns": {"agent": float(h)}, "length": h, "outcome": "out"}
               for h in (1, 5, 2, 30, 8, 3)]  # fmt: skip
    m = summarize_rally(records)
    lo, hi = m["average_hits_interval"]
    assert m["average_hits"] == pytest.approx(49 / 6) and lo < m["average_hits"] < hi
    spec = _table(**{"protocol": "rally", "groups": {"rally": {}},
            "rows": {"sac": {}, "ddpg": {}}, "labels": {"sac": "SAC", "ddpg": "DDPG"},
            "evaluations": ["in"], "metrics": ["average_hits"]})  # fmt: skip
    results = {
        "r0": {"id": "r0", "group": "rally", "row": "sac", "seed": 0, "train": {},
               "evaluations": {"in": {"average_hits": 8.17, "average_hits_interval": [lo, hi]}}},
        **{f"d{seed}": {"id": f"d{seed}", "group": "rally", "row": "ddpg", "seed": seed,
                        "train": {}, "evaluations": {"in": {"average_hits": 2.0 + seed,
                                                            "average_hits_interval": [1, 9]}}}
           for seed in (0, 1)},
    }  # fmt: skip
    profile = {"seeds": 2, "episodes": 1, "eval_every": 1, "eval_episodes": 1,
               "final_eval_episodes": 6}  # fmt: skip
    text = write_rl_report(spec, tmp_path, "full", profile, [], results, {}, "cmd").read_text()
    assert f"| SAC (ours, n=1) | 8.17 [{lo:.2f}, {hi:.2f}] |" in text
    assert "| DDPG (ours, n=2) | 2.50 (0.71) |" in text  # seeds: their spread (ddof 1)


def test_selection_by_sr_breaks_ties_by_ar_and_never_trades_a_success_for_it():
    a = {"SR": 10.0, "AR": 0.2}
    b = {"SR": 10.0, "AR": 0.9}
    c = {"SR": 12.0, "AR": 0.0}
    assert rl.selection_score(b, "SR") > rl.selection_score(a, "SR")
    assert rl.selection_score(c, "SR") > rl.selection_score(b, "SR")
    assert rl.selection_score(a, "AR") == 0.2


def test_run_config_refuses_bad_selection_scale_and_version():
    with pytest.raises(ValueError, match="select_by"):
        rl.resolve({"task": "serve", "select_by": "average_hits"})
    with pytest.raises(ValueError, match="select_by"):
        rl.resolve({"task": "rally", "select_by": "SR"})
    with pytest.raises(ValueError, match="distance_scale"):
        rl.resolve({"task": "serve", "distance_scale": 0})
    with pytest.raises(ValueError, match="env_version"):
        rl.resolve({"task": "serve", "env_version": 0})
    assert rl.resolve({"task": "rally"}).evaluation.select_by == "average_hits"


def test_stability_is_the_sr_spread_over_the_last_250_episodes():
    periodic = [{"episode": float(e), "SR": sr} for e, sr in
                [(0, 99.0), (700, 99.0), (750, 10.0), (800, 20.0), (1000, 30.0)]]  # fmt: skip
    run = {"periodic": periodic, "evaluations": {"in": {"landing_error": {"median": 7.5}}}}
    assert stability(run) == pytest.approx(float(np.std([10.0, 20.0, 30.0])))
    assert run_metric("median_error", run, "in") == 7.5
    assert stability({"periodic": []}) is None


def test_the_collapse_check_counts_the_seeds_above_random_and_reads_the_critics(tmp_path):
    spec = _table(**{"protocol": "single", "groups": {"serve": {}},
            "rows": {"ddpg": {}}, "labels": {"ddpg": "ddpg"}, "evaluations": ["in"],
            "metrics": ["AR"],
            "collapse_check": {"reference_ar": {"serve": 0.1}, "margin": 0.3,
                                                 "source": "random"}})  # fmt: skip
    results = {}
    for seed, ar in enumerate([0.9, 0.35, 0.5]):
        run_id = f"serve-ddpg-seed{seed}"
        results[run_id] = {"id": run_id, "group": "serve", "row": "ddpg", "seed": seed,
                           "config": {"algo": "ddpg"}, "evaluations": {"in": {"AR": ar}},
                           "train": {}}  # fmt: skip
        run_dir = tmp_path / "runs" / run_id
        run_dir.mkdir(parents=True)
        lines = ["episode,length,return,noise_scale,critic_loss,actor_loss"]
        # 150 episodes; the last 100 read: Q = 1.5 + seed, return 0.25.
        lines += [f"{i},20,0.25,1.0,0.01,{-(0.2 if i < 50 else 1.5 + seed)}" for i in range(150)]
        (run_dir / "episodes.csv").write_text("\n".join(lines) + "\n")
    profile = {"seeds": 3, "episodes": 150, "eval_every": 50, "eval_episodes": 10,
               "final_eval_episodes": 10}  # fmt: skip
    path = write_rl_report(spec, tmp_path, "full", profile, [], results, {}, "cmd")
    text = path.read_text()
    row = next(line for line in text.splitlines() if line.startswith("| serve | ddpg |"))
    # Threshold 0.4: seeds 0 and 2 are above it, seed 1 (0.35) is not.
    assert row == "| serve | ddpg | 0.40 | 2 of 3 | 0.35 (1) | 1.50 – 3.50 | 0.25 – 0.25 |"


def test_the_report_averages_sr_by_target_band_over_the_seeds_that_have_it(tmp_path):
    spec = _table(**{"protocol": "single", "groups": {"serve": {}},
            "rows": {"sac": {}}, "labels": {"sac": "SAC"}, "evaluations": ["in"],
            "metrics": ["SR"]})  # fmt: skip
    band = {"episodes": 10, "median_error": 5.0, "bias": 1.0}
    results = {
        f"r{seed}": {"id": f"r{seed}", "group": "serve", "row": "sac", "seed": seed, "train": {},
                     "evaluations": {"in": {"SR": 50.0, "by_target": by_target}}}
        for seed, by_target in enumerate([
            {"400-500": {**band, "SR": 40.0}, "700-800": {**band, "SR": 90.0}},
            {"400-500": {**band, "SR": 60.0}},
            None,  # evaluated before by_target existed: left out, not counted as 0
        ])
    }  # fmt: skip
    profile = {"seeds": 3, "episodes": 1, "eval_every": 1, "eval_episodes": 1,
               "final_eval_episodes": 1}  # fmt: skip
    text = write_rl_report(spec, tmp_path, "full", profile, [], results, {}, "cmd").read_text()
    assert "| method | n | 400-500 | 700-800 |" in text
    assert "| SAC | 2 | 50.0 | 90.0 |" in text


def test_the_report_reads_when_a_treated_row_first_reaches_its_baselines_final_sr(tmp_path):
    spec = _table(**{"protocol": "single", "groups": {"serve": {}},
            "rows": {"plain": {}, "relabel": {}}, "labels": {"plain": "P", "relabel": "R"},
            "evaluations": ["in"], "metrics": ["SR"],
            "sample_efficiency": {"relabel": "plain"}})  # fmt: skip

    def run(row: str, seed: int, final_sr: float, best: int, curve: list[float]) -> dict:
        periodic = [{"episode": 50.0 * i, "SR": sr} for i, sr in enumerate(curve)]
        return {"id": f"serve-{row}-seed{seed}", "group": "serve", "row": row, "seed": seed,
                "train": {"best_episode": best}, "periodic": periodic,
                "evaluations": {"in": {"SR": final_sr}}}  # fmt: skip

    results = {r["id"]: r for r in [
        run("plain", 0, 40.0, 400, [0, 10, 20, 30, 35, 38, 41, 39, 40]),
        run("relabel", 0, 60.0, 300, [0, 20, 45, 50, 60, 55, 58, 60, 61]),  # 40 at 100
        run("plain", 1, 50.0, 200, [0, 30, 50, 45, 50]),
        run("relabel", 1, 55.0, 150, [0, 10, 30, 52, 55]),  # 50 at 150: more than half of 200
        run("plain", 2, 70.0, 100, [0, 70]),
        run("relabel", 2, 65.0, 100, [0, 60, 65]),  # never reaches 70
        run("relabel", 3, 65.0, 100, [0, 60, 65]),  # no baseline of seed 3: left out
    ]}  # fmt: skip
    profile = {"seeds": 4, "episodes": 400, "eval_every": 50, "eval_episodes": 10,
               "final_eval_episodes": 10}  # fmt: skip
    text = write_rl_report(spec, tmp_path, "full", profile, [], results, {}, "cmd").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| serve | R / P |")]
    assert rows == [
        "| serve | R / P | 0 | 40.0 | 400 | 100 | ✓ | 60.0 |",
        "| serve | R / P | 1 | 50.0 | 200 | 150 | ✗ | 55.0 |",
        "| serve | R / P | 2 | 70.0 | 100 | never | – | 65.0 |",
    ]
    with pytest.raises(ValueError, match="sample_efficiency 'relabled' -> 'plain' names a row"):
        replace(spec, sample_efficiency={"relabled": "plain"})


def test_a_report_shows_the_studys_notes_its_ranges_and_the_late_instruments(tmp_path):
    spec = _table(**{"protocol": "single", "groups": {"serve": {}},
            "rows": {"a": {}}, "labels": {"a": "A"}, "evaluations": ["in"],
            "metrics": ["SR", "q_overestimate_late", "saturated_late"],
            "notes": "notes.md"})  # fmt: skip
    periodic = [{"episode": e, "SR": 10.0, "q_overestimate": q, "saturated": 0.1}
                for e, q in ((0, 5.0), (700, 1.0), (900, 2.0), (1000, 3.0))]  # fmt: skip
    results = {"r": {"id": "r", "group": "serve", "row": "a", "seed": 100, "train": {},
                     "evaluations": {"in": {"SR": 12.0}}, "periodic": periodic}}  # fmt: skip
    profile = {"seeds": 2, "first_seed": 100, "episodes": 1000, "eval_every": 50,
               "eval_episodes": 100, "final_eval_episodes": 1000,
               "final_eval_seed": 3_000_000}  # fmt: skip
    (tmp_path / "notes.md").write_text("## Diagnosis\n\nThe critic overestimates.\n")
    text = write_rl_report(spec, tmp_path, "full", profile, [], results, {}, "cmd").read_text()
    assert "## Diagnosis\n\nThe critic overestimates." in text
    assert "Training seeds 100–101" in text and "3,000,000–3,000,999" in text
    # late means: the evaluations of the last 250 episodes (700 is before 750): (2 + 3) / 2
    assert "| A (ours, n=1) | 12.0 | 2.50 | 0.10 |" in text


def test_a_report_gives_each_row_over_seeds_and_reads_each_claim_by_its_improvement(tmp_path):
    from tennis2d_lab.experiments.table_spec import Claim

    spec = _table(**{"protocol": "single", "groups": {"counter": {}},
            "rows": {"rbf": {}, "linear": {}, "poly": {}}, "evaluations": ["in"],
            "labels": {"rbf": "RBF", "linear": "Linear", "poly": "Poly"}, "metrics": ["SR"],
            "thesis": {"counter": {"rbf": {"SR": (37.0, 7.1)}, "linear": {"SR": (20.3, 13.0)}}},
            "claims": [Claim("RBF beats linear", "counter", "rbf", "linear"),
                       Claim("RBF beats poly", "counter", "rbf", "poly"),
                       Claim("linear no worse than RBF", "counter", "linear", "rbf",
                             no_worse=True)]})  # fmt: skip
    sr = {"rbf": [30.0, 35.0, 40.0, 45.0], "linear": [10.0, 12.0, 20.0, 14.0], "poly": [33.0]}
    results = {
        f"counter-{row}-seed{i}": {"id": f"counter-{row}-seed{i}", "group": "counter",
                                   "row": row, "seed": i, "train": {},
                                   "evaluations": {"in": {"SR": v}}}
        for row, values in sr.items() for i, v in enumerate(values)
    }  # fmt: skip
    profile = {"seeds": 4, "episodes": 1, "eval_every": 1, "eval_episodes": 1,
               "final_eval_episodes": 1}  # fmt: skip
    text = write_rl_report(spec, tmp_path, "full", profile, [], results, {}, "cmd").read_text()
    rbf = next(line for line in text.splitlines() if line.startswith("| counter: RBF |"))
    cells = rbf.split(" | ")
    assert cells[1:3] == ["4", "37.5 (6.5)"]  # n, mean (std, ddof 1)
    low, high = (float(v) for v in cells[3].split("[")[1].rstrip("] |").split(", "))
    assert 30.0 <= low <= 37.5 <= high <= 45.0
    assert "| counter: Poly | 1 | 33.0 | 33.0 (n = 1) |" in text
    claims = {line.split(":")[0].lstrip("| "): line for line in text.splitlines()
              if line.startswith(("| RBF beats", "| linear no worse"))}  # fmt: skip
    # 4 against 4, fully apart: the exact rank test's p is 1 / C(8, 4) = 1/70
    assert claims["RBF beats linear"].endswith(
        "| 37.0 vs 20.3 | 37.5 vs 14.0 (n = 4, 4) | 1.00 [1.00, 1.00] | 0.014 | reproduced |"
    )
    # one seed against four can never decide (1 / C(5, 1) = 0.2)
    assert claims["RBF beats poly"].endswith(
        "| 0.75 (no interval: n = 1) | 0.400 | too few seeds |"
    )
    assert claims["linear no worse than RBF"].endswith("| 1.000 | contradicted |")
    stored = json.loads((tmp_path / "results.json").read_text())["claims"]
    assert [c["verdict"] for c in stored] == ["reproduced", "too few seeds", "contradicted"]
    assert stored[0]["n"] == [4, 4] and stored[0]["thesis"] == [37.0, 20.3]


def test_a_claim_may_compare_two_tasks_and_a_lower_is_better_metric_reads_lower_as_better(
    tmp_path,
):
    from tennis2d_lab.experiments.table_spec import Claim

    spec = _table(**{"protocol": "single", "groups": {"serve": {}, "counter": {}},
            "rows": {"rbf": {}}, "evaluations": ["in"], "labels": {"rbf": "RBF",
            "serve": "Serve", "counter": "Counter"}, "metrics": ["SR", "median_error"],
            "thesis": {"serve": {"rbf": {"SR": (95.5, 1.4)}},
                       "counter": {"rbf": {"SR": (37.0, 7.1)}}},
            "claims": [Claim("Serve is easy", "serve", "rbf", "rbf", worse_group="counter"),
                       Claim("Serve lands closer", "serve", "rbf", "rbf", "median_error",
                             worse_group="counter")]})  # fmt: skip
    numbers = {
        "serve": ([90.0, 92.0, 95.0, 92.0], [10.0, 12.0, 9.0, 10.0]),
        "counter": ([30.0, 40.0, 35.0, 35.0], [80.0, 90.0, 70.0, 80.0]),
    }
    results = {
        f"{g}-rbf-seed{i}": {"id": f"{g}-rbf-seed{i}", "group": g, "row": "rbf", "seed": i,
                             "train": {}, "evaluations": {"in": {
                                 "SR": sr[i], "landing_error": {"median": err[i]}}}}
        for g, (sr, err) in numbers.items() for i in range(4)
    }  # fmt: skip
    profile = {"seeds": 4, "episodes": 1, "eval_every": 1, "eval_episodes": 1,
               "final_eval_episodes": 1}  # fmt: skip
    text = write_rl_report(spec, tmp_path, "full", profile, [], results, {}, "cmd").read_text()
    assert (
        "| Serve is easy: RBF vs RBF, Serve vs Counter | thesis | SR (in-distribution) | "
        "95.5 vs 37.0 | 92.2 vs 35.0 (n = 4, 4) | 1.00 [1.00, 1.00] | 0.014 | reproduced |"
    ) in text
    # Serve's errors are the lower: "lands closer" holds, not its opposite
    closer = next(line for line in text.splitlines() if line.startswith("| Serve lands"))
    assert closer.endswith("| 10.2 vs 80.0 (n = 4, 4) | 1.00 [1.00, 1.00] | 0.014 | reproduced |")
    with pytest.raises(ValueError, match="names a group or row it does not have"):
        replace(spec, claims=[Claim("x", "serve", "rbf", "rbf", worse_group="smash")])


def test_episodes_to_plateau_times_the_smoothed_curve_to_nine_tenths_of_its_rise():
    from tennis2d_lab.experiments.curves import PLATEAU_WINDOW, episodes_to_plateau

    assert PLATEAU_WINDOW == 5
    sr = [0, 0, 10, 40, 60, 60, 60, 60, 60, 60]
    run = {"periodic": [{"episode": 50.0 * i, "SR": v} for i, v in enumerate(sr)]}
    # trailing means: ..., 22 (i = 4), 34 (5), 46 (6), 56 (7), 60 (8): peak 60, 90 % is 54
    assert episodes_to_plateau(run) == 350.0  # i = 7
    flat = {"periodic": [{"episode": 50.0 * i, "SR": 0.0} for i in range(5)]}
    assert episodes_to_plateau(flat) is None  # nothing learned: no plateau to time
    # still rising at the end of its budget: cut off, not timed (its 90 % comes after 80 % of it)
    rally = {"periodic": [{"episode": 100.0 * i, "average_hits": float(i)} for i in range(3)]}
    assert episodes_to_plateau(rally) is None
    held = {"periodic": [{"episode": 100.0 * i, "average_hits": float(min(i, 2))}
                         for i in range(11)]}  # fmt: skip
    assert episodes_to_plateau(held) == 500.0  # trailing means reach 1.8 at i = 5
    assert episodes_to_plateau({"periodic": []}) is None
    # the rise from the first evaluation, not the peak: an untrained rally player returning the
    # ball once is not "90 % of the way" to a learnt 1.08 at episode 0 (1.0 >= 0.9 * 1.08).
    # Trailing means 1.0, 0.8, 0.87, 0.925, 0.96, 0.98, 1.08, 1.1, ...: the rise is 0.1, 90 %
    # of it (1.09) reached at i = 7, within 80 % of the 900 episodes.
    dips = [1.0, 0.6, 1.0, 1.1, 1.1, 1.1, 1.1, 1.1, 1.1, 1.1]
    rally = {"periodic": [{"episode": 100.0 * i, "average_hits": v} for i, v in enumerate(dips)]}
    assert episodes_to_plateau(rally) == 700.0
    never = [1.0, 0.5, 0.8, 0.9, 1.0]  # never above its start: nothing to time
    assert episodes_to_plateau({"periodic": [{"episode": i, "SR": v} for i, v in enumerate(never)]
                                }) is None  # fmt: skip


def test_table_6_1s_claims_read_the_lower_rmse_as_better():
    from tennis2d_lab.experiments.claims import claims_table
    from tennis2d_lab.experiments.dynamics import claim_records

    sets = ("training", "interpolation", "extrapolation")

    def runs(variant: str, pos: list[float], vel: list[float], sep: list[float]) -> list[dict]:
        return [{"config": {"variant": variant, "seed": i},
                 "metrics": {s: {"position_rmse": p, "velocity_rmse": v} for s in sets},
                 "separation": {s: {"accuracy": a, "chance": 0.04} for s in sets}}
                for i, (p, v, a) in enumerate(zip(pos, vel, sep, strict=True))]  # fmt: skip

    per_variant = {
        "dm": runs("dm", [0.2, 0.21, 0.19, 0.2], [0.5, 0.6, 0.55, 0.52], [0.5, 0.45, 0.4, 0.46]),
        "bilinear-cdm": runs(
            "bilinear-cdm", [0.3, 0.31, 0.29, 0.3], [0.9, 0.8, 0.85, 0.87], [0.6] * 4
        ),
        "l2cdm": runs(
            "l2cdm", [0.1, 0.11, 0.12, 0.115], [0.9, 0.95, 0.85, 0.88], [0.45, 0.5, 0.42, 0.47]
        ),
    }
    records = claim_records(per_variant)
    by = {(r["claim"], r["group"], r["worse"]): r for r in records}
    lowest = by[("L2CDM has the lowest position RMSE", "extrapolation", "dm")]
    assert lowest["verdict"] == "reproduced" and lowest["thesis"] == [9.40, 9.60]
    assert lowest["ours"] == [pytest.approx(0.11125), pytest.approx(0.2)]
    velocity = by[("the contrastive loss does not help velocity prediction", "training",
                   "l2cdm")]  # fmt: skip
    assert velocity["verdict"] == "reproduced" and velocity["no_worse"]
    # the t-SNE claim, read on the separation score (higher is better; no thesis figure)
    separates = by[("L2CDM's z separates the parameters better than the vanilla DM's",
                    "training", "dm")]  # fmt: skip
    assert separates["thesis"] == [None, None] and separates["verdict"] == "inconclusive"
    assert separates["ours"] == [pytest.approx(0.46), pytest.approx(0.4525)]
    assert len(records) == 14 and all(r["evaluation"] is None for r in records)
    rows = claims_table(records, {"table-6.1": {"l2cdm": "L2CDM", "dm": "Vanilla DM"}})
    assert (
        "| L2CDM's z separates the parameters better than the vanilla DM's: L2CDM vs Vanilla "
        "DM, training | thesis | z's separation (held-out k-NN accuracy) | – vs – | 0.460 vs "
        "0.453 (n = 4, 4) |"
    ) in "\n".join(rows)
    # a row of one seed gives its P but no interval; 4 against 1 can never decide
    one = claim_records({v: rs[:1] if v == "dm" else rs for v, rs in per_variant.items()})
    lines = "\n".join(claims_table(one, {"table-6.1": {}}))
    assert "(n = 4, 1) | 1.00 (no interval: n = 1) | 0.200 | too few seeds |" in lines
    assert not [line for line in lines.splitlines() if "(n = 4, 1) | 1.00 [" in line]
    # runs from before the score count for the RMSE claims and leave this one not run
    for rs in per_variant.values():
        for r in rs:
            del r["separation"]
    old = {(r["claim"], r["group"], r["worse"]): r for r in claim_records(per_variant)}
    assert old[("L2CDM's z separates the parameters better than the vanilla DM's",
                "extrapolation", "dm")]["verdict"] == "not run"  # fmt: skip
    assert old[("L2CDM has the lowest position RMSE", "extrapolation", "dm")]["verdict"] == (
        "reproduced"
    )


def test_the_compute_line_sums_what_the_runs_recorded_and_counts_the_rest():
    from tennis2d_lab.experiments.reports import compute_line

    results = {
        "a": {"compute": {"cpu_seconds": 3600.0, "wall_seconds": 5400.0, "cpu_model": "AMD"}},
        "b": {"compute": {"cpu_seconds": 1800.0, "wall_seconds": 1800.0, "cpu_model": "Intel"}},
        "c": {},  # before the record
    }
    assert compute_line(results) == (
        "Compute: 1.5 CPU-hours (2.0 wall-hours) over the 2 runs that recorded it, on AMD, "
        "Intel; 1 older runs did not record it."
    )
    assert compute_line({"c": {}}).startswith("Compute: none")
    assert compute_line({"a": results["a"]}) == (
        "Compute: 1.0 CPU-hours (1.5 wall-hours) over the run that recorded it, on AMD."
    )


def test_report_header_names_the_budget_its_runs_train(tmp_path):
    """A table whose every row trains its own budget (the held-out rally: 20 × the profile's)
    says so in its header; a table that mixes budgets names the rows that differ."""
    from types import SimpleNamespace

    spec = _table(**{"protocol": "rally", "groups": {"rally": {}},
                     "rows": {"long": {}, "short": {}},
                     "labels": {"long": "long", "short": "short"},
                     "evaluations": ["in"], "metrics": ["average_hits"]})  # fmt: skip
    profile = {"seeds": 3, "episodes": 2000, "eval_every": 100, "eval_episodes": 20,
               "final_eval_episodes": 100}  # fmt: skip

    def header(budgets: dict[str, int]) -> str:
        runs = [SimpleNamespace(id=f"rally-{row}-seed{s}", config={"episodes": n})
                for row, n in budgets.items() for s in range(3)]  # fmt: skip
        text = write_rl_report(spec, tmp_path, "full", profile, runs, {}, {}, "cmd").read_text()
        return text.split("Compute:")[0]

    own = header({"long": 40000})
    assert "3 seeds × 40,000 (the spec's `episodes_factor` × the profile's 2000) training" in own
    assert "× 2000 training" not in own and "Rows with their own" not in own
    mixed = header({"long": 40000, "short": 2000})
    assert "3 seeds × 2000 training" in mixed
    assert "their own training budget (the spec's `episodes_factor`): `long` 40,000." in mixed
    assert "`short`" not in mixed
    plain = header({"short": 2000})
    assert "3 seeds × 2000 training" in plain and "Rows with their own" not in plain
