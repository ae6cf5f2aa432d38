"""The heuristic solves every task far better than random; metrics and evaluation."""

import numpy as np
import pytest

from tennis2d.envs import Tennis2DEnv
from tennis2d.episodes import play
from tennis2d.metrics import evaluate
from tennis2d.physics import Physics
from tennis2d.policies import CEMPlanner, HeuristicPolicy, RallyHeuristic, RandomPolicy
from tennis2d.rally_v0 import parallel_env
from tennis2d.swings import SwingPlan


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


def test_a_warm_started_search_tries_its_start_first_and_samples_around_it():
    physics, scored = Physics(), []
    start = SwingPlan(160.0, 0.0, 12, 1, 0.6, 0.0)

    def cost(world, plan):
        scored.append(plan)
        return 0.0 if plan == start else 100.0

    planner = CEMPlanner(16, 4, 3, np.random.default_rng(0))
    assert planner.plan(physics, cost, _bounds(), tolerance=1.0, start=start) == (start, 0.0)
    assert scored == [start]  # stops at the first plan within the tolerance

    scored.clear()
    planner.plan(physics, lambda w, p: cost(w, p) + 50.0, _bounds(), tolerance=1.0, start=start)
    assert scored[0] == start and len(scored) == 16 * 3
    first = np.array([p.x_ready for p in scored[:16]])
    # Spread 0.1 of the 280-px box (28 px) around 160, not uniform over it (std 81 px).
    assert abs(first.mean() - 160.0) < 25.0 and first.std() < 45.0


def _in_reach(court, index, x, y):
    lo, hi = court.left_range if index == 0 else court.right_range
    reach = court.racket_length + court.racket_half_thickness + court.ball_radius
    dx = max(lo - x, 0.0, x - hi)
    return dx * dx + (y - court.racket_line_y) ** 2 <= reach * reach


def test_the_rally_heuristic_searches_once_the_ball_is_free_of_the_other_racket():
    env = parallel_env(max_cycles=300)
    searches = {True: [], False: []}
    hits = {}
    for wait in (True, False):
        policy = RallyHeuristic(env, n_samples=32, iterations=3, wait_for_reach=wait)
        for index, planner in enumerate(policy.planners):
            plan = planner.plan

            def recorded(physics, *args, _plan=plan, _index=index, _wait=wait, **kwargs):
                x, y = physics.ball_values()[:2]
                searches[_wait].append(_in_reach(physics.court, 1 - _index, x, y))
                return _plan(physics, *args, **kwargs)

            planner.plan = recorded
        hits[wait] = evaluate(policy, env, 2, seed=0)["average_hits"]
    # Without waiting, searches start while the ball is still at the other racket (which may
    # touch it again and change its flight); with it, never, and the rally is no shorter.
    assert any(searches[False]) and not any(searches[True])
    assert len(searches[True]) < len(searches[False])
    assert hits[True] >= hits[False] and hits[True] >= 4.0


def test_the_rally_heuristic_plays_the_same_rally_with_its_flights_integrated_in_python(
    monkeypatch,
):
    """After the hit, the planner integrates the flight out of the racket's reach with the
    simulator's own floats: every plan, hence every step of the rally, is unchanged, and the
    planner steps fewer worlds."""
    env = parallel_env(max_cycles=240)
    world = env.unwrapped
    calls = [0]
    step = Physics.step

    def counted(self):
        calls[0] += 1
        return step(self)

    monkeypatch.setattr(Physics, "step", counted)
    rallies, world_steps = {}, {}
    for predict in (False, True):
        policy = RallyHeuristic(env, seed=3, predict_flight=predict)
        states: list = []
        calls[0] = 0
        play(
            env,
            policy,
            seed=3,
            on_step=lambda _s, out=states: out.append(world.physics.ball_values()),
        )
        rallies[predict], world_steps[predict] = states, calls[0]
    assert rallies[True] == rallies[False] and len(rallies[True]) == 240
    assert world_steps[True] < 0.97 * world_steps[False]
