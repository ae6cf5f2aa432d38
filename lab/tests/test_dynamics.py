"""Dynamics datasets, losses, models, predictors and their training with resume."""

import math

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
