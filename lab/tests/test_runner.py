"""The runner: finished runs skipped, a failed run retried once, a run held by another process
left alone, and the sweep's bar with its work count, rate and ETA."""

import re
import time
from pathlib import Path

import numpy as np
import pytest

from tennis2d_lab.experiments.runner import Run, run_all


def _flaky(run, run_dir):
    marker = run_dir / "tried"
    if run.config.get("flaky") and not marker.exists():
        marker.write_text("1")
        raise RuntimeError("first try fails")
    if run.config.get("broken"):
        raise RuntimeError("always fails")
    return {"value": run.config["x"] * 2}


@pytest.mark.parametrize("workers", [1, 2])
def test_runner_skips_finished_runs_and_retries_once(tmp_path, workers):
    runs = [
        Run("a", {"x": 1}),
        Run("b", {"x": 2, "flaky": True}),
        Run("c", {"x": 3, "broken": True}),
    ]
    results, failures = run_all(runs, _flaky, tmp_path, workers=workers, progress=False)
    assert results["a"]["value"] == 2 and results["b"]["value"] == 4
    assert set(failures) == {"c"} and "always fails" in failures["c"]
    (tmp_path / "runs" / "a" / "result.json").write_text(
        '{"id": "a", "config": {"x": 1}, "value": 99}'
    )
    again, _ = run_all(runs[:2], _flaky, tmp_path, workers=workers, progress=False)
    assert again["a"]["value"] == 99  # finished: not run again
    # a result the caller rejects (measured before it had what the caller reads) is run again
    fresh, _ = run_all(runs[:1], _flaky, tmp_path, workers=workers, progress=False,
                       current=lambda result: result["value"] != 99)  # fmt: skip
    assert fresh["a"]["value"] == 2
    assert '"value": 2' in (tmp_path / "runs" / "a" / "result.json").read_text()


def test_runner_will_not_run_a_run_another_process_holds(tmp_path):
    import fcntl

    run_dir = tmp_path / "runs" / "a"
    run_dir.mkdir(parents=True)
    with open(run_dir / ".lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        results, failures = run_all(
            [Run("a", {"x": 1})], _flaky, tmp_path, workers=2, progress=False
        )
    assert results == {} and "being run by another process" in failures["a"]
    with open(run_dir / ".lock", "w") as held:  # held when reached, finished before the end
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)

        def other_finishes_a(run, directory):
            if run.id == "b":
                (run_dir / "result.json").write_text('{"id": "a", "config": {"x": 1}, "value": 7}')
            return _flaky(run, directory)

        runs = [Run("a", {"x": 1}), Run("b", {"x": 2})]
        results, failures = run_all(runs, other_finishes_a, tmp_path, workers=1, progress=False)
    assert not failures and results["a"]["value"] == 7 and results["b"]["value"] == 4
    (run_dir / "result.json").unlink()
    results, failures = run_all([Run("a", {"x": 1})], _flaky, tmp_path, workers=1, progress=False)
    assert results["a"]["value"] == 2 and not failures


def test_a_run_another_runner_finished_after_this_one_planned_it_is_not_trained_again(tmp_path):
    # Two sweeps on one output: while this one trains "a", another finishes "b", which this one
    # planned as still to do. Reaching "b", it reads the other's result back.
    trained = []

    def execute(run, run_dir):
        trained.append(run.id)
        if run.id == "a":
            other, _ = run_all([Run("b", {"x": 2})], _flaky, tmp_path, workers=1, progress=False)
            assert other["b"]["value"] == 4
        return _flaky(run, run_dir)

    results, failures = run_all(
        [Run("a", {"x": 1}), Run("b", {"x": 2})], execute, tmp_path, workers=1, progress=False
    )
    assert not failures and trained == ["a"]  # "b" trained once, by the other sweep
    assert results["b"]["value"] == 4 and results["a"]["value"] == 2


def test_the_sweeps_bar_counts_the_work_of_unfinished_runs_with_a_rate_and_an_eta(tmp_path):
    """A run of hours moves the bar of runs only when it ends: the bar's postfix counts the
    runs' own progress (``work``), finished runs at their final count, and the last half hour's
    rate."""
    from tennis2d_lab.experiments.work_watch import WorkWatch

    class Bar:
        def __init__(self):
            self.postfixes = []

        def set_postfix_str(self, text):
            self.postfixes.append(text)

    done_by_run = {"a": 1000, "b": 400, "c": 0}  # a is finished; b part-way; c not started
    runs = [Run(name, {}) for name in done_by_run]
    results = {"a": {}}
    bar = Bar()
    watch = WorkWatch(runs, tmp_path, lambda run, d: (done_by_run[run.id], 1000), results,
                       bar, "ep", every=0.02)  # fmt: skip
    assert watch.count() == (1400, 3000)
    done_by_run["a"] = 0  # a finished run keeps the count it was read at once finished
    results["b"] = {}  # b finishes: read once more, then it counts its whole total
    done_by_run["c"] = 400
    watch.samples[0] = (time.monotonic() - 120, 1400)  # 2 minutes in: 1000 episodes, 500 a minute
    assert watch.count() == (2400, 3000)
    assert watch.text() == "2,400/3,000 ep, 500.0 ep/min over 2 min, ETA 0h01m at this rate"
    # The rate is the last half hour's: an hour of 100 a minute, then half an hour of 10 a minute
    # (a pause, or a run of long episodes), reads 10 a minute, not the average's 70.
    recent = WorkWatch(runs[2:], tmp_path, lambda run, d: (6300, 6905), {}, Bar(), "ep")
    now = time.monotonic()
    recent.samples.clear()
    recent.samples.extend([(now - 5400, 0), (now - 3600, 3000), (now - 1800, 6000)])
    assert recent.text() == "6,300/6,905 ep, 10.0 ep/min over 30 min, ETA 1h00m at this rate"
    assert [d for _, d in recent.samples] == [6000, 6300]  # the older readings dropped
    recent.samples.clear()
    recent.samples.append((time.monotonic() - 30, 6200))  # the first poll: seconds, not "0 min"
    assert re.match(r"6,300/6,905 ep, (200|19\d)\.\d ep/min over 3\d s, ETA 0h0\dm", recent.text())
    with watch:
        time.sleep(0.2)
    assert len(bar.postfixes) >= 3 and bar.postfixes[-1].startswith("2,400/3,000 ep")
    assert not watch._thread.is_alive()  # stopped with the sweep
    idle = WorkWatch(runs[2:], tmp_path, lambda run, d: (0, 1000), {}, Bar(), "ep")
    assert idle.text() == "0/1,000 ep"  # no rate yet: no ETA

    def unreadable(run, directory):
        raise UnicodeDecodeError("utf-8", b"\xff", 0, 1, "a log half rewritten")

    assert WorkWatch(runs, tmp_path, unreadable, {}, Bar(), "ep").text() == (
        "0/0 ep (+3 runs not estimated yet)")  # fmt: skip


def test_a_run_with_nothing_to_project_from_takes_its_kinds_total_or_is_left_out_of_the_eta(
    tmp_path,
):
    """A run not started yet (total None) counts the mean total of the runs that differ from it
    only in the seed; with none, the ETA says it is a lower bound and how many are left out."""
    from tennis2d_lab.experiments.work_watch import WorkWatch

    class Bar:
        def set_postfix_str(self, text):
            pass

    runs = [Run("rally-seed0", {"task": "rally", "seed": 0}),
            Run("rally-seed1", {"task": "rally", "seed": 1}),
            Run("rally-seed2", {"task": "rally", "seed": 2}),
            Run("serve-seed0", {"task": "serve", "seed": 0})]  # fmt: skip
    work = {"rally-seed0": (3000, 9000), "rally-seed1": (1000, 5000), "rally-seed2": (0, None),
            "serve-seed0": (0, None)}  # fmt: skip
    watch = WorkWatch(runs, tmp_path, lambda run, d: work[run.id], {}, Bar(), "steps")
    assert watch.count() == (4000, 21000)  # rally-seed2: (9000 + 5000) / 2; serve: left out
    assert watch.unknown == 1
    watch.samples[0] = (time.monotonic() - 600, 2000)  # 2,000 steps in 10 minutes
    assert watch.text() == ("4,000/21,000 steps, 200.0 steps/min over 10 min, ETA ≥ 1h25m at "
                            "this rate (+1 run not estimated yet)")  # fmt: skip
    work["serve-seed0"] = (100, 700)
    assert watch.count() == (4100, 21700) and watch.unknown == 0


def test_a_runs_projected_steps_follow_the_growing_length_of_its_rallies():
    """Half-way through each finished one-swing rally run committed under results/, the steps
    projected to its end are within 0.6-1.5 of those it took, and on the whole far nearer than
    the count by episodes (steps so far times episodes planned over episodes done), which reads
    a rally's end early: its rallies lengthen as its players learn to return."""
    from tennis2d_lab.agents.agent_training import logged_episode_lengths
    from tennis2d_lab.experiments.tables import projected_steps

    root = Path(__file__).resolve().parents[2] / "results"
    directories = sorted(
        d
        for table in ("table-4.2", "table-7.3", "headline-rally")
        for d in (root / table / "runs").glob("rally-*swing-self-play-sac*-seed*")
        if (d / "result.json").exists()
    )
    assert len(directories) >= 10
    projected_errors, naive_errors = [], []
    for directory in directories:
        lengths = logged_episode_lengths(directory)
        half, taken = len(lengths) // 2, sum(lengths)
        projected = projected_steps(lengths[:half], len(lengths)) / taken
        naive = sum(lengths[:half]) * len(lengths) / half / taken
        assert 0.6 <= projected <= 1.5, (directory.name, projected)
        projected_errors.append(abs(projected - 1))
        naive_errors.append(abs(naive - 1))
    assert np.mean(projected_errors) < np.mean(naive_errors) / 2, (projected_errors, naive_errors)
    assert projected_steps([5, 5, 5], 3) == 15  # all logged: nothing projected
    assert projected_steps([2, 4], 4) == 6 + 4 + 4  # too few for a line: the last tenth's mean
    assert projected_steps(list(range(1, 11)), 20) == 55 + sum(range(11, 21))  # along the line
    falling = [100] * 10 + list(range(100, 40, -10))  # ... 60, 50: the last tenth is 50
    assert projected_steps(falling, 26) == sum(falling) + 10 * 50  # not up at the intercept
    with pytest.raises(ValueError, match="no episode logged"):
        projected_steps([], 10)


def test_a_sweep_with_progress_shows_its_runs_checkpointed_episodes(tmp_path, capsys):
    from tennis2d_lab.experiments.tables import training_progress

    part_way = Run("serve-sac-seed0", {"episodes": 40})
    directory = tmp_path / "runs" / part_way.id
    assert training_progress(part_way, directory) == (0, None)  # not started: nothing to project
    directory.mkdir(parents=True)
    (directory / "episodes.csv").write_text("episode,length\n1,5\n2,5\n3,5\n")
    assert training_progress(part_way, directory) == (0, None)  # logs, no checkpoint: from 0
    (directory / "checkpoint.pt").write_bytes(b"")
    assert training_progress(part_way, directory) == (15, 200)  # 3 of 40 episodes of 5 steps
    (directory / "episodes.csv").write_text("episode,length\n1,5\n2,\n")
    with pytest.raises(ValueError, match="whole-number length"):
        training_progress(part_way, directory)  # (the bar shows the last reading instead)
    finished = Run("serve-sac-seed1", {"episodes": 3})
    directory = tmp_path / "runs" / finished.id
    directory.mkdir()
    (directory / "episodes.csv").write_text("episode,length\n1,5\n2,6\n3,7\n")
    (directory / "result.json").write_text("{}")
    assert training_progress(finished, directory) == (18, 18)  # finished: no checkpoint kept
    phase = Run("serve-gp-seed0", {"episodes": 40, "goal_calibration": {"episodes": 8}})
    assert training_progress(phase, tmp_path / "runs" / phase.id) == (0, 0)
    runs = [Run("a", {"x": 1}), Run("b", {"x": 2})]
    results, failures = run_all(runs, _flaky, tmp_path, workers=1, work=lambda run, d: (0, 7),
                                work_unit="swing")  # fmt: skip
    assert not failures and len(results) == 2
    err = capsys.readouterr().err
    assert re.search(r"2/2 \[\d\d:\d\d, 14/14 swing[],]", err)  # the final count, last
    assert "run/s" not in err  # no per-run rate or ETA beside the work's
