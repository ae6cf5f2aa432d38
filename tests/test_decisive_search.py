"""The decision-time search at the hit: its models, its search, the run's search phase."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tennis2d.agents.decisive_search import (
    DecisiveSearch,
    DecisiveSearchConfig,
    SearchedPolicy,
    search,
)
from tennis2d.cli import main
from tennis2d.experiments import rl
from tennis2d.experiments.decisive import SEARCH_FILE, collect, fit_search, load_search
from tennis2d.experiments.runner import Run
from tennis2d.metrics import evaluate
from tennis2d.policies import HeuristicPolicy

SMALL = {"fit_steps": 600, "candidates": 64, "hidden": [64, 64], "classifier_hidden": [32]}


def _synthetic(n: int, rng: np.random.Generator):
    # The deciding step is where obs[0] > 0.5; there the goal achieved is 0.4·a₀ + 0.2·obs[1].
    obs = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
    act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
    deciding = obs[:, 0] > 0.5
    achieved = np.where(deciding, 0.4 * act[:, 0] + 0.2 * obs[:, 1], np.nan)
    return obs, act, deciding, achieved


def test_search_aims_only_at_the_deciding_step_and_picks_the_nearest_predicted_goal():
    def read(obs, actions):  # goal 0.4 + 1.0·a₀, the step decided while |a₁| < 0.5
        return actions[:, 1].abs() < 0.5, 0.4 + 1.0 * actions[:, 0]

    g = torch.Generator().manual_seed(0)
    action = np.array([0.0, 0.4], np.float32)  # achieves 0.4, aimed at 0.43
    picked = search(read, np.zeros(3), action, 0.43, 0.5, 256, g)
    assert abs(0.4 + picked[0] - 0.43) < 0.01 and abs(picked[1]) < 0.5
    assert np.all(np.abs(picked - action) <= 0.5 + 1e-6)
    far = search(read, np.zeros(3), action, 5.0, 0.2, 256, g)  # out of reach: the edge
    assert 0.18 < far[0] <= 0.2
    other = np.array([0.0, 0.9], np.float32)  # not the deciding step: played unchanged
    assert np.array_equal(search(read, np.zeros(3), other, 0.43, 0.5, 256, g), other)


def test_fitted_models_learn_the_deciding_step_and_its_goal():
    obs, act, deciding, achieved = _synthetic(6000, np.random.default_rng(0))
    config = DecisiveSearchConfig(**{**SMALL, "fit_steps": 1500, "radius": 0.5})
    searcher = DecisiveSearch(3, 2, goal_index=2, config=config, seed=0)
    figures = searcher.fit(obs, act, deciding, achieved, torch.Generator().manual_seed(0))
    # Goals spread over ±0.6 (std ~0.25): the held-out error is a small fraction of that.
    assert figures["held_out_median_error"] < 0.03
    assert figures["gate_read_as_gate"] > 0.95 and figures["others_read_as_gate"] < 0.05
    # A deciding observation aiming at 0.1 (its entry 2): the searched action achieves it.
    o = np.array([0.9, 0.5, 0.1], np.float32)
    a = searcher.act(o, np.array([0.4, 0.0], np.float32), torch.Generator().manual_seed(1))
    assert abs(0.4 * a[0] + 0.2 * 0.5 - 0.1) < 0.03  # from 0.26 before the search
    # Elsewhere the policy's action stands.
    elsewhere = np.array([0.6, 0.0], np.float32)
    assert np.array_equal(searcher.act(np.array([0.0, 0.5, 0.1]), elsewhere,
                                       torch.Generator()), elsewhere)  # fmt: skip
    # Saved as tensors and loaded, it acts the same.
    twin = DecisiveSearch(3, 2, goal_index=2, config=config, seed=5)
    twin.load_state_dict(searcher.state_dict())
    g1, g2 = torch.Generator().manual_seed(3), torch.Generator().manual_seed(3)
    assert np.array_equal(twin.act(o, elsewhere, g1), searcher.act(o, elsewhere, g2))


def test_bad_data_and_config_are_refused():
    obs, act, deciding, achieved = _synthetic(200, np.random.default_rng(1))
    searcher = DecisiveSearch(3, 2, 2, DecisiveSearchConfig(**SMALL))
    g = torch.Generator()
    with pytest.raises(RuntimeError, match="before fit"):
        searcher.act(obs[0], act[0], g)
    with pytest.raises(ValueError, match="expected observations"):
        searcher.fit(obs[:, :2], act, deciding, achieved, g)
    with pytest.raises(ValueError, match="only deciding steps"):
        searcher.fit(obs, act, np.zeros_like(deciding), achieved, g)
    bad = obs.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        searcher.fit(bad, act, deciding, achieved, g)
    with pytest.raises(ValueError, match="too little"):
        searcher.fit(obs, act, deciding, np.full(len(obs), np.nan), g)
    for wrong in ({"radius": 0.0}, {"candidates": 1}, {"episodes": 0}, {"noise": float("nan")}):
        with pytest.raises(ValueError, match="decisive_search"):
            DecisiveSearchConfig(**wrong)
    with pytest.raises(ValueError, match="unknown DecisiveSearchConfig key"):
        rl.resolve({"task": "serve", "decisive_search": {"radus": 0.5}})
    with pytest.raises(ValueError, match="step-by-step style"):
        rl.resolve({"task": "serve", "style": "swing", "decisive_search": {}})
    with pytest.raises(ValueError, match="step-by-step style"):
        rl.resolve({"task": "rally", "decisive_search": {}})


def test_search_phase_records_each_first_hit_and_fits_a_search_that_keeps_hitting(tmp_path):
    # The oracle plays the policy's half (it hits every serve); an untrained agent explores.
    cfg = rl.resolve({"task": "serve", "algo": "sac", "seed": 3,
                      "decisive_search": {**SMALL, "episodes": 24, "noise": 0.05}})  # fmt: skip
    env = rl.make_env(cfg)
    oracle = HeuristicPolicy(env, seed=0)

    def play(episodes):  # a fresh oracle and agent: their random streams from the start
        (explorer,) = rl.make_agents(cfg, env, device="cpu").values()
        return collect(cfg, HeuristicPolicy(env, seed=0), explorer, episodes, 0.05, env=env)

    obs, act, deciding, achieved = first = play(6)
    # Every step up to the first hit, the hit the last recorded of its episode: the oracle's
    # three serves all hit (its noise may send one into the net: a hit with no landing), so
    # at least three deciding steps, never two in a row, only they labelled.
    assert deciding.sum() >= 3 and np.all(np.diff(np.flatnonzero(deciding)) > 1)
    assert np.all(np.isnan(achieved[~deciding])) and np.isfinite(achieved).sum() >= 1
    assert all(np.array_equal(x, y, equal_nan=True) for x, y in zip(first, play(6), strict=True))
    (explorer,) = rl.make_agents(cfg, env, device="cpu").values()
    figures = fit_search(cfg, tmp_path, oracle, explorer, env=env)
    assert figures["fitted"] == 1.0 and figures["episodes"] == 24.0
    assert 0.0 < figures["held_out_median_error_px"] < 400.0
    searcher = load_search(cfg, tmp_path, explorer.obs_dim, explorer.act_dim)
    metrics = evaluate(SearchedPolicy(oracle, searcher), env, 4, seed=0)
    assert metrics["HR"] == 100.0  # candidates not read as a hit are never played


def test_a_run_with_a_search_phase_fits_it_once_and_resumes_to_the_same_result(tmp_path):
    tiny = {"hidden": [32, 32], "batch_size": 16, "learning_starts": 16, "random_steps": 20}
    config = {"task": "serve", "algo": "sac", "episodes": 6, "eval_every": 3, "eval_episodes": 2,
              "final_eval_episodes": 3, "checkpoint_every": 2, "agent": tiny,
              "decisive_search": {**SMALL, "episodes": 8}}  # fmt: skip
    first = rl.execute(Run("s", config), tmp_path)
    search = first["train"]["search"]
    assert search["episodes"] == 8.0 and search["fitted"] in (0.0, 1.0)
    saved = (tmp_path / SEARCH_FILE).read_bytes()
    again = rl.execute(Run("s", config), tmp_path)  # finished: trains nothing, refits nothing
    assert (tmp_path / SEARCH_FILE).read_bytes() == saved
    assert again["evaluations"] == first["evaluations"] and again["train"]["search"] == search


def test_a_search_fitted_afterwards_leaves_the_run_as_it_was(tmp_path, capsys):
    tiny = {"hidden": [32, 32], "batch_size": 16, "learning_starts": 16, "random_steps": 20}
    config = {"task": "serve", "algo": "sac", "episodes": 4, "eval_every": 2, "eval_episodes": 2,
              "final_eval_episodes": 3, "checkpoint_every": 2, "agent": tiny}  # fmt: skip
    run = tmp_path / "run"
    trained = rl.execute(Run("r", config), run)
    before = sorted(p.name for p in run.iterdir())
    out = tmp_path / "search"
    result = rl.searched_evaluation(run, out, {**SMALL, "episodes": 6}, episodes=3)
    assert sorted(p.name for p in run.iterdir()) == before  # nothing written into the run
    assert (out / SEARCH_FILE).exists() and (out / "result.json").exists()
    # The plain policy replays the run's own final evaluation (its first 3 episodes).
    assert result["plain"]["SR"] == trained["evaluations"]["in"]["SR"]
    assert result["plain"]["episodes"] == 3 and result["search"]["episodes"] == 6.0
    assert ("searched" in result) == bool(result["search"]["fitted"])
    # The same directory again with other settings: refused, not mixed with the saved search.
    with pytest.raises(ValueError, match="other decisive_search settings"):
        rl.searched_evaluation(run, out, {**SMALL, "episodes": 6, "radius": 0.2}, episodes=3)
    assert main(["search", str(tmp_path / "nowhere"), "--out", str(out)]) == 2
    assert "no run.json" in capsys.readouterr().err


def test_the_landed_gate_keeps_out_actions_that_achieve_nothing():
    # As _synthetic, but a deciding step with a₁ > 0.3 achieves nothing (a ball in the net),
    # and the goal would be nearest the target exactly there: a₁ raises the goal by 0.3·a₁.
    rng = np.random.default_rng(2)
    obs, act, deciding, _ = _synthetic(8000, rng)
    achieved = np.where(deciding & (act[:, 1] <= 0.3), 0.4 * act[:, 0] + 0.3 * act[:, 1], np.nan)
    o = np.array([0.9, 0.0, 0.55], np.float32)  # deciding, aimed at 0.55: beyond a₀ alone
    start = np.array([0.9, 0.0], np.float32)  # achieves 0.36
    picks = {}
    for gate in ("hit", "landed"):
        config = DecisiveSearchConfig(**{**SMALL, "fit_steps": 1500, "gate": gate})
        searcher = DecisiveSearch(3, 2, goal_index=2, config=config, seed=0)
        searcher.fit(obs, act, deciding, achieved, torch.Generator().manual_seed(0))
        picks[gate] = searcher.act(o, start, torch.Generator().manual_seed(1))
    assert picks["landed"][1] <= 0.35  # it stays where balls land
    assert picks["hit"][1] > picks["landed"][1]  # the hit gate reaches into the net for it


def test_an_ensemble_scores_by_its_worst_member_and_one_model_saves_as_before():
    obs, act, deciding, achieved = _synthetic(3000, np.random.default_rng(3))
    one = DecisiveSearch(3, 2, 2, DecisiveSearchConfig(**SMALL))
    assert not any(k.startswith("more_regressions") for k in one.state_dict())
    config = DecisiveSearchConfig(**{**SMALL, "ensemble": 3})
    searcher = DecisiveSearch(3, 2, goal_index=2, config=config, seed=0)
    searcher.fit(obs, act, deciding, achieved, torch.Generator().manual_seed(0))
    o = np.array([0.9, 0.5, 0.1], np.float32)
    deciding_read, goals = searcher.read(o, torch.tensor([[0.0, 0.0], [0.5, 0.0]]))
    assert goals.shape == (3, 2) and bool(deciding_read.all())
    assert not torch.equal(goals[0], goals[1])  # members differ (their data and weights)
    assert torch.allclose(goals, torch.tensor([[0.1, 0.3]]).expand(3, 2), atol=0.05)

    def read(_obs, actions):  # two models: one right, one wrong by +0.5 for a₀ > 0
        truth = actions[:, 0]
        return torch.ones(len(actions), dtype=torch.bool), torch.stack(
            [truth, truth + 0.5 * (actions[:, 0] > 0)]
        )

    picked = search(read, o, np.array([0.1, 0.0], np.float32), 0.2, 0.5, 256,
                    torch.Generator().manual_seed(0))  # fmt: skip
    assert picked[0] <= 0.0  # the worst case keeps off where the models disagree
