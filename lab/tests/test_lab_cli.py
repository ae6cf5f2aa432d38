"""The lab's commands: evaluate with a checkpoint, reproduce's seed, row settings."""

import json

from tennis2d.cli import main


def test_evaluate_rally_with_a_longer_or_shorter_time_limit(capsys):
    """--max-cycles replaces the rally's time limit for a trained agent: the shipped one keeps
    rally seed 1 going far past 60 control steps (196 returns in the default 3,000)."""
    from tennis2d_lab.experiments.config import PRETRAINED

    agent = str(PRETRAINED / "agents" / "rally")
    argv = ["evaluate", "rally", "--checkpoint", agent, "--seed", "1", "--episodes", "1", "--json"]
    assert main([*argv, "--max-cycles", "60"]) == 0  # 4 s: its first few returns
    out = json.loads(capsys.readouterr().out)
    assert out["outcomes"] == {"time_limit": 1} and 1 <= out["hits"][0] <= 6
    assert main(["evaluate", "serve", "--max-cycles", "100"]) == 2
    assert "rally's time limit" in capsys.readouterr().err


def test_reproduce_seed_sets_table_6_1s_datasets_and_is_refused_for_an_rl_table(capsys, tmp_path):
    out = str(tmp_path / "t")
    assert main(["reproduce", "table-4.1", "--out", out, "--seed", "3", "--report-only"]) == 2
    assert "--seed is the seed of Table 6.1's datasets" in capsys.readouterr().err
    assert main(["reproduce", "all", "--out", out, "--only", "x*"]) == 2
    assert "--only selects runs of one RL table" in capsys.readouterr().err


def test_a_rows_nested_settings_merge_into_its_groups():
    from tennis2d_lab.experiments.table_spec import merge_settings

    group = {"algo": "sac", "agent": {"hidden": [64], "batch_size": 32}, "episodes": 10}
    row = {"agent": {"batch_size": 8}, "episodes": 20}
    merged = merge_settings({"seed": 0}, group, row)
    assert merged == {"seed": 0, "algo": "sac", "agent": {"hidden": [64], "batch_size": 8},
                      "episodes": 20}  # fmt: skip
    assert group["agent"] == {"hidden": [64], "batch_size": 32}  # the layers are left as given
