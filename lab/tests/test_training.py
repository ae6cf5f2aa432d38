"""The training loop, the run pipeline and the runner: resume after SIGKILL, determinism, Ray."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from tennis2d.cli import main
from tennis2d.metrics import evaluate
from tennis2d.policies import RandomPolicy
from tennis2d_lab.experiments import rl, tables
from tennis2d_lab.experiments.runner import Run, run_all, run_dir

TINY_AGENT = {"hidden": [32, 32], "batch_size": 16, "learning_starts": 16, "random_steps": 20}


def _tiny(**kw):
    cfg = {"task": "serve", "episodes": 8, "eval_every": 4, "eval_episodes": 3,
           "final_eval_episodes": 5, "checkpoint_every": 2, "agent": TINY_AGENT}  # fmt: skip
    return {**cfg, **kw}


# Not pytest.importorskip: importing ray here, before start_local_ray sets its switch, would bind
# the test's Ray instance to the network interface (and warn).
needs_ray = pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="needs ray")


def _same_weights(a: Path, b: Path) -> bool:
    sa = torch.load(a, weights_only=True)["agents"]
    sb = torch.load(b, weights_only=True)["agents"]
    return all(
        torch.equal(x, y)
        for name in sa
        for x, y in zip(sa[name]["actor"].values(), sb[name]["actor"].values(), strict=True)
    )


def test_same_seed_same_run_bit_for_bit(tmp_path):
    r1 = rl.execute(Run("a", _tiny()), tmp_path / "a")
    r2 = rl.execute(Run("b", _tiny()), tmp_path / "b")
    assert (tmp_path / "a" / "episodes.csv").read_text() == (
        tmp_path / "b" / "episodes.csv"
    ).read_text()
    assert _same_weights(tmp_path / "a" / "best.pt", tmp_path / "b" / "best.pt")
    assert r1["evaluations"] == r2["evaluations"]
    r3 = rl.execute(Run("c", _tiny(seed=1)), tmp_path / "c")
    assert r3["evaluations"] != r1["evaluations"] or not _same_weights(
        tmp_path / "a" / "best.pt", tmp_path / "c" / "best.pt"
    )


def test_every_periodic_evaluation_logs_the_learners_instruments(tmp_path):
    result = rl.execute(Run("a", _tiny(final_eval_seed=3_000_000)), tmp_path / "a")
    rows = result["periodic"]
    assert [r["episode"] for r in rows] == [0, 4, 8]
    for r in rows:
        assert r["q_overestimate"] == pytest.approx(r["q_first"] - r["return_mean"])
        assert r["return_mean"] == pytest.approx(r["AR"])
        assert 0.0 <= r["saturated"] <= 1.0 and r["preact_abs"] > 0.0
    assert abs(rows[0]["q_first"]) < 0.05  # untrained: the critic's ±3e-3 head
    # the final evaluation played the tuning range, not the protocol's episodes 0-4
    protocol = rl.execute(Run("b", _tiny()), tmp_path / "b")
    assert protocol["periodic"] == rows  # same training, same periodic episodes
    assert protocol["evaluations"]["in"]["by_target"] != result["evaluations"]["in"]["by_target"]


def test_a_finished_run_records_its_compute_and_cpu_model(tmp_path):
    results, failures = run_all([Run("r", _tiny(episodes=2, eval_every=0))], rl.execute,
                                tmp_path, workers=1, progress=False)  # fmt: skip
    assert not failures and list(results) == ["r"]
    compute = json.loads((tmp_path / "runs" / "r" / "result.json").read_text())["compute"]
    assert compute["wall_seconds"] > 0 and compute["cpu_seconds"] > 0
    assert compute["cpu_model"] and compute["cpu_model"] != "unknown"


def test_a_resumed_run_counts_the_compute_of_the_processes_before_it(tmp_path):
    run = Run("r", _tiny(episodes=2, eval_every=0))
    run_all([run], rl.execute, tmp_path, workers=1, progress=False)
    out = run_dir(tmp_path, run)
    first = json.loads((out / "result.json").read_text())
    assert "this_process" not in first["compute"]  # one process did it all
    assert first["train"]["train_cpu_seconds"] > 0 and "earlier_compute" not in first
    # Its earlier processes trained for an hour (wall) and 50 min (CPU) up to the checkpoint;
    # the next process finds the checkpoint at the last episode and only evaluates.
    state = torch.load(out / "checkpoint.pt", weights_only=True)
    torch.save(state | {"elapsed": 3600.0, "cpu_elapsed": 3000.0}, out / "checkpoint.pt")
    (out / "result.json").unlink()
    run_all([run], rl.execute, tmp_path, workers=1, progress=False)
    again = json.loads((out / "result.json").read_text())
    compute, this = again["compute"], again["compute"]["this_process"]
    assert compute["wall_seconds"] == pytest.approx(3600.0 + this["wall_seconds"], abs=0.002)
    assert compute["cpu_seconds"] == pytest.approx(3000.0 + this["cpu_seconds"], abs=0.002)
    assert 0 < this["wall_seconds"] < 600
    assert again["train"]["train_seconds"] == 3600.0
    assert again["train"]["train_cpu_seconds"] == 3000.0
    assert again["evaluations"] == first["evaluations"]
    # A checkpoint from before CPU seconds were kept: its wall seconds stand in for them.
    state.pop("cpu_elapsed")
    torch.save(state | {"elapsed": 1800.0}, out / "checkpoint.pt")
    (out / "result.json").unlink()
    run_all([run], rl.execute, tmp_path, workers=1, progress=False)
    old = json.loads((out / "result.json").read_text())["compute"]
    this = old["this_process"]
    assert old["cpu_seconds"] == pytest.approx(1800.0 + this["cpu_seconds"], abs=0.002)


def test_a_sweep_resumes_its_part_way_runs_first_the_furthest_along_first(tmp_path):
    runs = [Run(f"serve-plain-seed{i}", _tiny(seed=i)) for i in range(4)]
    twin = Run("serve-gp-seed0", _tiny(goal_calibration={"episodes": 32, "fit_steps": 30}))
    for run, episodes in ((runs[1], 40), (runs[3], 900), (twin, 950)):
        out = run_dir(tmp_path, run)
        out.mkdir(parents=True)
        (out / "checkpoint.pt").write_bytes(b"")
        (out / "episodes.csv").write_text("episode\n" + "".join(f"{e}\n" for e in range(episodes)))
    # logs without a checkpoint are an earlier start that cannot continue: plan order
    run_dir(tmp_path, runs[2]).mkdir(parents=True)
    (run_dir(tmp_path, runs[2]) / "episodes.csv").write_text("episode\n1\n2\n")
    order = tables.run_order([twin, *runs], tmp_path)
    assert [r.id for r in order] == [runs[3].id, runs[1].id, runs[0].id, runs[2].id, twin.id]


def test_a_phase_row_starts_from_its_plain_twins_training_to_the_same_numbers(tmp_path):
    plain = Run("serve-plain-seed0", _tiny())
    gp = Run("serve-gp-seed0", _tiny(goal_calibration={"episodes": 32, "fit_steps": 30}))
    assert tables.run_order([gp, plain], tmp_path) == [plain, gp]
    alone, failures = run_all([gp], tables.execute, tmp_path / "alone", workers=1,
                              progress=False)  # fmt: skip
    assert not failures
    both, failures = run_all([plain, gp], tables.execute, tmp_path / "both", workers=1,
                             progress=False)  # fmt: skip
    assert not failures
    shared, trained = both[gp.id], alone[gp.id]
    assert shared["train"]["trained_by"] == plain.id and "trained_by" not in trained["train"]
    assert shared["evaluations"] == trained["evaluations"]
    timing = {"train_seconds", "train_cpu_seconds", "trained_by", "seconds"}

    def untimed(train):
        return {k: untimed(v) if isinstance(v, dict) else v
                for k, v in train.items() if k not in timing}  # fmt: skip

    assert untimed(shared["train"]) == untimed(trained["train"])  # the calibrator's figures too
    runs = tmp_path / "both" / "runs"
    for name in ("episodes.csv", "evals.csv"):
        assert (runs / gp.id / name).read_text() == (runs / plain.id / name).read_text()
    # Its record counts the phase and the evaluations, not the twin's training again.
    assert "this_process" not in shared["compute"]
    # Started again (the mark kept): still the twin's training, not trained a second time.
    (runs / gp.id / "result.json").unlink()
    again, _ = run_all([gp], tables.execute, tmp_path / "both", workers=1, progress=False)
    assert again[gp.id]["train"]["trained_by"] == plain.id
    assert again[gp.id]["evaluations"] == trained["evaluations"]
    # A copy cut short (the mark and logs there, not yet the checkpoint) is made again.
    (runs / gp.id / "checkpoint.pt").unlink()
    (runs / gp.id / "result.json").unlink()
    again, _ = run_all([gp], tables.execute, tmp_path / "both", workers=1, progress=False)
    assert again[gp.id]["train"]["trained_by"] == plain.id
    assert again[gp.id]["evaluations"] == trained["evaluations"]
    assert not list((runs / gp.id).glob("restarted-*"))  # nothing set aside: it did not train
    # No finished twin (or a start of its own): it trains itself.
    assert tables.start_from_twin(gp, tmp_path / "alone" / "runs" / gp.id) is None


def test_a_run_killed_with_sigkill_resumes_to_the_same_result(tmp_path):
    args = ["train", "counter", "--episodes", "30", "--eval-every", "10", "--eval-episodes", "2",
            "--final-eval-episodes", "5", "--checkpoint-every", "3",
            "--agent", json.dumps(TINY_AGENT)]  # fmt: skip
    assert main([*args, "--out", str(tmp_path / "ref")]) == 0
    cmd = [sys.executable, "-m", "tennis2d.cli", *args, "--out", str(tmp_path / "k")]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt = tmp_path / "k" / "checkpoint.pt"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if ckpt.exists() and torch.load(ckpt, weights_only=True)["episode"] >= 9:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = torch.load(ckpt, weights_only=True)["episode"]
    assert 9 <= done < 30
    assert main([*args, "--out", str(tmp_path / "k")]) == 0  # resumes from the checkpoint
    ref, k = tmp_path / "ref", tmp_path / "k"
    assert not list(k.glob("restarted-*"))  # nothing set aside: it continued
    for name in ("episodes.csv", "evals.csv"):
        assert (k / name).read_text() == (ref / name).read_text(), name
    assert _same_weights(ref / "best.pt", k / "best.pt")
    rk, rr = (
        json.loads((k / "result.json").read_text()),
        json.loads((ref / "result.json").read_text()),
    )
    assert rk["evaluations"] == rr["evaluations"]
    # every process's training seconds are in ``train``; no runner here to count the rest
    assert "earlier_compute" not in rk and rk["train"]["train_cpu_seconds"] > 0


def test_a_checkpoint_of_other_settings_is_refused(tmp_path):
    rl.execute(Run("a", _tiny(episodes=2)), tmp_path)
    with pytest.raises(ValueError, match="other settings"):
        rl.execute(Run("a", _tiny(episodes=2, reward="linear")), tmp_path)


def test_logs_without_a_checkpoint_are_kept_and_the_run_starts_again(tmp_path):
    # A new checkout restores a run's logs but not its git-ignored checkpoint: the restart
    # from episode 0 must not overwrite what the earlier start logged.
    out = tmp_path / "runs" / "a"
    first = rl.execute(Run("a", _tiny(episodes=4)), out)
    logged = (out / "episodes.csv").read_text()
    assert tables.unfinished_state(tmp_path, Run("a", _tiny(episodes=8))) == (
        "not finished yet (checkpoint at episode 4 of 8)"
    )
    (out / "checkpoint.pt").unlink()
    assert "no checkpoint" in tables.unfinished_state(tmp_path, Run("a", _tiny(episodes=8)))
    with pytest.warns(UserWarning, match=r"no checkpoint.pt but logs .*\(4 episodes"):
        again = rl.execute(Run("a", _tiny(episodes=4)), out)
    kept = out / "restarted-1"
    assert (kept / "episodes.csv").read_text() == logged
    assert (kept / "best.pt").exists() and (kept / "evals.csv").exists()
    # It trained again from episode 0, to the same numbers (each episode has its own seed).
    assert (out / "episodes.csv").read_text() == logged
    assert again["evaluations"] == first["evaluations"]
    assert tables.unfinished_state(tmp_path, Run("b", _tiny())) == "not finished yet"


def _rewrite_identity(ckpt: Path, change) -> None:
    state = torch.load(ckpt, weights_only=True)
    identity = json.loads(state["identity"])
    change(identity["meta"])
    state["identity"] = json.dumps(identity, sort_keys=True)
    torch.save(state, ckpt)


def test_a_checkpoint_from_before_a_key_was_added_is_continued_not_refused(tmp_path):
    # A v1 checkpoint written before "relabel" existed means relabel=None: the same run.
    first = rl.execute(Run("a", _tiny(episodes=4)), tmp_path)
    ckpt = tmp_path / "checkpoint.pt"
    _rewrite_identity(ckpt, lambda meta: meta.pop("relabel"))
    again = rl.execute(Run("a", _tiny(episodes=4)), tmp_path)  # restored from episode 4
    assert again["evaluations"] == first["evaluations"]
    # Without env_version it was made under other rules (v0): refused, whatever else matches.
    _rewrite_identity(ckpt, lambda meta: meta.pop("env_version"))
    with pytest.raises(ValueError, match="other settings"):
        rl.execute(Run("a", _tiny(episodes=4)), tmp_path)


def test_unknown_run_config_keys_are_refused():
    with pytest.raises(ValueError, match="unknown run config key"):
        rl.resolve({"task": "serve", "epsiodes": 3})
    with pytest.raises(ValueError, match="unknown style 'he' for task 'rally'"):
        rl.resolve({"task": "rally", "style": "he"})
    assert rl.resolve({"task": "rally"}).agent["tau"] == 0.001  # the thesis's rally τ
    assert main(["train", "serve", "--out", "/tmp/never", "--agent", '{"nope": 1}']) == 2


def test_rally_trains_two_independent_agents(tmp_path):
    cfg = {"task": "rally", "episodes": 2, "eval_every": 1, "eval_episodes": 1,
           "final_eval_episodes": 2, "max_cycles": 60, "agent": TINY_AGENT}  # fmt: skip
    result = rl.execute(Run("r", cfg), tmp_path)
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    a0, a1 = state["agents"]["player_0"], state["agents"]["player_1"]
    assert a0["buffer"]["size"] == a1["buffer"]["size"] > 0  # one buffer each
    w0, w1 = a0["actor"]["net.0.weight"], a1["actor"]["net.0.weight"]
    assert not torch.equal(w0, w1)  # separate networks (seeded apart)
    assert "average_hits" in result["evaluations"]["in"]


def test_cli_train_evaluate_record_with_checkpoint(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "smash", "--episodes", "3", "--eval-every", "2", "--eval-episodes", "2",
                 "--final-eval-episodes", "3", "--agent", json.dumps(TINY_AGENT),
                 "--out", str(out)]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["evaluate", "smash", "--checkpoint", str(out), "--episodes", "4", "--json"]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["episodes"] == 4 and 0 <= m["SR"] <= 100
    # the last checkpoint's policy, beside the kept one
    assert main(["evaluate", "smash", "--checkpoint", str(out), "--model", "last",
                 "--episodes", "2", "--json"]) == 0  # fmt: skip
    assert json.loads(capsys.readouterr().out)["policy"].endswith(", last")
    assert main(["evaluate", "smash", "--model", "last"]) == 2  # no --checkpoint to pick from
    assert main(["evaluate", "serve", "--checkpoint", str(out)]) == 2  # wrong task: clear error
    gif = tmp_path / "smash.gif"
    assert main(["record", "smash", "--checkpoint", str(out), "--out", str(gif)]) == 0
    assert gif.stat().st_size > 1000


@needs_ray
def test_ray_backend_runs_and_skips_finished_runs(tmp_path):
    runs = [Run(f"serve-rbf-seed{s}", _tiny(episodes=2, seed=s)) for s in range(2)]
    results, failures = run_all(
        runs, tables.execute, tmp_path, workers=2, progress=False, backend="ray"
    )
    assert not failures and set(results) == {r.id for r in runs}
    for r in runs:
        assert (tmp_path / "runs" / r.id / "result.json").exists()
        assert (tmp_path / "runs" / r.id / "best.pt").exists()
    local, _ = run_all(runs, tables.execute, tmp_path, workers=1, progress=False)
    assert local == results  # nothing re-ran: the finished files were read back


@needs_ray
def test_a_local_ray_instance_listens_on_the_loopback_address_only_and_is_not_niced():
    # A fresh interpreter: the switch Ray reads at import must not be pre-empted by this one.
    # Ray's default would run the workers at niceness +15, starved by any busy process.
    probe = (
        "import os\n"
        "from tennis2d_lab.experiments.ray_backend import start_local_ray\n"
        "start_local_ray(1)\n"
        "import ray\n"
        "print(ray.util.get_node_ip_address())\n"
        "print(ray.nodes()[0]['NodeManagerAddress'])\n"
        "print(ray.get(ray.remote(lambda: os.nice(0)).remote()) - os.nice(0))\n"
        "ray.shutdown()\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=240, check=True
    ).stdout.split()
    assert out[-3:] == ["127.0.0.1", "127.0.0.1", "0"]


@pytest.mark.slow
def test_ddpg_learns_serve_on_at_least_one_of_four_seeds(tmp_path):
    # The thesis's DDPG, defaults unchanged, 200 training episodes, four seeds on two workers
    # (about three minutes on 2 cores). A trained agent's numbers differ a lot between CPUs
    # (float rounding, then chaos), and at 200 episodes a third of the seeds have not learnt
    # yet: six seeds measured on a 2-core AMD EPYC gave AR 0.71, 0.12, 0.09, 0.46, 0.39, 0.66
    # against the random policy's 0.10. So the test asks what a broken learner can never do and
    # a working one does on any CPU bar a ~1 % draw (all four seeds late): the best seed beats
    # random by 0.25 AR and 25 net-pass points. See docs/design.md, "Tests that train".
    base = {"task": "serve", "episodes": 200, "eval_every": 25, "eval_episodes": 20,
            "final_eval_episodes": 100}  # fmt: skip
    runs = [Run(f"serve-ddpg-seed{s}", {**base, "seed": s}) for s in range(4)]
    results, failures = run_all(runs, tables.execute, tmp_path, workers=2, progress=False)
    assert not failures, failures
    finals = [results[r.id]["evaluations"]["in"] for r in runs]
    env = rl.make_env(rl.resolve(base))
    rand = evaluate(RandomPolicy(env.action_space, 0), env, 100, seed=0)
    best = max(finals, key=lambda m: m["AR"])
    assert best["AR"] >= rand["AR"] + 0.25, ([m["AR"] for m in finals], rand["AR"])
    assert best["NPR"] >= rand["NPR"] + 25, ([m["NPR"] for m in finals], rand["NPR"])
    assert all(np.isfinite(m["AR"]) for m in finals)


def test_watch_writes_a_gif_of_each_shipped_agent(tmp_path, capsys):
    shipped = sorted(p.name for p in (rl.PRETRAINED / "agents").glob("*") if p.is_dir())
    assert {"counter", "smash"} <= set(shipped)
    for task in shipped:
        gif = tmp_path / f"{task}.gif"
        # a rally shown for 2 s (30 frames): a shipped rally goes on for minutes
        short = ["--max-cycles", "30"] if task == "rally" else []
        assert main(["watch", task, "--out", str(gif), "--episodes", "1", *short]) == 0
        assert gif.stat().st_size > 1000
        # Shipped files are small and load safely.
        assert (rl.PRETRAINED / "agents" / task / "best.pt").stat().st_size < 4_000_000
    with pytest.raises(SystemExit):
        main(["watch", "tennis"])  # an unknown task: argparse's error, exit status 2
    assert main(["watch", "serve", "--out", str(tmp_path / "x.gif"), "--max-cycles", "5"]) == 2


def test_a_changed_spec_sets_the_old_run_aside_and_starts_afresh(tmp_path):
    old = Run("serve-rbf-seed0", _tiny(episodes=2))
    run_all([old], tables.execute, tmp_path, workers=1, progress=False)
    new = Run("serve-rbf-seed0", _tiny(episodes=3))
    results, failures = run_all([new], tables.execute, tmp_path, workers=1, progress=False)
    assert not failures and results[new.id]["train"]["episodes"] == 3
    stale = tmp_path / "runs" / "serve-rbf-seed0.stale-1"
    assert json.loads((stale / "result.json").read_text())["config"] == old.config  # kept


def test_cli_errors_are_clear(tmp_path, capsys):
    assert main(["evaluate", "counter", "--checkpoint", str(tmp_path / "none")]) == 2
    assert "no run.json" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["train", "serve", "--out", str(tmp_path / "x"), "--agent", "[1]"])
    assert "JSON object" in capsys.readouterr().err
    assert main(["train", "serve", "--out", str(tmp_path / "x"), "--finetune"]) == 2
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "run.json").write_text(json.dumps({"task": "serve"}))
    (bad / "best.pt").write_bytes(b"\x00garbage")
    assert main(["evaluate", "serve", "--checkpoint", str(bad)]) == 2
    assert "not a readable tennis2d checkpoint" in capsys.readouterr().err


def test_a_finished_run_given_a_post_training_phase_continues_without_training_again(tmp_path):
    first = rl.execute(Run("a", _tiny(episodes=4)), tmp_path)
    episodes, best = (tmp_path / "episodes.csv").read_text(), (tmp_path / "best.pt").read_bytes()
    calibrated = _tiny(episodes=4, goal_calibration={"episodes": 32, "fit_steps": 10})
    again = rl.execute(Run("a", calibrated), tmp_path)
    assert (tmp_path / "episodes.csv").read_text() == episodes  # not one more training episode
    assert (tmp_path / "best.pt").read_bytes() == best
    assert again["train"]["episodes"] == first["train"]["episodes"] == 4
    assert again["train"]["calibration"]["episodes"] == 32  # the phase ran, on the same policy
    assert json.loads((tmp_path / "run.json").read_text())["goal_calibration"]["episodes"] == 32
    # what shapes training still must match
    with pytest.raises(ValueError, match="other settings"):
        rl.execute(Run("a", _tiny(episodes=4, seed=3)), tmp_path)


def test_train_flags_are_made_from_the_config_fields():
    from tennis2d.cli import build_parser
    from tennis2d_lab.cli import train_config

    def config(*flags: str) -> dict:
        return train_config(build_parser().parse_args(["train", "serve", "--out", "x", *flags]))

    assert config() == {"task": "serve"}  # nothing given: every default is the config's
    got = config(
        "--algo",
        "ddpg",
        "--distance-scale",
        "100",
        "--final-eval-seed",
        "3000000",
        "--dynamics",
        "extrapolation",
        "--court",
        '{"max_torque": 30000}',
        "--agent.hidden",
        "[64, 32]",
        "--agent.value-bounds",
        "[0, 1]",
        "--agent.noise-sigma",
        "0.2",
        "--agent",
        '{"tau": 0.02, "noise_sigma": 0.9}',
    )
    assert got == {"task": "serve", "algo": "ddpg", "distance_scale": 100.0,
                   "final_eval_seed": 3_000_000, "dynamics": "extrapolation",
                   "court": {"max_torque": 30000},
                   "agent": {"tau": 0.02, "noise_sigma": 0.2, "hidden": [64, 32],
                             "value_bounds": [0, 1]}}  # fmt: skip
    resolved = rl.resolve(got)  # the flags' values are the config's own types
    assert resolved.agent["hidden"] == [64, 32] and resolved.evaluation.final_seed == 3_000_000
    assert config("--self-play", "--augment", "dm", "--finetune")["augment"] == {
        "predictor": "dm", "finetune": True}  # fmt: skip
    # every run config key but the fixed ones has a flag, and every agent field of every algo
    from tennis2d.validation import field_names
    from tennis2d_lab.agents import ALGOS
    from tennis2d_lab.experiments.config import RunConfig

    parsed = build_parser().parse_args(["train", "serve", "--out", "x"])
    made = {key for _where, key in parsed.config_flags.values()}
    assert set(RunConfig.keys()) - made == {"task", "agent", "augment", "env_version"}
    assert {f for a in ALGOS.values() for f in field_names(a.config_class)} <= made
    # a value of the wrong type, and a field the chosen algorithm does not have
    with pytest.raises(SystemExit):  # argparse refuses it, saying why
        main(["train", "serve", "--out", "x", "--agent.batch-size", "many"])
    with pytest.raises(ValueError, match=r"unknown SACConfig key\(s\) \['noise_sigma'\]"):
        rl.resolve(config("--algo", "sac", "--agent.noise-sigma", "0.2"))
