"""Every rule and reward on constructed situations, and the absence of tunnelling."""

import math
import os

import numpy as np
import pytest

from tennis2d import rewards
from tennis2d.envs import Tennis2DEnv
from tennis2d.physics import Contact, CourtConfig, Physics
from tennis2d.rally_v0 import parallel_env
from tennis2d.tasks import LEFT, RIGHT, Counter, RallyTask, Serve, Smash, Target, make_task

# Slow checks run a reduced count by default (what CI runs); TENNIS2D_FULL=1 runs the full count.
FULL = os.environ.get("TENNIS2D_FULL", "") == "1"

COURT = CourtConfig()
FLYING = (200.0, 300.0, 100.0, 100.0, 0.0)  # a ball state in mid-air, moving


def floor(x):
    return Contact("floor", 3, x, COURT.ball_radius, -1)


def racket(i=0, x=180.0):
    return Contact("racket", 2, x, 130.0, i)


def fresh(task_cls, seed=0):
    world = Physics(COURT)
    task = task_cls(COURT)
    task.reset(world, np.random.default_rng(seed))
    return world, task


# -- single-agent rules --------------------------------------------------------------------


def test_counter_fails_on_a_hit_before_the_bounce():
    world, task = fresh(Counter)
    ev = task.update(world, [racket()], FLYING)
    assert ev.hit and ev.outcome == "hit_before_bounce" and ev.terminated


def test_counter_allows_a_hit_after_one_bounce_and_scores_the_landing():
    world, task = fresh(Counter)
    assert not task.update(world, [floor(250.0)], FLYING).terminated
    ev = task.update(world, [racket()], FLYING)
    assert ev.hit and not ev.terminated
    ev = task.update(world, [floor(task.target_x + 5.0)], FLYING)
    assert ev.outcome == "landed" and ev.landing_x == task.target_x + 5.0 and ev.success


def test_serve_and_smash_allow_a_hit_before_the_bounce():
    for cls in (Serve, Smash):
        world, task = fresh(cls)
        assert not task.update(world, [racket()], FLYING).terminated


def test_second_bounce_before_a_hit_fails():
    world, task = fresh(Serve)
    assert not task.update(world, [floor(150.0)], FLYING).terminated
    assert task.update(world, [floor(160.0)], FLYING).outcome == "double_bounce"


def test_landing_on_the_own_side_after_the_hit_fails():
    world, task = fresh(Smash)
    task.update(world, [racket()], FLYING)
    assert task.update(world, [floor(300.0)], FLYING).outcome == "own_side"


def test_landing_right_without_a_hit_gives_nothing():
    world, task = fresh(Smash)
    ev = task.update(world, [floor(500.0)], FLYING)
    assert ev.outcome == "no_hit" and ev.landing_x is None


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_success_is_the_ball_touching_the_drawn_target(side):
    # The ball's disk touches the 40-px rectangle up to half the width plus the ball's radius
    # from its centre, and not a hair further.
    reach = Serve.target_width / 2 + COURT.ball_radius
    for offset, touches in ((reach - 0.01, True), (reach, True), (reach + 0.01, False)):
        world, task = fresh(Serve)
        task.update(world, [racket()], FLYING)
        ev = task.update(world, [floor(task.target_x + side * offset)], FLYING)
        assert ev.outcome == "landed" and ev.success is touches, offset


def test_target_touches_is_disk_against_rectangle():
    t = Target(500.0, width=40.0, height=12.0)
    assert t.touches(525.0, 5.0, 5.0) and not t.touches(525.1, 5.0, 5.0)
    # Beside the top corner the reach is the circle's: sqrt(3² + 4²) = 5.
    assert t.touches(523.0, 16.0, 5.0) and not t.touches(523.0, 16.1, 5.0)
    assert t.touches(500.0, 17.0, 5.0) and not t.touches(500.0, 17.01, 5.0)


def test_distance_scale_is_validated_and_used():
    task = make_task("serve", COURT, distance_scale=100.0)
    task.target_x = 600.0
    assert task.distance(650.0) == pytest.approx(0.5)
    for bad in (0.0, -1.0, float("nan"), "400"):
        with pytest.raises(ValueError, match="distance_scale"):
            make_task("serve", COURT, distance_scale=bad)


def test_events_within_one_step_are_taken_in_order():
    world, task = fresh(Counter)
    # Bounce, then hit, then landing on the target, all in one control step.
    ev = task.update(world, [floor(250.0), racket(), floor(task.target_x)], FLYING)
    assert ev.hit and ev.outcome == "landed" and ev.success
    world, task = fresh(Counter)
    ev = task.update(world, [racket(), floor(250.0)], FLYING)  # hit first: a failure
    assert ev.outcome == "hit_before_bounce"


def test_net_pass_counts_only_the_agents_ball_going_right():
    world, task = fresh(Counter)
    task.prev_x = 450.0
    assert not task.update(world, [], (350.0, 200.0, -300.0, 0.0, 0.0)).net_pass  # incoming
    task.update(world, [floor(250.0), racket()], (300.0, 100.0, 300.0, 200.0, 0.0))
    assert task.update(world, [], (410.0, 200.0, 300.0, 0.0, 0.0)).net_pass
    assert not task.update(world, [], (430.0, 200.0, 300.0, 0.0, 0.0)).net_pass  # once only


def test_out_of_the_world_and_at_rest_end_the_episode():
    world, task = fresh(Serve)
    assert task.update(world, [], (-20.0, 100.0, -300.0, 0.0, 0.0)).outcome == "out"
    world, task = fresh(Serve)
    outcomes = [task.update(world, [], (200.0, 10.0, 1.0, 0.0, 0.0)).outcome for _ in range(15)]
    assert outcomes[:-1] == [""] * 14 and outcomes[-1] == "rest"


def test_counter_hit_before_bounce_through_the_real_physics():
    env = Tennis2DEnv("counter")
    env.reset(seed=0)
    x, angle = env.task.racket_start  # upright at x = 150: the racket spans y 90-170
    env.physics.set_ball_state(x + 40.0, 130.0, -600.0, 0.0)
    _, reward, terminated, _, info = env.step(np.zeros(2, np.float32))
    assert info["hit"] and terminated and info["outcome"] == "hit_before_bounce" and reward == 0.0


@pytest.mark.parametrize("name", ["linear", "polynomial", "rbf"])
def test_landing_reward_is_the_named_function_of_the_normalised_distance(name):
    env = Tennis2DEnv("serve", reward=name)
    env.reset(seed=2)
    env.task.hits = 1  # as if hit
    t = env.task.target_x
    x = t + 100.0 if t < 560.0 else t - 100.0  # on the right side, 100 px off
    env.physics.set_ball_state(x, COURT.ball_radius + 2.0, 0.0, -300.0)
    _, reward, terminated, _, info = env.step(np.zeros(2, np.float32))
    assert terminated and info["outcome"] == "landed"
    d = abs(info["landing_x"] - env.task.target_x) / 400.0
    assert d == pytest.approx(0.25, abs=0.01)
    assert reward == pytest.approx(rewards.SINGLE_REWARDS[name](d))


def test_reward_formulas():
    assert rewards.linear(0.25) == 0.75
    assert rewards.polynomial(0.25) == pytest.approx(0.75**0.75)
    assert rewards.rbf(0.5) == pytest.approx(math.exp(-0.25))
    assert rewards.rbf(0.0) == 1.0 and rewards.linear(0.0) == 1.0 and rewards.polynomial(0.0) == 1.0
    # Every reward prefers a closer landing.
    for f in rewards.SINGLE_REWARDS.values():
        assert f(0.1) > f(0.2) > f(0.8)
    with pytest.raises(ValueError, match="unknown reward"):
        rewards.single_reward("exp")
    assert rewards.rally_reward("counter-hit") is rewards.counter_hit


# -- rally rules ------------------------------------------------------------------------------


def rally():
    world = Physics(COURT, n_rackets=2)
    task = RallyTask(COURT)
    task.reset(world, np.random.default_rng(0))
    return world, task


def test_rally_returns_bounces_and_rewards():
    world, task = rally()
    near_right = task.racket_centre_x(world, RIGHT) + 100.0
    ev = task.update(world, [racket(LEFT)], FLYING)
    assert ev.returns == [LEFT] and ev.returned == [] and task.hits == 1
    ev = task.update(world, [floor(near_right)], FLYING)
    assert ev.drops == [LEFT] and not ev.terminated
    assert rewards.drop(LEFT, ev.returns, ev.returned, ev.drops) == 1.0
    ev = task.update(world, [racket(RIGHT)], FLYING)
    assert ev.returned == [LEFT] and ev.returns == [RIGHT] and task.hits == 2
    assert rewards.counter_hit(LEFT, ev.returns, ev.returned, ev.drops) == 1.0
    assert rewards.counter_hit(RIGHT, ev.returns, ev.returned, ev.drops) == 0.0
    # A second touch by the same racket is no return.
    assert task.update(world, [racket(RIGHT)], FLYING).returns == []
    far_left = task.racket_centre_x(world, LEFT) + 150.0
    ev = task.update(world, [floor(far_left)], FLYING)
    assert ev.drops == [] and not ev.terminated  # beyond 120 px: no drop reward
    ev = task.update(world, [floor(far_left - 30.0)], FLYING)
    assert ev.outcome == "double_bounce" and ev.loser == LEFT


def test_rally_reports_net_crossings():
    world, task = rally()
    task.prev_x = 390.0
    assert task.update(world, [], (410.0, 200.0, 300.0, 0.0, 0.0)).net_pass == 1
    assert task.update(world, [], (420.0, 200.0, 300.0, 0.0, 0.0)).net_pass == 0
    assert task.update(world, [], (380.0, 200.0, -300.0, 0.0, 0.0)).net_pass == -1


def test_rally_bounce_counts_restart_at_each_return():
    world, task = rally()
    task.update(world, [floor(600.0)], FLYING)  # the serve bounces on the right
    task.update(world, [racket(RIGHT)], FLYING)
    task.update(world, [floor(200.0)], FLYING)
    task.update(world, [racket(LEFT)], FLYING)
    assert not task.update(world, [floor(600.0)], FLYING).terminated
    assert task.update(world, [floor(650.0)], FLYING).outcome == "double_bounce"


def test_rally_episode_ends_and_reports_hits():
    env = parallel_env()
    env.reset(seed=0)
    zero = np.zeros(2, np.float32)
    steps = 0
    while env.agents:
        _, _, terms, truncs, infos = env.step({a: zero for a in env.agents})
        steps += 1
    assert infos["player_0"]["outcome"] in ("double_bounce", "out", "rest")
    assert steps < 200


# -- tunnelling -------------------------------------------------------------------------------


class TunnelWatch:
    """Checks after every substep that the ball went through neither floor, net nor racket."""

    def __init__(self, court):
        self.court = court
        self.prev = None
        self.checked = 0

    def __call__(self, world, sub):
        c = self.court
        (x, y) = world.ball.position
        r = c.ball_radius
        assert y > 0.25 * r, f"ball sank into the floor: y = {y}"
        segs = [world.racket_segment(i) for i in range(len(world.rackets))]
        if self.prev is not None:
            px, py, psegs = self.prev
            # Through the net: the centre crossed the net's plane below its top.
            if (px - c.net_x) * (x - c.net_x) < 0:
                assert min(py, y) > c.net_height, f"ball went through the net at y = {min(py, y)}"
            # Through a racket: the centre changed sides of the racket's line within its length.
            for (a0, a1), (b0, b1) in zip(psegs, segs, strict=True):
                before = _side_and_along((px, py), a0, a1)
                after = _side_and_along((x, y), b0, b1)
                if before[0] * after[0] < 0 and 0.0 <= before[1] <= 1.0 and 0.0 <= after[1] <= 1.0:
                    raise AssertionError(f"ball went through a racket at ({x:.1f}, {y:.1f})")
        self.prev = (x, y, segs)
        self.checked += 1


def _side_and_along(p, a, b):
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    qx, qy = p[0] - ax, p[1] - ay
    length2 = dx * dx + dy * dy
    return dx * qy - dy * qx, (qx * dx + qy * dy) / length2


@pytest.mark.slow
@pytest.mark.parametrize("task", ["serve", "counter", "smash", "rally"])
def test_no_tunnelling_over_many_random_action_episodes(task):
    """≥ 10,000 episodes in all with TENNIS2D_FULL=1 (2,500 per task); 150 per task otherwise."""
    episodes = 2500 if FULL else 150
    env = (
        parallel_env(dynamics="extrapolation")
        if task == "rally"
        else Tennis2DEnv(task, dynamics="extrapolation")
    )
    rng = np.random.default_rng(1)
    checked = 0
    for ep in range(episodes):
        env.reset(seed=ep)
        watch = TunnelWatch(COURT)
        env.physics.substep_hook = watch
        for _ in range(400):
            if task == "rally":
                env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
                if not env.agents:
                    break
            else:
                _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 2))
                if term or trunc:
                    break
        checked += watch.checked
    assert checked > episodes * 50
