"""The analysis scripts under ``scripts/`` that read trained agents (their numbers are results,
not tests; what is tested is that they measure what they say)."""

import json
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from conftest import load_script
from tennis2d.experiments.config import PRETRAINED
from tennis2d.experiments.rl import agents_of, read_run_config
from tennis2d.experiments.stack import make_env
from tennis2d.files import load_checkpoint


@pytest.fixture(scope="module")
def critic_probe():
    return load_script("critic_probe")


def test_agreement_reads_a_perfect_and_an_inverted_critic(critic_probe):
    dg = np.array([0.05, -0.02, 0.3, -0.4, 0.01])
    perfect = critic_probe.agreement(dg, 0.5 * dg)  # a critic that sees half of each change
    assert perfect["slope"] == pytest.approx(0.5)
    assert perfect["correlation"] == pytest.approx(1.0)
    assert perfect["sign_agreement"] == 1.0
    inverted = critic_probe.agreement(dg, -dg)
    assert inverted["slope"] == pytest.approx(-1.0) and inverted["sign_agreement"] == 0.0


def test_twin_figures_tell_a_shared_error_from_independent_noise(critic_probe):
    rng = np.random.default_rng(0)
    dg = rng.normal(0.0, 0.1, 4000)
    shared = rng.normal(0.0, 0.1, 4000)  # the same wrong differences in both twins
    same = critic_probe.twin_figures(dg, shared, shared.copy())
    assert same["q1_q2_correlation"] == pytest.approx(1.0)
    assert abs(same["mean_of_twins"]["correlation"]) < 0.1
    # Each twin the truth plus its own noise: the twins barely agree, their mean follows the
    # truth better than either (corr 1/sqrt(1 + 1/2) = 0.82 against 1/sqrt(2) = 0.71).
    own = critic_probe.twin_figures(
        dg, dg + rng.normal(0.0, 0.1, 4000), dg + rng.normal(0.0, 0.1, 4000)
    )
    assert own["q1_q2_correlation"] == pytest.approx(0.5, abs=0.05)
    assert own["mean_of_twins"]["correlation"] == pytest.approx(0.82, abs=0.03)
    assert own["q1"]["correlation"] == pytest.approx(0.71, abs=0.03)


def test_probe_replays_each_perturbed_serve_from_the_same_state(critic_probe):
    # The shipped Serve actor hits the ball; its critic here is untrained (best.pt has none),
    # which the probe must still read without error. Every perturbed replay first replays the
    # unperturbed one exactly (the probe raises otherwise).
    run = PRETRAINED / "agents" / "serve"
    (agent,) = agents_of(load_checkpoint(run / "best.pt")).values()
    env = make_env(read_run_config(run), "train")
    _, actions, episode_return, hit_step = critic_probe.play(env, agent, 0, [], None)
    assert hit_step is not None and episode_return > 0.5  # it serves over the net
    # Replaying the recorded actions, then the policy, reproduces the return exactly.
    assert critic_probe.play(env, agent, 0, actions[:5], actions[5])[2] == episode_return
    figures = critic_probe.probe(env, agent, episodes=2, stride=6)
    assert figures["states"] > 0
    bands = [v["perturbations"] for k, v in figures.items() if k.startswith("|dG| in")]
    assert sum(bands) == figures["all"]["perturbations"] > 0
    assert 0.0 <= figures["all"]["sign_agreement"] <= 1.0
    # SAC's pair of critics: each twin read on the same perturbations.
    twins = figures["twins"]
    assert twins["q1"]["perturbations"] == figures["all"]["perturbations"]
    assert -1.0 <= twins["q1_q2_correlation"] <= 1.0


def test_probe_reads_a_critic_that_knows_the_true_return_as_perfect(critic_probe):
    # A positive control: a "critic" that answers Q(s, a) by replaying the serve from s with
    # a, so that ΔQ = ΔG exactly. The probe must then read slope 1, correlation 1, every sign
    # right and the critic's pick always an improving one: its bookkeeping pairs each ΔQ with
    # its own ΔG.
    run = PRETRAINED / "agents" / "serve"
    (agent,) = agents_of(load_checkpoint(run / "best.pt")).values()
    env = make_env(read_run_config(run), "train")
    replay_env = make_env(read_run_config(run), "train")
    where: dict[bytes, tuple[int, list[np.ndarray]]] = {}
    for seed in range(2):
        observations, actions, _, _ = critic_probe.play(env, agent, seed, [], None)
        for t, obs in enumerate(observations):
            where[np.asarray(obs, np.float32).tobytes()] = (seed, actions[:t])

    class TrueReturn:
        def min(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
            seed, prefix = where[obs[0].numpy().tobytes()]
            returns = [
                critic_probe.play(replay_env, agent, seed, prefix, a.numpy())[2] for a in actions
            ]
            return torch.tensor(returns)

    oracle = SimpleNamespace(act=agent.act, act_dim=agent.act_dim, critic=TrueReturn())
    figures = critic_probe.probe(env, oracle, episodes=2, stride=6)
    assert figures["states"] > 0
    assert figures["all"]["slope"] == pytest.approx(1.0, abs=1e-3)
    assert figures["all"]["correlation"] == pytest.approx(1.0, abs=1e-3)
    assert figures["all"]["sign_agreement"] == 1.0
    assert figures["critic_finds_it"] == 1.0


def test_landing_fit_tells_a_landing_set_by_the_action_from_one_set_by_the_state():
    # Landings 300 + 40·a₀ + 20·s₀ px: with the action as an input the fit is close, without
    # it the action's share (40 px of spread per unit) is left unexplained.
    landing_fit = load_script("landing_fit_probe")
    rng = np.random.default_rng(0)
    observations = rng.uniform(-1, 1, (1500, 6)).astype(np.float32)
    actions = rng.uniform(-1, 1, (1500, 2)).astype(np.float32)
    landings = (300 + 40 * actions[:, 0] + 20 * observations[:, 0]).astype(np.float32)
    with_action, _ = landing_fit.fit_and_test(
        observations, actions, landings, use_action=True, steps=1500
    )
    without, _ = landing_fit.fit_and_test(
        observations, actions, landings, use_action=False, steps=1500
    )
    assert np.median(with_action) < 3.0 < 10.0 < np.median(without)


def test_search_report_reads_each_result_and_one_without_a_search(tmp_path):
    report = load_script("search_report")
    plain = {"SR": 80.0, "NPR": 99.0, "episodes": 1000, "landing_error": {"median": 16.0}}
    searched = {**plain, "SR": 88.5, "landing_error": {"median": 11.25}}
    figures = {"episodes": 1000.0, "labelled": 950.0, "held_out_median_error_px": 8.94}
    for name, result in (
        ("a", {"search": figures, "plain": plain, "searched": searched}),
        ("b", {"search": {"episodes": 1000.0, "labelled": 3.0}, "plain": plain}),
    ):
        (tmp_path / name).mkdir()
        (tmp_path / name / "result.json").write_text(json.dumps(result))
    lines = report.table(tmp_path).splitlines()
    assert len(lines) == 4
    assert lines[2] == ("| a | 1000 | 950 | 8.9 | 1000 | 80.0 → 88.5 | 16.0 → 11.2 | "
                        "99.0 → 99.0 |")  # fmt: skip
    assert "| b | 1000 | 3 | – |" in lines[3] and "(none fitted)" in lines[3]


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
    from tennis2d.experiments.runner import load_result
    from tennis2d.experiments.specs import SPECS
    from tennis2d.experiments.tables import plan_runs, profile_of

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
