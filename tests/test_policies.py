"""The heuristic solves every task far better than random; metrics and evaluation."""

import numpy as np
import pytest

from tennis2d.envs import Tennis2DEnv
from tennis2d.metrics import evaluate
from tennis2d.physics import Physics
from tennis2d.policies import CEMPlanner, HeuristicPolicy, RallyHeuristic, RandomPolicy
from tennis2d.rally_v0 import parallel_env


@pytest.mark.parametrize(("task", "min_sr"), [("serve", 50.0), ("counter", 30.0), ("smash", 50.0)])
def test_heuristic_beats_random_by_a_wide_margin(task, min_sr):
    env = Tennis2DEnv(task)
    episodes = 10  # SR measured over 30 episodes: serve 80 %, counter 67 %, smash 90 %
    heuristic = evaluate(HeuristicPolicy(env), env, episodes, seed=100)
    random = evaluate(RandomPolicy(env.action_space, seed=0), env, episodes, seed=100)
    assert heuristic["SR"] >= min_sr
    assert heuristic["SR"] >= random["SR"] + 30.0
    assert heuristic["NPR"] >= 80.0 and heuristic["HR"] >= 90.0
    assert heuristic["AR"] > random["AR"] + 0.4


def test_heuristic_plans_play_out_exactly_as_simulated():
    env = Tennis2DEnv("serve")
    policy = HeuristicPolicy(env, n_samples=32, iterations=3)
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        done = False
        while not done:
            obs, reward, term, trunc, info = env.step(policy(obs))
            done = term or trunc
        if info["landing_x"] is not None:
            assert abs(info["landing_x"] - info["target_x"]) == pytest.approx(
                policy.expected_cost, abs=1e-9
            )


def test_rally_heuristic_keeps_the_ball_in_play():
    # Capped at 300 control steps (20 s) a rally to keep the suite short; the full rallies are
    # in results/evaluation/rally-heuristic.json.
    env = parallel_env(max_cycles=300)
    heuristic = evaluate(RallyHeuristic(env, n_samples=32, iterations=3), env, 2, seed=0)
    rng = np.random.default_rng(0)

    def random(obs):
        return {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in obs}

    rand = evaluate(random, env, 10, seed=0)
    assert rand["average_hits"] < 1.5
    assert heuristic["average_hits"] >= 4.0
    assert heuristic["average_hits"] >= rand["average_hits"] + 3.0


def _bounds():
    return {"x_ready": (20.0, 300.0), "angle_ready": (-1.0, 1.0), "t_swing": (0, 25),
            "torque": (0.3, 1.0), "force": (-1.0, 1.0)}  # fmt: skip


def test_a_search_where_no_swing_touches_the_ball_gives_up_after_one_iteration():
    physics, scored = Physics(), []

    def never_touches(world, plan):
        scored.append(plan)
        return 2000.0

    planner = CEMPlanner(16, 4, 5, np.random.default_rng(0))
    planner.plan(physics, never_touches, _bounds(), give_up_above=2000.0)
    assert len(scored) == 16
    scored.clear()
    planner.plan(physics, never_touches, _bounds())  # by default every iteration runs
    assert len(scored) == 16 * 5


def test_evaluation_is_reproducible_and_rejects_zero_episodes():
    env = Tennis2DEnv("counter")
    a = evaluate(RandomPolicy(env.action_space, seed=1), env, 20, seed=5)
    b = evaluate(RandomPolicy(env.action_space, seed=1), env, 20, seed=5)
    assert a == b
    assert set(a) >= {"HR", "NPR", "SR", "AR", "episodes", "outcomes"}
    assert sum(a["outcomes"].values()) == 20
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        evaluate(RandomPolicy(env.action_space), env, 0)
