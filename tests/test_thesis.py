"""The ``thesis`` preset: its API, its rules, and its physics checked against the equations.

The physics is checked against our own integration of the author's equations (a free flight
with drag and wind impulses at every substep, a floor bounce, a hit), not against itself; the
whole environment against the author's code is ``lab/scripts/author_env_check.py``'s job
(results/author-reference/env-check.json).
"""

import math

import gymnasium as gym
import numpy as np
import pymunk
import pytest
from gymnasium.utils.env_checker import check_env

import tennis2d  # noqa: F401  (registers the ids)
from tennis2d.envs import make_env
from tennis2d.envs.thesis import ThesisEnv, ThesisFrameStack
from tennis2d.thesis_tasks import PARAMETER_SETS, Tally, start_of, target_reward
from tennis2d.thesis_world import Substep, ThesisParams, ThesisWorld

AGENTS = ("player_0", "player_1")

SERVE_LIMITS = (math.radians(30), math.radians(185))
G, DT, K = 1000.0, 0.01, 5e-4  # the author's gravity, substep and drag constant


def _flight(x, y, vx, vy, mass, wind, substeps):
    """The author's equations, integrated here: each substep the drag and wind impulses change
    the velocity, then Chipmunk moves the ball with it and adds gravity."""
    for _ in range(substeps):
        speed = math.hypot(vx, vy)
        if speed > 0:
            vx, vy = vx - K * speed * vx / mass, vy - K * speed * vy / mass
            vx += wind / mass
        x, y = x + vx * DT, y + vy * DT
        vy -= G * DT
    return x, y, vx, vy


@pytest.mark.parametrize("task", ["serve", "counter", "smash"])
def test_each_task_passes_gymnasiums_checker_and_replays_a_seed(task):
    env = gym.make(f"Tennis2D/{task.capitalize()}-v1", preset="thesis")
    check_env(env.unwrapped, skip_render_check=True)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (150, 2)).astype(np.float32)

    def episode():
        obs, _ = env.reset(seed=7)
        trace = [obs]
        for a in actions:
            obs, reward, terminated, truncated, info = env.step(a)
            trace.append(obs)
            if terminated or truncated:
                return np.array(trace), reward, info["outcome"]
        raise AssertionError("no end within 150 decisions")

    first, second = episode(), episode()
    assert np.array_equal(first[0], second[0]) and first[1:] == second[1:]
    assert env.observation_space.shape == (13,)


def test_bad_input_is_refused_with_a_clear_error():
    env = ThesisEnv("serve")
    env.reset(seed=0)
    for bad in ([0.0], [np.nan, 0.0], [[0.0, 0.0]], "ab"):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    with pytest.raises(ValueError, match="preset"):
        make_env("serve", preset="thesys")
    with pytest.raises(ValueError, match="reward"):
        ThesisEnv("serve", reward="gaussian")
    with pytest.raises(ValueError, match="task"):
        ThesisEnv("rally")
    with pytest.raises(ValueError, match="parameter set"):
        ThesisEnv("counter", dynamics="extrapolation")
    with pytest.raises(ValueError, match="params"):
        env.reset(options={"params": {"mass": 3}})
    with pytest.raises(ValueError, match="ball_mass"):
        env.reset(options={"params": {"ball_mass": -1.0}})
    with pytest.raises(ValueError, match="start"):
        env.reset(options={"start": {"ball": (1, 2)}})


def test_a_free_flight_follows_the_authors_equations_with_drag_and_wind_impulses():
    for mass, wind in ((10.0, 0.0), (14.0, 25.0), (9.0, -7.5)):
        world = ThesisWorld()
        impulse = (mass * 300.0, mass * 450.0)
        world.reset(ThesisParams(ball_mass=mass, wind=wind), SERVE_LIMITS, 120.0,
                    (450.0, 300.0), impulse, (600.0, 60.0))  # fmt: skip
        for _ in range(5):  # 20 substeps in the air, nothing touched
            seen = world.step(0.0, 0.0)
            assert not any(s.racket or s.floor or s.net or s.target for s in seen)
        x, y, vx, vy, _ = world.ball_state()
        ex, ey, evx, evy = _flight(450.0, 300.0, 300.0, 450.0, mass, wind, 20)
        assert abs(x - ex) < 1e-6 and abs(y - ey) < 1e-6, (x, ex, y, ey)
        assert abs(vx - evx) < 1e-6 and abs(vy - evy) < 1e-6


def test_a_ball_bounces_off_the_floor_elastically_and_the_tally_counts_the_side():
    world = ThesisWorld()
    world.reset(ThesisParams(), SERVE_LIMITS, 120.0, (600.0, 100.0), (0.0, -10 * 300.0),
                (700.0, 60.0))  # fmt: skip
    tally, before = Tally("serve"), None
    for _ in range(10):
        for seen in world.step(0.0, 0.0):
            if before is None and seen.floor:
                before = world.ball_state()[3]  # (the reading precedes the bounce's step)
            tally.update(seen)
        if tally.ended:
            break
    assert tally.outcome == "landed" and tally.right == 1 and 590 < tally.landing_x < 610
    _, _, _, vy, _ = world.ball_state()
    # elasticity 1 (ball 1.0 × floor 1.0): the ball leaves as fast as it came, up to gravity
    # and drag over the few substeps since
    assert vy > 0 and abs(vy) == pytest.approx(abs(before), rel=0.08)


def test_a_ball_dropped_on_the_resting_racket_is_a_hit_and_bounces_back_up():
    world = ThesisWorld()
    # The racket points left from its pivot (120, 150); the ball falls onto its middle.
    world.reset(ThesisParams(), SERVE_LIMITS, 120.0, (80.0, 190.0), (0.0, -10 * 200.0),
                (600.0, 60.0))  # fmt: skip
    tally = Tally("serve")
    for _ in range(6):
        for seen in world.step(0.0, 0.0):
            tally.update(seen)
    assert tally.hits >= 1
    _, y, _, vy, _ = world.ball_state()
    assert vy > 0 and y > 170  # bounced off a racket 1,000 times its mass


def test_the_contacts_are_those_pymunks_own_query_finds():
    # The preset reads contacts geometrically; PyMunk's shapes_collide (the author's reading)
    # must agree on every placement. (PyMunk 7 asserts where it finds no point: no contact.)
    def pymunk_contact(a, b):
        try:
            return bool(a.shapes_collide(b).points)
        except AssertionError:
            return False

    rng = np.random.default_rng(3)
    world, agree = ThesisWorld(), 0
    for _ in range(400):
        angle = rng.uniform(*SERVE_LIMITS)
        world.reset(ThesisParams(), SERVE_LIMITS, 120.0, (600.0, 300.0), (0.0, 0.0),
                    (600.0, 60.0))  # fmt: skip
        b = world.bodies
        b.racket.angle = angle
        b.ball.position = (rng.uniform(20, 250), rng.uniform(40, 260))
        if rng.random() < 0.3:
            b.ball.position = (rng.uniform(560, 640), rng.uniform(40, 90))
        b.space.reindex_shapes_for_body(b.ball)
        b.space.reindex_shapes_for_body(b.racket)
        seen = world.contacts()
        ball = next(iter(b.ball.shapes))
        statics = {s: s for s in b.space.shapes if s.body.body_type == pymunk.Body.STATIC}
        floor = next(s for s in statics if isinstance(s, pymunk.Segment) and s.a.y == s.b.y == 50)
        box = next(s for s in statics if isinstance(s, pymunk.Poly))
        expected = (
            pymunk_contact(ball, next(iter(b.racket.shapes))),
            pymunk_contact(ball, floor),
            pymunk_contact(ball, box),
        )
        agree += (seen.racket, seen.floor, seen.target) == expected
    assert agree == 400


def test_counter_ends_uncounted_at_a_hit_before_the_bounce_and_short_episodes_end_at_the_hit():
    tally = Tally("counter")
    tally.update(Substep(200.0, 150.0, racket=True, floor=False, net=False, target=False))
    assert tally.ended and tally.outcome == "hit_before_bounce" and tally.hits == 0
    # Serve: a ball tossed onto the racket; the hit's decision plays the point out.
    env = ThesisEnv("serve")
    drop = {"racket_x": 120.0, "ball": (80.0, 190.0), "impulse": (0.0, -2000.0), "target_x": 600}
    env.reset(seed=0, options={"start": drop})
    obs, reward, terminated, truncated, info = env.step(np.zeros(2))
    steps = 1
    while not terminated:
        obs, reward, terminated, truncated, info = env.step(np.zeros(2))
        steps += 1
    assert info["hits"] >= 1 and info["decisions"] > steps  # decisions played out inside
    long = ThesisEnv("serve", short_episodes=False)
    long.reset(seed=0, options={"start": drop})
    n = 0
    while True:
        *_, terminated, _, info = long.step(np.zeros(2))
        n += 1
        if terminated:
            break
    assert n == info["decisions"] > steps


def test_the_rewards_and_the_time_limit_are_the_authors():
    assert target_reward("rbf", 0.0) == 1.0
    assert target_reward("rbf", 60.0) == pytest.approx(math.exp(-0.5))  # σ = 60 px
    assert target_reward("linear", 250.0) == pytest.approx(0.75)
    assert target_reward("polynomial", 100.0) == pytest.approx(1 - 2.2 * 0.1**0.75)
    env = ThesisEnv("serve")
    env.reset(seed=0, options={"start": {"racket_x": 120.0, "ball": (300.0, 590.0),
                                         "impulse": (0.0, 0.0), "target_x": 600.0}})  # fmt: skip
    env.world.bodies.ball.body_type = pymunk.Body.KINEMATIC  # held in the air: no rule fires
    n, terminated = 0, False
    while not terminated:
        *_, terminated, truncated, info = env.step(np.array([0.3, -0.2]))
        n += 1
    assert n == 150 and info["outcome"] == "time_limit" and not truncated


def test_the_parameter_sets_and_smashs_start_follow_the_authors_lists():
    assert len(PARAMETER_SETS["dm-training"]) == 25
    ood = [p.wind for p in PARAMETER_SETS["counter-ood"]]
    assert len(ood) == 27 and ood.count(-25.0) == 6 and -15.0 not in ood  # the missing comma
    assert {p.ball_mass for p in PARAMETER_SETS["smash-ood"]} == {11.0, 12.0}
    assert start_of("smash", -10.0).impulse == (3.0, 4.0)
    assert start_of("smash", 25.0).impulse == (7.0, 8.0)
    assert start_of("smash", 15.0) == start_of("smash", 0.0)
    env = ThesisEnv("smash", dynamics="smash-ood")
    masses = set()
    for seed in range(30):
        _, info = env.reset(seed=seed)
        masses.add(info["params"].ball_mass)
    assert masses == {11.0, 12.0}


def test_the_frame_stack_opens_each_episode_with_three_zero_decisions():
    env = ThesisFrameStack(ThesisEnv("counter"), 4)
    obs, info = env.reset(seed=1)
    assert obs.shape == (52,) and info["decisions"] == 3
    frames = obs.reshape(4, 13)
    assert frames[0, 6] > frames[3, 6]  # the served ball moves left over the three decisions
    obs2, *_ = env.step(np.zeros(2))
    assert np.array_equal(obs2.reshape(4, 13)[:3], frames[1:])


def test_the_ablation_knobs_put_one_detail_of_v1_into_the_authors_system():
    wide = ThesisEnv("serve", target_range=(440.0, 760.0))
    xs = [wide.reset(seed=s)[1]["target_x"] for s in range(200)]
    assert 440 <= min(xs) < 480 and 720 < max(xs) <= 760
    narrow = ThesisEnv("serve")
    xs = [narrow.reset(seed=s)[1]["target_x"] for s in range(200)]
    assert min(xs) >= 580 and max(xs) <= 620
    v1 = ThesisEnv("serve", reward_form="v1")
    v1.reset(seed=0)
    v1.tally.hits, v1.tally.landing_x = 1, v1.world.target[0] + 100.0
    assert v1._reward() == pytest.approx(math.exp(-(0.25**2)))  # -v1's: d = 100 / 400
    with pytest.raises(ValueError, match="target_range"):
        ThesisEnv("serve", target_range=(300.0, 500.0))
    with pytest.raises(ValueError, match="reward_form"):
        ThesisEnv("serve", reward_form="mine")


def test_the_rally_preset_passes_pettingzoos_api_test_and_replays_a_seed():
    from pettingzoo.test import parallel_api_test

    from tennis2d import rally_v0

    parallel_api_test(rally_v0.parallel_env(preset="thesis"), num_cycles=300)
    env = rally_v0.parallel_env(preset="thesis")
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (400, 2, 2))

    def rally():
        obs, _ = env.reset(seed=4)
        trace, n = [obs["player_0"]], 0
        while env.agents:
            obs, rewards, *_, infos = env.step({a: actions[n, i] for i, a in enumerate(AGENTS)})
            trace.append(obs["player_0"])
            n += 1
        return np.array(trace), infos["player_0"]["outcome"]

    first, second = rally(), rally()
    assert np.array_equal(first[0], second[0]) and first[1] == second[1]
    with pytest.raises(ValueError, match="counter_hit"):
        rally_v0.parallel_env(preset="thesis", reward="drop")
    with pytest.raises(ValueError, match="start"):
        env.reset(options={"start": {"ball": (1, 2)}})


def test_the_rallys_ball_flies_by_its_own_rules_capped_at_400_px_s_without_drag():
    from tennis2d.thesis_world import ThesisRallyWorld

    world = ThesisRallyWorld()
    world.reset(ThesisParams(drag=0.0), (400.0, 400.0), (10 * 1500.0, 10 * 200.0))
    x, y, vx, vy = 400.0, 400.0, 1500.0, 200.0
    for _ in range(3):
        world.advance()
        x, y = x + vx * DT, y + vy * DT  # Chipmunk moves the ball, then updates its velocity:
        vy -= 500.0 * DT  # gravity 500, no drag; then the cap rescales the velocity
        scale = min(1.0, 400.0 / math.hypot(vx, vy))
        vx, vy = vx * scale, vy * scale
    bx, by, bvx, bvy, _ = world.ball_state()
    assert math.hypot(bvx, bvy) <= 400.0 + 1e-9  # capped at its first step, under it since
    assert (bvx, bvy) == (pytest.approx(vx), pytest.approx(vy))
    assert (bx, by) == (pytest.approx(x), pytest.approx(y))


def test_the_rally_tally_passes_the_turn_and_pays_the_return_of_ones_ball():
    from tennis2d.thesis_tasks import RallyTally

    t = RallyTally(turns=[True, False])
    t.touched(1)  # not its turn: nothing
    assert t.turns == [True, False] and t.hits == [0, 0]
    t.touched(0)  # player 1 hits: player 2's turn
    assert t.turns == [False, True] and t.hits == [1, 0] and t.bounces == [0, 0]
    assert t.after_decision(405.0, 300.0) == [0, 0]  # over the net towards player 2
    assert t.hits == [0, 0]  # the net gives player 2 the turn and clears player 1's count
    t.floor(600.0)  # a bounce on player 2's side, on its turn: player 1 is owed
    assert t.owed == [True, False]
    t.touched(1)  # player 2 returns it
    assert t.after_decision(500.0, -200.0) == [1, 0] and t.paid == [1, 0]
    for _ in range(3):
        t.floor(200.0)
    assert t.ended and t.outcome == "third_bounce"


def test_the_rally_frame_stack_opens_with_three_zero_decisions():
    from tennis2d.envs.thesis_rally import ThesisRallyEnv, ThesisRallyFrameStack

    env = ThesisRallyFrameStack(ThesisRallyEnv(), 4)
    obs, infos = env.reset(seed=0)
    assert obs["player_0"].shape == (64,) and infos["player_0"]["decisions"] == 3
    assert np.array_equal(obs["player_0"], obs["player_1"])  # one global state


def test_the_nonstationary_rally_switches_the_wind_every_100_counted_decisions():
    from tennis2d.envs.thesis_rally import ThesisRallyEnv, ThesisRallyFrameStack

    env = ThesisRallyFrameStack(ThesisRallyEnv(dynamics="rally-winds", switch_every=100,
                                               max_cycles=40), 4)  # fmt: skip
    still = {a: np.zeros(2, np.float32) for a in AGENTS}
    _, infos = env.reset(seed=3)
    params, counted, rallies, changed_at = infos["player_0"]["params"], 0, 0, []
    assert params == ThesisParams(10.0, 0.0, 0.0)  # no wind until the first switch
    while counted < 650:
        if not env.agents:
            _, infos = env.reset()  # unseeded: the count and the wind go on
            rallies += 1
            # a rally's 3 opening decisions are not counted and change nothing
            assert infos["player_0"]["params"] == params
            continue
        _, _, _, _, infos = env.step(still)
        counted += 1
        if infos["player_0"]["params"] != params:
            params = infos["player_0"]["params"]
            changed_at.append(counted)
            assert params.wind in (-2.5, -1.5, 0.0, 1.5, 2.5)
            assert params.drag == 0.0 and params.ball_mass == 10.0
    assert rallies >= 15 and changed_at and all(c % 100 == 0 for c in changed_at)
    assert len(changed_at) >= 3  # 6 draws from 5 winds (seed 3)
    _, infos = env.reset(seed=3)  # a seeded reset starts afresh
    assert infos["player_0"]["params"] == ThesisParams(10.0, 0.0, 0.0)


def test_a_rally_params_option_has_no_drag_unless_it_names_one():
    from tennis2d.envs.thesis_rally import ThesisRallyEnv

    env = ThesisRallyEnv()
    _, infos = env.reset(seed=0, options={"params": {"ball_mass": 10.0, "wind": 1.5}})
    assert infos["player_0"]["params"] == ThesisParams(10.0, 1.5, 0.0)
    _, infos = env.reset(seed=0, options={"params": {"wind": 1.5, "drag": 1e-4}})
    assert infos["player_0"]["params"].drag == 1e-4
    with pytest.raises(ValueError, match="switch_every"):
        ThesisRallyEnv(switch_every=0)
