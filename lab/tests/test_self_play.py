"""Self-play in the rally: one learner plays both sides and stores both players' transitions."""

import pytest


def test_self_play_is_one_learner_for_both_sides_with_both_players_transitions(tmp_path):
    from tennis2d_lab.agents.agent_training import AgentTrainingConfig, train_agents
    from tennis2d_lab.experiments import rl

    small = {"hidden": [32, 32], "batch_size": 16, "random_steps": 40}
    cfg = rl.resolve(
        {"task": "rally", "algo": "sac", "self_play": True, "max_cycles": 120, "agent": small}
    )
    assert cfg.mirror and cfg.to_dict()["self_play"] is True
    assert "mirror" not in rl.resolve({"task": "rally"}).to_dict()  # older configs unchanged
    env = rl.make_env(cfg)
    agents = rl.make_agents(cfg, env)
    assert agents["player_0"] is agents["player_1"]
    summary = train_agents(
        env, agents, AgentTrainingConfig(episodes=4, eval_every=0, checkpoint_every=2,
                                         tensorboard=False, progress=False),
        tmp_path, meta=cfg.to_dict(),
    )  # fmt: skip
    shared = agents["player_0"]
    lengths = [
        int(line.split(",")[1]) for line in (tmp_path / "episodes.csv").read_text().split()[1:]
    ]
    assert len(shared.buffer) == 2 * sum(lengths) == summary["steps"]  # both sides, one buffer
    with pytest.raises(ValueError, match="for the rally"):
        rl.resolve({"task": "serve", "self_play": True})
