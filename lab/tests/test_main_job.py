"""The main job keeps its promise: on a clone, `bash scripts/demo.sh` (every thesis table at the
quick profile) finds every run it plans already committed, so it only rewrites the reports."""

from pathlib import Path

import pytest

from tennis2d_lab.experiments import dynamics, planning, tables
from tennis2d_lab.experiments.runner import load_result
from tennis2d_lab.experiments.specs import SPECS, TABLE_6_1

QUICK = Path(__file__).parents[2] / "results" / "quick"


def test_every_run_the_quick_profile_plans_is_committed():
    missing, planned = [], 0
    for name, spec in SPECS.items():
        if not spec.in_all or spec.kind != "rl":
            continue
        for run in tables.plan_runs(spec, tables.profile_of(spec, "quick"), "quick"):
            planned += 1
            if tables.finished_result(QUICK / name, run) is None:
                missing.append(f"{name}/{run.id}")
    profile = TABLE_6_1.profiles["quick"]
    for run in planning.plan_dynamics_runs(profile):
        planned += 1
        done = load_result(QUICK / "table-6.1", run)
        if done is None or done.get("config") != run.config or not dynamics.result_is_current(done):
            missing.append(f"table-6.1/{run.id}")
    assert planned > 100
    assert missing == [], f"{len(missing)} planned quick runs are not committed: {missing}"


def test_a_row_limited_to_the_full_profile_is_planned_there_only():
    spec = SPECS["table-4.1"]
    quick = {r.id for r in tables.plan_runs(spec, tables.profile_of(spec, "quick"), "quick")}
    full = {r.id for r in tables.plan_runs(spec, tables.profile_of(spec, "full"), "full")}
    assert not any("rbf-sac-relabel-mem" in r for r in quick)
    assert "serve-rbf-sac-relabel-mem-seed0" in full


def test_only_selects_the_runs_of_any_of_its_globs_in_plan_order():
    spec = SPECS["table-7.3"]
    runs = tables.plan_runs(spec, tables.profile_of(spec, "full"), "full")
    picked = tables.select_runs(runs, "rally-dynarl-l2cdm-seed?, rally-nonstationary-seed*")
    # plan order, seed-major: one sweep of two workers runs both rows' seed 0 first
    assert [r.id for r in picked] == [
        f"rally-{row}-seed{seed}" for seed in range(5) for row in ("dynarl-l2cdm", "nonstationary")
    ]
    assert not any("finetune" in r.id for r in picked)
    with pytest.raises(ValueError, match=r"'rally-l2cdm-seed0' matches no run of table-7\.3"):
        tables.select_runs(runs, "rally-dynarl-l2cdm-seed?,rally-l2cdm-seed0", "table-7.3")
    with pytest.raises(ValueError, match="'' matches no run"):
        tables.select_runs(runs, "rally-vanilla-seed0,")


def test_only_finished_runs_and_no_checkpoints_are_committed():
    """A run directory in git has its result.json in git too (a part-way run's logs mean
    nothing without the checkpoint that stays behind), and no checkpoint (*.pt) under results/
    is in git: ``git add results/<table>`` during a sweep must not sweep either in."""
    import re
    import shutil
    import subprocess

    root = QUICK.parents[1]
    if shutil.which("git") is None or not (root / ".git").exists():
        pytest.skip("not a git checkout")
    tracked = subprocess.run(["git", "ls-files", "results"], cwd=root, check=True,
                             capture_output=True, text=True).stdout.split("\n")  # fmt: skip
    assert len(tracked) > 1000
    assert [p for p in tracked if p.endswith(".pt")] == []
    files: dict[str, set[str]] = {}
    for path in tracked:
        if m := re.match(r"(.*/runs/[^/]+)/(.*)", path):
            files.setdefault(m.group(1), set()).add(m.group(2))
    assert len(files) > 500
    part_way = sorted(d for d, names in files.items() if "result.json" not in names)
    assert part_way == [], f"run directories committed without their result: {part_way}"
