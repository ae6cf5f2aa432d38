"""The analysis scripts under ``lab/scripts/`` that read trained agents (their numbers are results,
not tests; what is tested is that they measure what they say)."""

import json

import numpy as np
import pytest

from lab_scripts import load_script


def test_calibration_report_reads_each_result_and_means_each_task(tmp_path):
    report = load_script("calibration_report")
    plain = {"SR": 80.0, "NPR": 99.0, "episodes": 1000, "landing_error": {"median": 16.0}}
    figures = {"episodes": 1000.0, "landed": 970.0, "held_out_median_error_px": 7.94,
               "policy_median_error_px": 15.0}  # fmt: skip
    results = {
        "serve-a": {"calibration": figures, "plain": plain,
                    "calibrated": {**plain, "SR": 93.5, "landing_error": {"median": 9.25}}},
        "serve-b": {"calibration": {"episodes": 1000.0, "landed": 3.0}, "plain": plain},
        "smash-a": {"calibration": figures, "plain": {**plain, "SR": 50.0},
                    "calibrated": {**plain, "SR": 45.0}},
    }  # fmt: skip
    for name, result in results.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "result.json").write_text(json.dumps(result))
    lines = report.table(tmp_path).splitlines()
    assert lines[2] == ("| serve-a | 1000 | 970 | 7.9 | 15.0 | 1000 | 80.0 → 93.5 | "
                        "16.0 → 9.2 | 99.0 → 99.0 |")  # fmt: skip
    assert "| serve-b | 1000 | 3 | – | – |" in lines[3] and "(none fitted)" in lines[3]
    # serve: (80 + 80) / 2 → (93.5 + 80) / 2; smash: 50 → 45
    assert lines[-2:] == ["| serve | 2 | 80.0 → 86.8 |", "| smash | 1 | 50.0 → 45.0 |"]


def test_calibrator_probe_reads_each_calibrator_on_held_out_episodes():
    probe = load_script("calibrator_probe")
    rng = np.random.default_rng(0)
    n = 400
    starts = np.repeat(rng.uniform(-1.0, 1.0, (n, 3)), 2, axis=1).astype(np.float32)
    starts[:, 2] = 0.5  # a constant entry
    shown = rng.uniform(-0.5, 0.5, n)
    starts[:, [1, 4]] = shown[:, None]  # the goal, in both frames
    achieved = shown + 0.3 * starts[:, 0] - 0.2 * starts[:, 3] ** 2  # an aim error of the start
    x = starts.astype(np.float64)
    x[:, [1, 4]] = achieved[:, None]
    assert probe.varying_columns(x) == [0, 1, 3, 5]  # each varying entry once, no constant
    results = probe.compare(starts, achieved, shown, [1, 4], fit_share=0.5, fit_steps=300)
    assert set(results) == {"none", "MLP (256, 256)", "five MLPs", "GP, Matérn 5/2",
                            "gradient boosting", "5 nearest neighbours"}  # fmt: skip
    none = results["none"]["median"]
    assert none > 0.1  # the error to undo
    for name, errors in results.items():
        assert errors["q90"] >= errors["median"]
        if name != "none":
            assert errors["median"] < 0.5 * none, name
    assert results["GP, Matérn 5/2"]["median"] < 0.05 * none  # a smooth function of the start
    with pytest.raises(ValueError, match=">= 32 fitted"):
        probe.compare(starts[:40], achieved[:40], shown[:40], [1, 4], fit_share=0.5)


def _finished(out_dir, run, extra=None):
    run_dir = out_dir / "runs" / run.id
    run_dir.mkdir(parents=True)
    (run_dir / "evals.csv").write_text("episode,SR\n50,12.0\n")
    (run_dir / ".lock").write_text("")
    result = {"id": run.id, "config": run.config, "group": "g", "row": "r", **(extra or {})}
    (run_dir / "result.json").write_text(json.dumps(result))


def test_copy_runs_copies_only_finished_runs_of_the_same_config(tmp_path, capsys):
    from tennis2d_lab.experiments.runner import load_result
    from tennis2d_lab.experiments.specs import SPECS
    from tennis2d_lab.experiments.tables import plan_runs, profile_of

    copy_runs = load_script("copy_runs")
    src, dst = tmp_path / "calibration", tmp_path / "agents"
    runs = {
        r.id: r for r in plan_runs(SPECS["calibration"], profile_of(SPECS["calibration"], "full"))
    }
    _finished(src, runs["serve-sac-ours-seed0"], {"evaluations": {"in": {"SR": 71.5}}})
    _finished(src, runs["counter-sac-ours-seed0"])
    # A result left by other settings of the same id is not the planned run: not copied.
    stale = runs["serve-sac-ours-seed1"]
    _finished(src, type(stale)(stale.id, {**stale.config, "episodes": 10}))
    (dst / "runs" / "counter-sac-ours-plain-seed0").mkdir(parents=True)  # already there: kept
    assert copy_runs.main(["calibration", str(src), "agents", str(dst), "--only", "*-plain-*"]) == 0
    assert (
        "calibration/serve-sac-ours-seed0 -> agents/serve-sac-ours-plain-seed0"
        in capsys.readouterr().out
    )
    copied = sorted(p.name for p in (dst / "runs").iterdir())
    assert copied == ["counter-sac-ours-plain-seed0", "serve-sac-ours-plain-seed0"]
    assert not any((dst / "runs" / "counter-sac-ours-plain-seed0").iterdir())
    run_dir = dst / "runs" / "serve-sac-ours-plain-seed0"
    assert sorted(p.name for p in run_dir.iterdir()) == ["COPIED.md", "evals.csv", "result.json"]
    # The runner reads the copy as the agents table's own finished run, under its own tags.
    dest = {r.id: r for r in plan_runs(SPECS["agents"], profile_of(SPECS["agents"], "full"))}
    result = load_result(dst, dest["serve-sac-ours-plain-seed0"])
    assert result["config"] == dest["serve-sac-ours-plain-seed0"].config
    assert (result["id"], result["group"], result["row"]) == (
        "serve-sac-ours-plain-seed0",
        "serve",
        "sac-ours-plain",
    )
    assert result["evaluations"] == {"in": {"SR": 71.5}}
    assert "serve-sac-ours-seed0" in (run_dir / "COPIED.md").read_text()
    # A second pass finds nothing left to copy; an unknown table is a clear error.
    assert copy_runs.main(["calibration", str(src), "agents", str(dst)]) == 0
    assert "nothing to copy" in capsys.readouterr().out
    assert copy_runs.main(["nope", str(src), "agents", str(dst)]) == 2
    assert "unknown RL table 'nope'" in capsys.readouterr().err


def test_thesis_ar_bounds_the_misses_reward_from_the_thesiss_own_figures():
    thesis_ar = load_script("thesis_ar")
    rows = {(t, task, row): misses for t, task, row, _, _, _, misses in thesis_ar.rows()}
    assert len(rows) == 22  # Table 5.1's four rows, Tables 7.1-7.2's nine each
    # Table 7.2, vanilla out of distribution: (0.20 - 0.106) / (0.328 - 0.106)
    assert rows[("table-7.2", "smash", "vanilla (out)")] == pytest.approx(0.094 / 0.222)
    assert all(0.0 < m < 1.0 for m in rows.values())
    assert abs(thesis_ar.FLOOR - 0.4449) < 1e-4


def test_compute_plan_sorts_each_row_by_whose_it_is():
    from tennis2d_lab.experiments.reports import run_tags
    from tennis2d_lab.experiments.specs import SPECS
    from tennis2d_lab.experiments.tables import plan_runs, profile_of

    plan = load_script("compute_plan")
    t71, t41 = SPECS["table-7.1"], SPECS["table-4.1"]
    assert plan.learner_of(t71, "counter", "vanilla") == "thesis"  # a row the thesis gives
    assert plan.learner_of(t71, "counter", "dynarl-dm-sac-ours") == "ours"  # claims compare it
    assert plan.learner_of(t71, "counter", "nonstationary-sac-ours") == "ours"  # OURS_ALSO
    assert plan.learner_of(t71, "counter", "dynarl-true-relabel") == "other"
    assert plan.learner_of(t41, "smash", "linear-sac-ours") == "ours"
    assert plan.learner_of(t41, "smash", "rbf-sac") == "other"  # SAC at the thesis's settings
    # OURS_ALSO names only rows the tables have
    for table, rows in plan.OURS_ALSO.items():
        assert all(row in SPECS[table].rows and g in SPECS[table].groups for g, row in rows)
    # a missing run with no recorded cost of its kind costs the fallback, scaled by its budget
    assert plan.fallback({"task": "rally", "algo": "ddpg", "episodes": 1000}) == 0.65
    assert plan.fallback({"task": "rally", "algo": "sac", "style": "swing",
                          "episodes": 40_000}) == 12.0  # fmt: skip
    # every held-out run is ours; its GP-calibrated row starts from the plain row's training
    headline = SPECS["headline"]
    runs = plan_runs(headline, profile_of(headline, "full"), "full")
    assert {plan.learner_of(headline, *run_tags(r.id)) for r in runs} == {"ours"}
    twins = {r.id for r in runs if plan.from_twin(r, runs)}
    assert twins == {r.id for r in runs if "-sac-ours-gp-" in r.id} and len(twins) == 15
    assert not plan.from_twin(runs[0], runs[1:]) and plan.fallback({}, twin=True) < 0.5


def test_compute_plan_puts_its_tables_and_their_time_in_place_of_the_old_ones(tmp_path, capsys):
    import datetime

    plan = load_script("compute_plan")
    text = ("intro, counted on 2026-01-02 at 03:04 UTC by the script\n\n"
            "| table | total |\n|---|---|\n| a | 1 |\n\nbetween\n\n"
            "| table | row |\n|---|---|\n| a | x |\n| b | y |\nend")  # fmt: skip
    now = datetime.datetime(2026, 12, 24, 7, 5, tzinfo=datetime.UTC)
    totals = ["| table | total |", "|---|---|", "| a | 2 |", "| b | 3 |"]
    rows = ["| table | row |", "|---|---|", "| c | z |"]
    assert plan.updated(text, [totals, rows], now) == (
        "intro, counted on 2026-12-24 at 07:05 UTC by the script\n\n"
        "| table | total |\n|---|---|\n| a | 2 |\n| b | 3 |\n\nbetween\n\n"
        "| table | row |\n|---|---|\n| c | z |\nend"
    )  # the prose around the tables is kept; each table is replaced whole, longer or shorter
    with pytest.raises(ValueError, match="0 tables start with"):
        plan.updated(text, [["| table | other |", "|---|"]], now)
    with pytest.raises(ValueError, match="2 tables start with"):
        plan.updated(text + "\n" + "\n".join(totals), [totals], now)
    with pytest.raises(ValueError, match="occurs 0 times"):
        plan.updated(text.replace("counted on", "as of"), [totals], now)
    # The command refuses a file without the plan's tables and leaves it as it was.
    notes = tmp_path / "notes.md"
    notes.write_text(text)
    assert plan.main(["--root", str(tmp_path), "--update", str(notes)]) == 2
    assert notes.read_text() == text
    assert "error: cannot update" in capsys.readouterr().err


def test_compute_plan_counts_a_checkpointed_run_by_the_episodes_it_has_left(tmp_path):
    from tennis2d_lab.experiments.runner import Run, run_dir

    plan = load_script("compute_plan")
    run = Run("rally-vanilla-seed0", {"task": "rally", "episodes": 2000, "seed": 0})
    directory = run_dir(tmp_path, run)
    assert plan.share_left(tmp_path, run) == 1.0  # never started
    directory.mkdir(parents=True)
    rows = "".join(f"{i},1.0\n" for i in range(500))
    (directory / "episodes.csv").write_text("episode,reward\n" + rows)
    assert plan.share_left(tmp_path, run) == 1.0  # logs without a checkpoint start again
    (directory / "checkpoint.pt").write_bytes(b"")
    assert plan.share_left(tmp_path, run) == 0.75
    # with its kind's work profile: episodes 0-999 one step each, 1000-1999 three each, so
    # the three quarters of the episodes left hold (500 + 3000) of the 4000 steps
    profile = [1.0] * 1000 + [3.0] * 1000
    assert plan.share_left(tmp_path, run, profile) == 3500 / 4000
    assert plan.share_left(tmp_path, run, profile[::2]) == 3500 / 4000  # scaled to its episodes


def test_compute_plan_reads_each_kinds_work_profile_from_a_finished_run(tmp_path):
    from tennis2d_lab.experiments.runner import Run, run_dir

    plan = load_script("compute_plan")
    config = {"task": "rally", "algo": "sac", "style": "swing", "episodes": 4}
    directory = run_dir(tmp_path / "table-x", Run("rally-swing-seed0", config))
    directory.mkdir(parents=True)
    (directory / "result.json").write_text(json.dumps({"config": config}))
    (directory / "episodes.csv").write_text("episode,length\n1,1\n2,1\n3,2\n4,4\n")
    profiles = plan.work_profiles(plan.recorded_results(tmp_path))
    assert profiles == {plan.kind(config): [1.0, 1.0, 2.0, 4.0]}
    run = Run("rally-swing-seed1", {**config, "seed": 1})
    other = run_dir(tmp_path / "table-x", run)
    other.mkdir()
    (other / "checkpoint.pt").write_bytes(b"")
    (other / "episodes.csv").write_text("episode,length\n1,1\n2,1\n")  # checkpoint at 2
    costs = {plan.kind(config): [8.0]}
    assert plan.cost_hours(tmp_path / "table-x", run, [run], costs) == 4.0  # by episodes
    assert plan.cost_hours(tmp_path / "table-x", run, [run], costs, profiles) == 6.0  # by work


def test_compute_plan_estimates_a_kind_nobody_recorded_from_the_kinds_that_did(tmp_path):
    plan = load_script("compute_plan")

    def key(algo, style="fe", predictor=None, task="smash", episodes=1000, self_play=False):
        return plan.kind({"task": task, "algo": algo, "style": style, "episodes": episodes,
                          "self_play": self_play, "augment": {"predictor": predictor}})  # fmt: skip

    assert plan.kind({"task": "smash", "algo": "sac", "episodes": 1000}) == key("sac")  # "fe"
    # DDPG pays 2.5x for a learnt model on Smash; TD3 3x: SAC's plain 0.3 h, times 2.75
    costs = {key("ddpg"): [0.1, 0.14, 0.2], key("ddpg", predictor="dm"): [0.35],
             key("td3"): [0.2], key("td3", predictor="dm"): [0.6],
             key("sac"): [0.3, 0.3]}  # fmt: skip
    assert plan.estimate(key("sac"), costs) == (0.3, "recorded")
    hours, how = plan.estimate(key("sac", predictor="dm"), costs)
    assert how == "factor" and hours == pytest.approx(0.3 * 2.75)
    # no other learner has the style: nothing to take a factor from
    assert plan.estimate(key("sac", style="sfe"), costs) == (None, "fallback")
    # a kind that finished without recording its compute: its steps at its class's rate,
    # the class with the predictor first, else without it
    swing = key("sac", "swing", "true", task="rally", episodes=20_000, self_play=True)
    vanilla = key("sac", "swing", None, task="rally", episodes=20_000, self_play=True)
    long = key("sac", "swing", "true", task="rally", episodes=40_000, self_play=True)
    rates = {long: [0.5 / 10_000]}  # 0.5 CPU-h per 10,000 swings, whatever the budget
    profiles = {swing: [2.0] * 10_000, vanilla: [1.0] * 10_000}
    assert plan.estimate(swing, costs, rates, profiles) == (1.0, "per step")
    assert plan.estimate(vanilla, costs, rates, profiles) == (0.5, "per step")
    assert plan.estimate(vanilla, costs, {key("sac"): [1.0]}, profiles) == (None, "fallback")
    config = {"task": "rally", "algo": "sac", "style": "swing", "episodes": 20_000}
    assert plan.whole_hours(config, False, costs, {}, profiles) == plan.fallback(config) == 6.0
    # a run started from its twin's training is not its steps' worth
    twin = (*swing[:7], True)
    assert plan.estimate(twin, costs, rates, {twin: [2.0] * 10_000}) == (None, "fallback")
    # the check: each recorded kind estimated as if it had not recorded, each way
    lines = plan.validation_lines(costs, rates, {key("ddpg", predictor="dm"): [1.0] * 7000})
    row = next(line for line in lines if line.startswith("| smash, ddpg, fe, False, 1000, dm,"))
    # per step: none (the kind has 7,000 steps, but no other Smash DDPG run has a rate here);
    # factor: DDPG's plain 0.14 times TD3's 3
    assert row.split(" | ")[3:] == ["–", "0.420 (1.20) |"]
    # and TD3's: its plain 0.2 times DDPG's 2.5 against the 0.6 it recorded
    assert lines[-1] == "\nfactor: 2 kinds, estimated / recorded median 1.02, from 0.83 to 1.20"


def test_compute_plan_lists_each_unfinished_row_with_its_checkpointed_progress(tmp_path):
    from tennis2d_lab.experiments.runner import run_dir
    from tennis2d_lab.experiments.specs import SPECS
    from tennis2d_lab.experiments.tables import plan_runs, profile_of

    plan = load_script("compute_plan")
    t73 = SPECS["table-7.3"]
    run = next(r for r in plan_runs(t73, profile_of(t73, "full"), "full")
               if r.id == "rally-nonstationary-seed1")  # fmt: skip
    directory = run_dir(tmp_path / "table-7.3", run)
    directory.mkdir(parents=True)
    (directory / "episodes.csv").write_text("episode\n" + "".join(f"{i}\n" for i in range(500)))
    (directory / "checkpoint.pt").write_bytes(b"")
    costs = {plan.kind(run.config): [2.0]}  # a recorded DDPG rally of 2 CPU-h
    lines = plan.row_lines(tmp_path, 3, costs)
    rows = {line.split(" | ")[1]: line for line in lines[2:]}
    # five seeds to run, one of them a quarter done: 4.75 runs' worth of 2 CPU-h
    assert rows["rally-nonstationary"].endswith("| thesis | 0 / 5 | seed 1: 500 of 2,000 | 9.5 |")
    assert "| rally-sac |" not in "".join(lines)  # a row beyond the thesis: not listed
    assert rows["rally-swing-self-play-sac"].split(" | ")[2:4] == ["ours", "0 / 3"]


def test_carry_checkpoints_unignores_part_way_runs_only(tmp_path):
    import shutil
    import subprocess
    from pathlib import Path

    carry = load_script("carry_checkpoints")
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    root = tmp_path / "results"
    part_way, finished, fresh = (root / "table-x" / "runs" / n for n in ("a", "b", "c"))
    for d in (part_way, finished, fresh):
        d.mkdir(parents=True)
        (d / "episodes.csv").write_text("episode\n")
    for d in (part_way, finished):
        (d / "checkpoint.pt").write_bytes(b"x")
        (d / "best.pt").write_bytes(b"x")
    (finished / "result.json").write_text("{}")
    (finished / ".gitignore").write_text(carry.TEXT)  # marked while it ran
    assert carry.mark(root) == ([part_way], [finished])
    assert carry.mark(root) == ([], [])  # nothing changes a second time
    # with the project's own .gitignore, git sees the part-way run's checkpoints and no mark
    shutil.copy(Path(__file__).parents[2] / ".gitignore", tmp_path / ".gitignore")
    subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True)
    status = subprocess.run(["git", "status", "--porcelain", "-uall"], cwd=tmp_path, check=True,
                            capture_output=True, text=True).stdout.split("\n")  # fmt: skip
    seen = {line[3:] for line in status if line.startswith("?? results/")}
    assert "results/table-x/runs/a/checkpoint.pt" in seen
    assert "results/table-x/runs/a/best.pt" in seen
    assert not any(p.endswith((".gitignore", ".pt")) for p in seen - {
        "results/table-x/runs/a/checkpoint.pt", "results/table-x/runs/a/best.pt"})  # fmt: skip
    # a .gitignore the script did not write is not removed
    (finished / ".gitignore").write_text("*.csv\n")
    with pytest.raises(RuntimeError, match="not this script's"):
        carry.mark(root)


def test_the_readmes_headline_table_is_what_its_files_say(tmp_path, capsys):
    script = load_script("readme_headline")
    assert script.main(["--check"]) == 0  # the committed README and results agree
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\n{script.BEGIN}\n| stale |\n{script.END}\n\n"
                      f"{script.CLAIMS_BEGIN}\n{script.CLAIMS_END}\n\nafter\n")  # fmt: skip
    assert script.main(["--check", "--readme", str(readme)]) == 1
    assert "differs from its files" in capsys.readouterr().err
    assert script.main(["--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "| stale |" not in text and text.endswith(f"{script.CLAIMS_END}\n\nafter\n")
    assert "| Serve is easy (C2) |" in text
    assert "| Serve | SR |" in text and script.main(["--check", "--readme", str(readme)]) == 0
    readme.write_text("# no markers\n")
    with pytest.raises(ValueError, match="no '<!-- headline table"):
        script.main(["--readme", str(readme)])


def test_the_sweep_script_runs_exactly_our_rows_the_plan_still_counts():
    """``lab/scripts/sweep_ours.sh`` is the plan's remainder as commands: its globs select every
    run the compute plan counts as our agent's in each table it sweeps, and nothing else, and a
    table it leaves out has all of those runs finished."""
    import shlex
    from pathlib import Path

    from tennis2d_lab.experiments.specs import SPECS
    from tennis2d_lab.experiments.tables import finished_result, plan_runs, profile_of, select_runs

    plan = load_script("compute_plan")
    root = Path(__file__).resolve().parents[2]
    text = (root / "lab" / "scripts" / "sweep_ours.sh").read_text().replace("\\\n", " ")
    swept = {}
    for line in text.splitlines():
        words = shlex.split(line, comments=True)
        if words[1:2] == ["reproduce"]:
            table = words[2]
            only = words[words.index("--only") + 1] if "--only" in words else "*"
            assert words[words.index("--out") + 1] == f"results/{table}"
            swept.setdefault(table, []).append(only)  # a table may come back, its other rows
    # The held-out figure first, or after only runs that cost little in all (2026-12-24: Table
    # 5.1's 18, ~1.3 CPU-hours by the plan, six of our agent's comparisons).
    ahead = []
    for table in list(swept)[: list(swept).index("headline-rally")]:
        spec = SPECS[table]
        runs = plan_runs(spec, profile_of(spec, "full"), "full")
        chosen = select_runs(runs, ",".join(swept[table]), table)
        ahead += [(table, r, runs) for r in chosen
                  if finished_result(root / "results" / table, r) is None]  # fmt: skip
    if ahead:  # the estimates read every finished run's logs: only when there is one to cost
        results = plan.recorded_results(root / "results")
        estimates = (plan.recorded_costs(results), plan.work_profiles(results),
                     plan.recorded_rates(results))  # fmt: skip
        hours = sum(plan.cost_hours(root / "results" / t, r, runs, *estimates)
                    for t, r, runs in ahead)  # fmt: skip
        assert hours < 2.0, f"{hours:.1f} CPU-hours swept before the held-out rally"
    for table in plan.TABLES:
        spec = SPECS[table]
        runs = plan_runs(spec, profile_of(spec, "full"), "full")
        ours = {r.id for r in runs if plan.counted(spec, r, "ours", 3)}
        if table in swept:
            chosen = select_runs(runs, ",".join(swept[table]), table)
            assert {r.id for r in chosen} == ours, table
        else:
            out = root / "results" / table
            left = [r.id for r in runs if r.id in ours and finished_result(out, r) is None]
            assert not left, f"{table}: our rows not finished and not swept: {left}"


def test_the_reference_report_sets_both_systems_distributions_side_by_side(tmp_path):
    report = load_script("reference_report")
    ref, preset = tmp_path / "ref", tmp_path / "preset"
    for seed, (sr, best) in enumerate([(40.0, 0.84), (75.0, 0.91), (95.0, 0.93), (85.0, 0.92),
                                       (55.0, 0.87)]):  # fmt: skip
        run = ref / "runs" / f"serve-rbf-seed{seed}"
        run.mkdir(parents=True)
        (run / "result.json").write_text(json.dumps({
            "task": "serve", "reward": "rbf", "seed": seed, "protocol": True, "HR": 100.0,
            "NPR": 99.5, "SR": sr, "AR": best, "best_validation_return": best}))  # fmt: skip
    smoke = ref / "runs" / "serve-rbf-seed9"
    smoke.mkdir(parents=True)
    (smoke / "result.json").write_text(json.dumps({
        "task": "serve", "reward": "rbf", "seed": 9, "protocol": False, "HR": 0, "NPR": 0,
        "SR": 0, "AR": 0, "best_validation_return": 0}))  # fmt: skip
    for seed, (sr, best) in enumerate([(50.0, 0.86), (80.0, 0.90), (93.0, 0.92), (60.0, 0.88)]):
        d = preset / "runs" / f"serve-rbf-seed{seed}"
        d.mkdir(parents=True)
        (d / "result.json").write_text(json.dumps({
            "config": {"task": "serve", "reward": "rbf", "seed": seed},
            "evaluations": {"in": {"HR": 100.0, "NPR": 99.0, "SR": sr, "AR": best}},
            "train": {"best_score": best}}))  # fmt: skip
    (ref / "env-check.json").write_text(json.dumps({
        "episodes_per_task": 10, "policy": "random",
        "serve": {"same_end": 10, "drift_px_max": 3e-5, "author": {"HR": 70.0, "NPR": 3.0,
                  "SR": 0.0}, "preset": {"HR": 70.0, "NPR": 3.0, "SR": 0.0}},
        "rally": {"same_end": 9, "drift_px_max": 1e-3, "drift_px_median": 3e-5,
                  "author": {"average_hits": 0.9}, "preset": {"average_hits": 0.8}}}))  # fmt: skip
    distance = {"distance": {"1": 1e-7, "100": 2e-6, "1000": 0.15, "500": 0.02}}
    (ref / "learner-check.json").write_text(json.dumps({
        "thesis_ddpg": distance, "author_against_itself_rows_reversed": distance,
        "variants": {"gamma 0.99": distance}, "noise_max_action_difference": 4e-16}))  # fmt: skip
    path = report.write(ref, preset)
    text = path.read_text()
    assert "- serve: 10 of 10 end alike" in text
    assert "- rally (`tennis2d_multi.py`, random rackets): 9 of 10 end alike" in text
    # the updates in their numeric order, though the JSON's keys sort as strings
    assert "| after update | 1 | 100 | 500 | 1000 |" in text
    assert "| ours, gamma 0.99 | 1.0e-07 | 2.0e-06 | 2.0e-02 | 1.5e-01 |" in text
    table = json.loads((ref / "comparison.json").read_text())["serve/rbf"]
    assert table["n_reference"] == 5 and table["n_preset"] == 4  # the smoke test left out
    assert table["SR"]["reference"] == [55.0, 75.0, 85.0]
    assert table["SR"]["rule"] == "not different" and 0 < table["SR"]["p_two_sided"] <= 1
    assert table["top5_preset"]["n"] == 4 and table["top5_reference"]["SR_mean"] == 70.0
    assert table["top5_reference"]["n"] == 5
    assert "95.5 (1.4)" in text and (ref / "validation-vs-sr.png").stat().st_size > 1000


def test_a_derived_row_is_the_top_k_of_its_base_row_by_best_validation_score():
    from tennis2d_lab.experiments.run_values import with_derived_rows
    from tennis2d_lab.experiments.specs import SPECS

    spec = SPECS["table-4.1-thesis"]
    results = {
        f"serve-rbf-seed{s}": {"group": "serve", "row": "rbf", "seed": s,
                               "train": {"best_score": score}}
        for s, score in enumerate([0.5, 0.9, 0.7, 0.95, 0.1, 0.8, 0.85])
    }  # fmt: skip
    selected = with_derived_rows(spec, results)
    top = sorted(r["seed"] for r in selected.values() if r["row"] == "rbf-top5")
    assert top == [1, 2, 3, 5, 6] and len(selected) == len(results) + 5
    assert {r["row"] for r in results.values()} == {"rbf"}  # the runs themselves unchanged
