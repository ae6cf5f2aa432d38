"""The run configuration: one schema, JSON in and out exactly, every bad value refused."""

import json
from pathlib import Path

import pytest

from tennis2d_lab.experiments import tables
from tennis2d_lab.experiments.config import PRETRAINED, Evaluation, RunConfig
from tennis2d_lab.experiments.specs import SPECS

ROOT = Path(__file__).parents[2]


def test_defaults_depend_on_the_task():
    single, rally = RunConfig.from_dict({"task": "serve"}), RunConfig.from_dict({"task": "rally"})
    assert (single.reward, single.evaluation.select_by) == ("rbf", "AR")
    assert (rally.reward, rally.evaluation.select_by) == ("counter_hit", "average_hits")
    assert rally.agent == {"tau": 0.001}  # the thesis's rally τ
    assert RunConfig(task="counter", style="sfe").agent == {"random_steps": 40}


def test_json_form_round_trips_for_every_run_of_every_spec():
    n = 0
    for spec in SPECS.values():
        if spec.kind != "rl":
            continue
        for profile in ("quick", "full"):
            for run in tables.plan_runs(spec, tables.profile_of(spec, profile)):
                cfg = RunConfig.from_dict(run.config)
                assert RunConfig.from_dict(cfg.to_dict()) == cfg
                assert json.loads(json.dumps(cfg.to_dict())) == cfg.to_dict()
                n += 1
    assert n > 400


def test_the_shipped_agents_run_json_is_read_back_unchanged():
    # A checkpoint's identity is its config's JSON form: an unchanged form keeps runs valid.
    files = sorted((PRETRAINED / "agents").glob("*/run.json"))
    assert len(files) == 4
    for path in files:
        stored = json.loads(path.read_text())
        out = RunConfig.from_dict(stored).to_dict()
        assert {k: out[k] for k in stored} == stored  # every stored value kept as it was
        if "env_version" in stored:  # written by this schema (the rally's predates some keys)
            assert out == stored


def test_the_evaluation_keys_map_to_their_part():
    cfg = RunConfig.from_dict({"task": "serve", "eval_every": 10, "eval_episodes": 7,
                               "final_eval_episodes": 30, "select_by": "SR",
                               "evaluations": {"in": None, "out": "extrapolation"}})  # fmt: skip
    assert cfg.evaluation == Evaluation(10, 7, "SR", 30, {"in": None, "out": "extrapolation"})
    assert cfg.to_dict()["eval_episodes"] == 7 and "evaluation" not in cfg.to_dict()


@pytest.mark.parametrize(
    ("config", "message"),
    [
        ({"tsak": "serve"}, r"unknown run config key\(s\) \['tsak'\]; known: \[.*'task'"),
        ({"task": "tennis"}, "unknown task 'tennis'"),
        ({"augment": {"predictor": "true", "kk": 2}}, r"unknown augment key\(s\) \['kk'\]"),
        ({"augment": {"predictor": "true", "finetune": True}}, "cannot be fine-tuned"),
        ({"augment": {"predictor": "nowhere.pt"}}, "no dynamics model"),
        ({"agent": {"lr": 1e-3}}, r"unknown DDPGConfig key\(s\) \['lr'\]"),
        ({"distance_scale": True}, "positive number"),
        ({"distance_scale": float("nan")}, "positive number"),
        ({"episodes": 2.5}, "positive integer"),
        ({"frame_stack": 0}, "positive integer"),
        ({"task": "serve", "self_play": True}, "for the rally"),
        ({"task": "rally", "relabel": "final"}, "single-agent tasks"),
        ({"task": "rally", "style": "sfe"}, "unknown style 'sfe' for task 'rally'"),
        ({"task": "counter", "style": "swings"}, "unknown style 'swings' for task 'counter'"),
        ({"task": "counter", "style": "swing"}, "unknown style 'swing' for task 'counter'"),
        ({"action_repeat": 2}, r"archived option\(s\) \['action_repeat'\]"),
        ({"confirm_eval_episodes": 80}, r"archived option\(s\) \['confirm_eval_episodes'\]"),
        ({"agent": {"n_step": 3}}, r"unknown DDPGConfig key\(s\) \['n_step'\]"),
        ({"task": "rally", "style": "swing"}, "set self_play"),
        ({"select_by": "HR"}, "unknown select_by"),
        ({"env_version": 0}, "env_version"),
        ({"evaluations": {}}, "non-empty"),
        ({"court": {"max_speeed": 200.0}}, r"unknown court key\(s\) \['max_speeed'\]"),
        ({"court": {"max_torque": -1.0}}, "max_torque must be > 0"),
        ({"court": {"max_torque": "strong"}}, "court"),
        ({"court": [1, 2]}, "must be a dict"),
        ({"final_eval_seed": -1}, "final_eval_seed"),
        ({"final_eval_seed": 1.5}, "final_eval_seed"),
        ({"agent": {"value_bounds": [1.0, 0.0]}}, "value_bounds"),
    ],
)
def test_bad_configs_are_refused_with_a_clear_error(config, message):
    with pytest.raises(ValueError, match=message):
        RunConfig.from_dict(config)


def test_court_overrides_reach_the_environment_and_the_json_form():
    from tennis2d_lab.experiments.stack import make_env

    cfg = RunConfig.from_dict({"task": "serve", "court": {"max_angular_speed": 5.0}})
    assert make_env(cfg).unwrapped.court.max_angular_speed == 5.0
    assert cfg.to_dict()["court"] == {"max_angular_speed": 5.0}
    plain = RunConfig.from_dict({"task": "serve"})
    assert "court" not in plain.to_dict() and "final_eval_seed" not in plain.to_dict()
    assert make_env(plain).unwrapped.court.max_angular_speed == 8.0


def test_a_study_profile_plans_its_tuning_seeds_and_episodes():
    spec = SPECS["thesis-ddpg"]
    runs = tables.plan_runs(spec, tables.profile_of(spec, "full"))
    seeds = {RunConfig.from_dict(r.config).seed for r in runs}
    assert seeds == {100, 101}
    assert {RunConfig.from_dict(r.config).evaluation.final_seed for r in runs} == {3_000_000}
    assert all(r.id.endswith(("-seed100", "-seed101")) for r in runs)
    # the thesis tables keep seeds 0-4 and the protocol's evaluation episodes
    table = SPECS["table-4.1"]
    runs = tables.plan_runs(table, tables.profile_of(table, "full"))
    assert {RunConfig.from_dict(r.config).seed for r in runs} == set(range(5))
    assert {RunConfig.from_dict(r.config).evaluation.final_seed for r in runs} == {0}


def test_an_archived_key_at_its_off_value_is_read_as_the_same_run():
    plain = RunConfig.from_dict({"task": "serve"})
    old = RunConfig.from_dict({"task": "serve", "action_repeat": 1, "release_end": False,
                               "decisive_search": None, "confirm_eval_episodes": 0})  # fmt: skip
    assert old == plain and old.to_dict() == plain.to_dict()


def test_the_headline_runs_are_held_out_from_every_other_spec():
    """Their training seeds are ones no other table trains, and their final evaluations start
    past every other table's range (periodic 10**6 + i, tuning 3 * 10**6 + i, thesis 0 + i)."""
    held_out = [name for name, spec in SPECS.items() if getattr(spec, "held_out", False)]
    assert held_out == ["headline", "headline-rally"]
    runs = []
    for name in held_out:
        spec = SPECS[name]
        runs += tables.plan_runs(spec, tables.profile_of(spec, "full"), "full")
    configs = [RunConfig.from_dict(r.config) for r in runs]
    assert {c.seed for c in configs} == set(range(5, 10))
    assert {c.evaluation.final_seed for c in configs} == {7_000_000}
    assert {c.task for c in configs} == {"serve", "counter", "smash", "rally"}
    assert all(set(r.config["evaluations"]) == {"in", "out"} for r in runs)
    # the rally's: the shipped rally agent's run, only its seed and evaluation episodes new
    (shipped,) = [
        r
        for r in tables.plan_runs(
            SPECS["table-7.3"], tables.profile_of(SPECS["table-7.3"], "full"), "full"
        )
        if r.id.endswith("swing-self-play-sac-long-seed0")
    ]
    rally = [r for r in runs if r.config["task"] == "rally"]
    assert len(rally) == 3
    assert all({k for k in shipped.config.keys() | r.config.keys()
                if shipped.config.get(k) != r.config.get(k)} == {"seed", "final_eval_seed"}
               for r in rally)  # fmt: skip
    for name, spec in SPECS.items():
        if name in held_out or spec.kind != "rl":
            continue
        for profile in ("quick", "full"):
            for run in tables.plan_runs(spec, tables.profile_of(spec, profile), profile):
                cfg = RunConfig.from_dict(run.config)
                # the thesis preset is another system (its own world and learner): its seeds
                # 5-9 share nothing with the held-out runs, and the held-out report says so
                assert cfg.seed not in range(5, 10) or cfg.preset == "thesis", (name, run.id)
                last = cfg.evaluation.final_seed + cfg.evaluation.final_episodes
                assert last <= 7_000_000 or cfg.evaluation.final_seed > 7_010_000, (name, run.id)
