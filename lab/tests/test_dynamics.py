"""Dynamics datasets, losses, models, predictors, training with resume, and the runner."""

import math
import re
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from tennis2d.physics import CourtConfig, PhysicalParams, Physics
from tennis2d_lab.dynamics import datasets
from tennis2d_lab.dynamics.losses import info_nce
from tennis2d_lab.dynamics.model_training import (
    ModelTrainingConfig,
    _Sampler,
    evaluate_model,
    load_model,
    train_model,
)
from tennis2d_lab.dynamics.predictors import LearntPredictor, TruePredictor
from tennis2d_lab.experiments.runner import Run, run_all


@pytest.fixture(scope="module")
def small_training_set():
    return datasets.generate("training", n_trajectories=6, seed=3)


def test_true_predictor_equals_the_simulator_in_free_flight():
    params = PhysicalParams(ball_mass=0.04, wind=-6.0)
    world = Physics(CourtConfig(), params)
    world.place_racket(0, 20.0, -2.6)
    world.place_ball(150.0, 300.0, 350.0, 250.0)
    b = world.ball_state()
    predicted = TruePredictor(params).rollout(np.array([[[b.x, b.y, b.vx, b.vy]]]), 4)[0]
    for k in range(4):
        assert world.step() == []
        b = world.ball_state()
        assert tuple(predicted[k]) == (b.x, b.y, b.vx, b.vy)


def test_info_nce_matches_hand_computed_values():
    h = torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    labels = torch.tensor([0, 0, 1])
    # Bilinear, τ = 0.5: sims h_i·h_j / 0.5. Anchor 0: others 1 (sim 0), 2 (sim 2); its positive
    # is 1. Anchor 1: others 0 (0), 2 (2); positive 0. Anchor 2 has no positive.
    c = -math.log(math.exp(0.0) / (math.exp(0.0) + math.exp(2.0)))
    expected = (c + c) / 3  # two positive pairs, three anchors
    assert float(info_nce(h, labels, "bilinear", 0.5)) == pytest.approx(expected, rel=1e-6)
    # L2: -|h_i - h_j|². d(0,1) = 2, d(0,2) = 1, d(1,2) = 1.
    c = -math.log(math.exp(-2.0) / (math.exp(-2.0) + math.exp(-1.0)))
    assert float(info_nce(h, labels, "l2")) == pytest.approx(2 * c / 3, rel=1e-6)
    with pytest.raises(ValueError, match="no positive pairs"):
        info_nce(h, torch.tensor([0, 1, 2]), "l2")
    with pytest.raises(ValueError, match="unknown similarity"):
        info_nce(h, labels, "cosine")


def test_info_nce_rewards_grouping_by_parameter():
    labels = torch.arange(5).repeat_interleave(4)
    grouped = torch.nn.functional.one_hot(labels, 5).float() * 3.0
    mixed = grouped[torch.randperm(20, generator=torch.Generator().manual_seed(0))]
    for sim in ("bilinear", "l2"):
        assert info_nce(grouped, labels, sim) < info_nce(mixed, labels, sim)


def test_batches_hold_25_parameters_times_5_samples(small_training_set):
    _, _, labels = datasets.transitions(small_training_set)
    sampler = _Sampler(labels, 25, 5, seed=0)
    idx = sampler.batch(25)
    batch_labels = torch.from_numpy(labels)[idx]
    assert idx.shape == (125,)
    counts = torch.bincount(batch_labels, minlength=25)
    assert torch.all(counts == 5)
    positives = (batch_labels[:, None] == batch_labels[None, :]) & ~torch.eye(125, dtype=torch.bool)
    assert int(positives.sum()) == 25 * 5 * 4  # every sample has its 4 positives, 120 negatives


def test_dataset_is_seeded_independent_of_workers_and_round_trips(tmp_path):
    a = datasets.generate("interpolation", n_trajectories=5, seed=1, workers=1)
    b = datasets.generate("interpolation", n_trajectories=5, seed=1, workers=2)
    assert np.array_equal(a.states, b.states) and np.array_equal(a.lengths, b.lengths)
    assert a.states.shape == (4, 5, 45, 4) and a.lengths.min() >= 6
    c = datasets.load(a.save(tmp_path / "d.npz"))
    assert np.array_equal(a.states, c.states) and a.params == c.params and a.meta == c.meta
    d = datasets.generate("interpolation", n_trajectories=5, seed=2)
    assert not np.array_equal(a.states, d.states)


def test_each_transition_knows_its_flight(small_training_set):
    ds = small_training_set
    x, _, labels = datasets.transitions(ds, history=3)
    flights = datasets.transition_flights(ds, history=3)
    assert flights.shape == labels.shape
    for i in (0, 7, 24):
        for j in (0, ds.states.shape[1] - 1):
            mine = (labels == i) & (flights == j)
            # the flight's own states, in order: its current states are traj[2 : length - 1]
            traj = ds.states[i, j, : ds.lengths[i, j]]
            assert np.array_equal(x[mine][:, :4], traj[2:-1])
    with pytest.raises(ValueError, match="history"):
        datasets.transition_flights(ds, history=0)


def test_the_separation_score_reads_whether_zs_neighbours_share_a_parameter():
    from tennis2d_lab.experiments.dynamics import separation_score

    rng = np.random.default_rng(0)
    labels = np.repeat(np.arange(10), 40)
    flights = np.tile(np.repeat(np.arange(8), 5), 10)  # 8 flights of 5 transitions each
    clustered = np.eye(10)[labels] * 3.0 + rng.normal(0, 0.3, (400, 10))
    noise = rng.normal(0, 1, (400, 10))
    assert separation_score(clustered, labels, flights) == 1.0
    assert separation_score(noise, labels, flights) < 0.25  # chance is 0.1
    # z that only tells flights apart (its own flight's other transitions) scores nothing:
    # whole flights are held out
    by_flight = np.eye(80)[labels * 8 + flights] * 3.0 + rng.normal(0, 0.05, (400, 80))
    assert separation_score(by_flight, labels, flights) < 0.25
    with pytest.raises(ValueError, match="differ in length"):
        separation_score(noise[:10], labels, flights)
    with pytest.raises(ValueError, match="even and odd"):
        separation_score(noise, labels, np.zeros(400, dtype=int))


def test_flights_are_free_flights(small_training_set):
    ds = small_training_set
    court = CourtConfig()
    for i in (0, 12, 24):
        traj = ds.states[i, 0, : ds.lengths[i, 0]]
        predicted = TruePredictor(ds.params[i], court).rollout(traj[None, :1], len(traj) - 1)[0]
        assert np.array_equal(predicted, traj[1:])


def test_corrupt_or_mismatched_datasets_raise_a_clear_error(tmp_path, small_training_set):
    path = small_training_set.save(tmp_path / "ok.npz")
    raw = path.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    (tmp_path / "junk.npz").write_bytes(b"not a dataset at all")
    for name in ("cut.npz", "junk.npz"):
        with pytest.raises(ValueError, match="not a readable tennis2d dataset"):
            datasets.load(tmp_path / name)
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files}
    np.savez(tmp_path / "version.npz", **{**arrays, "meta": np.array('{"version": 99}')})
    with pytest.raises(ValueError, match="dataset format 99"):
        datasets.load(tmp_path / "version.npz")
    np.savez(tmp_path / "shape.npz", **{**arrays, "lengths": arrays["lengths"][:3]})
    with pytest.raises(ValueError, match="inconsistent shapes"):
        datasets.load(tmp_path / "shape.npz")
    np.savez(tmp_path / "keys.npz", states=arrays["states"])
    with pytest.raises(ValueError, match="do not match"):
        datasets.load(tmp_path / "keys.npz")


def test_short_training_lowers_the_one_step_error(small_training_set):
    from tennis2d_lab.dynamics.models import DynamicsModel, ModelConfig

    x, d, _ = datasets.transitions(small_training_set)
    untrained = DynamicsModel(ModelConfig())
    untrained.set_normalisation(torch.from_numpy(x), torch.from_numpy(d))
    before = evaluate_model(untrained, small_training_set, max_rollout=1)
    model, history = train_model(ModelTrainingConfig(variant="l2cdm", epochs=8), small_training_set)
    after = evaluate_model(model, small_training_set, max_rollout=2)
    assert history[-1]["mse"] < history[0]["mse"]
    assert after["position_rmse"] < 3.0 < before["position_rmse"]  # px; 8 short epochs
    assert after["velocity_rmse"] < 0.5 * before["velocity_rmse"]
    assert after["rollout"][1]["position_rmse"] > after["position_rmse"]  # errors compound
    predictor = LearntPredictor(model)
    states = small_training_set.states[0, 0, 1::-1][None]  # current state first
    assert predictor.rollout(states, 4).shape == (1, 4, 4)


def test_training_resumes_bit_identically_and_rejects_a_corrupt_checkpoint(
    tmp_path, small_training_set
):
    config = ModelTrainingConfig(variant="bilinear-cdm", epochs=4, checkpoint_every=2)
    straight, _ = train_model(config, small_training_set, tmp_path / "a")
    partial = ModelTrainingConfig(variant="bilinear-cdm", epochs=2, checkpoint_every=2)
    train_model(partial, small_training_set, tmp_path / "b")
    resumed, history = train_model(
        config, small_training_set, tmp_path / "b"
    )  # picks up at epoch 2
    assert [h["epoch"] for h in history] == [1, 2, 3, 4]
    for p, q in zip(straight.state_dict().values(), resumed.state_dict().values(), strict=True):
        assert torch.equal(p, q)
    loaded = load_model(tmp_path / "b" / "model.pt")
    assert all(
        torch.equal(p, q)
        for p, q in zip(loaded.state_dict().values(), resumed.state_dict().values(), strict=True)
    )
    (tmp_path / "b" / "checkpoint.pt").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="corrupt checkpoint"):
        train_model(config, small_training_set, tmp_path / "b")
    (tmp_path / "m.pt").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="not a readable tennis2d dynamics model"):
        load_model(tmp_path / "m.pt")
    with pytest.raises(ValueError, match="unknown training option"):
        ModelTrainingConfig.from_dict({"variant": "dm", "batch": 3})
    with pytest.raises(ValueError, match="unknown model"):
        ModelTrainingConfig(variant="cdm")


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
