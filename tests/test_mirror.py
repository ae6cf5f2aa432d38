"""The rally's mirror option: the court is symmetric about the net, so player_1 can play in
player_0's frame, and one policy can play both sides."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from tennis2d.envs.common import BALL_MIRROR, RACKET_MIRROR
from tennis2d.envs.rally import RallyEnv
from tennis2d.physics import CourtConfig, PhysicalParams, Physics

SIGNS = np.array(BALL_MIRROR + RACKET_MIRROR + RACKET_MIRROR, dtype=np.float32)


def test_the_physics_is_symmetric_about_the_net():
    # A world and its reflection (x -> width - x, the rackets swapped, the wind reversed, each
    # action reflected) play the same rally, to float rounding, contact for contact.
    court, width = CourtConfig(), CourtConfig().width
    params = PhysicalParams().replace(wind=0.3)
    world = Physics(court, params, n_rackets=2)
    mirror = Physics(court, params.replace(wind=-0.3), n_rackets=2)
    world.place_racket(0, 150.0, 0.2, 10.0, 0.5)
    world.place_racket(1, 640.0, -0.1, -20.0, 0.3)
    mirror.place_racket(0, width - 640.0, 0.1, 20.0, -0.3)
    mirror.place_racket(1, width - 150.0, -0.2, -10.0, -0.5)
    world.place_ball(200.0, 350.0, -120.0, 80.0, 3.0)
    mirror.place_ball(width - 200.0, 350.0, 120.0, 80.0, -3.0)
    rng = np.random.default_rng(0)
    kinds = []
    for _ in range(120):
        u = rng.uniform(-1, 1, 4)
        world.set_action(0, u[0], u[1])
        world.set_action(1, u[2], u[3])
        mirror.set_action(0, -u[2], -u[3])
        mirror.set_action(1, -u[0], -u[1])
        a, b = world.step(), mirror.step()
        assert [c.kind for c in a] == [c.kind for c in b]
        kinds += [c.kind for c in a]
        x, y, vx, vy, w = mirror.ball_values()
        np.testing.assert_allclose(world.ball_values(), (width - x, y, -vx, vy, -w), atol=1e-8)
    assert "racket" in kinds and "floor" in kinds  # contacts were part of what was compared


def _play(env, actions_for, seed, steps=300):
    out, (obs, _) = [], env.reset(seed=seed)
    out.append(obs)
    for t in range(steps):
        if not env.agents:
            break
        obs, rew, term, trunc, info = env.step(actions_for(t))
        out.append((obs, rew, term, trunc, info["player_0"]["hits"]))
    return out


@pytest.mark.parametrize("seed", [0, 5])
def test_a_mirrored_rally_is_the_same_rally_seen_from_player_1s_reflected_side(seed):
    rng = np.random.default_rng(seed)
    world_actions = rng.uniform(-1, 1, (300, 2, 2)).astype(np.float32)

    def plain(t):
        return {"player_0": world_actions[t, 0], "player_1": world_actions[t, 1]}

    def reflected(t):  # player_1 acts in its reflected frame
        return {"player_0": world_actions[t, 0], "player_1": -world_actions[t, 1]}

    a = _play(RallyEnv(), plain, seed)
    b = _play(RallyEnv(mirror=True), reflected, seed)
    assert len(a) == len(b) > 10
    assert np.array_equal(a[0]["player_0"], b[0]["player_0"])
    assert np.array_equal(a[0]["player_1"] * SIGNS, b[0]["player_1"])
    for (obs_a, *rest_a), (obs_b, *rest_b) in zip(a[1:], b[1:], strict=True):
        assert np.array_equal(obs_a["player_0"], obs_b["player_0"])
        assert np.array_equal(obs_a["player_1"] * SIGNS, obs_b["player_1"])
        assert rest_a == rest_b


def test_player_1s_mirrored_view_is_player_0s_view_of_the_reflected_court():
    # What player_0 would observe if the world were reflected through the net: the same
    # observation function applied to the reflected ball and the swapped, reflected rackets.
    env = RallyEnv(mirror=True)
    width, units = env.court.width, env.units
    rng = np.random.default_rng(2)
    obs, _ = env.reset(seed=3)
    for _ in range(60):
        if not env.agents:
            break
        obs, *_ = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
        x, y, vx, vy, w = env.physics.ball_values()
        (x0, v0, a0, w0), (x1, v1, a1, w1) = (env.physics.racket_values(i) for i in (0, 1))
        view = (
            units.ball((width - x, y, -vx, vy, -w))
            + units.racket((width - x1, -v1, -a1, -w1))
            + units.racket((width - x0, -v0, -a0, -w0))
        )
        np.testing.assert_allclose(obs["player_1"], np.float32(view), rtol=0, atol=1e-6)


def test_the_mirrored_rally_passes_pettingzoos_api_test():
    parallel_api_test(RallyEnv(mirror=True), num_cycles=300)
