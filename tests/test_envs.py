"""API conformance (Gymnasium, PettingZoo), determinism, bad input and pictures."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, render_test

import tennis2d
from tennis2d import rally_v0
from tennis2d.envs import Tennis2DEnv
from tennis2d.physics import PhysicalParams

IDS = list(tennis2d.GYM_IDS.values())


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=False)
    check_env(gym.make(env_id, render_mode="rgb_array").unwrapped)


@pytest.mark.parametrize("env_id", IDS)
def test_registered_with_a_time_limit_and_spaces(env_id):
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == 150
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (10,)
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(
        np.isfinite(env.observation_space.high)
    )
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert np.all(np.abs(obs) <= 1.05)  # normalised to about [-1, 1] at the start
    for key in (
        "hit",
        "bounces",
        "net_contact",
        "net_pass",
        "landing_x",
        "success",
        "outcome",
        "params",
        "target_x",
    ):
        assert key in info


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(mode):
    envs = gym.make_vec("Tennis2D/Counter-v1", num_envs=2, vectorization_mode=mode)
    obs, infos = envs.reset(seed=0)
    assert obs.shape == (2, 10) and obs.dtype == np.float32
    for _ in range(60):  # long enough for episodes to end and auto-reset
        obs, rewards, terms, truncs, infos = envs.step(envs.action_space.sample())
    assert obs.shape == (2, 10) and rewards.shape == (2,)
    envs.close()


def _rollout(env, seed, n=200):
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for _ in range(n):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        trace.append(np.append(obs, reward))
        if term or trunc:
            obs, _ = env.reset()
            trace.append(obs)
    return np.concatenate(trace)


@pytest.mark.parametrize("task", ["serve", "counter", "smash"])
def test_same_seed_same_rollout_bit_for_bit_whatever_ran_before(task):
    a = _rollout(Tennis2DEnv(task, dynamics="training"), 7)
    env = Tennis2DEnv(task, dynamics="training")
    _rollout(env, 123)  # other episodes first: nothing may carry over
    b = _rollout(env, 7)
    assert np.array_equal(a, b)
    c = _rollout(Tennis2DEnv(task, dynamics="training"), 8)
    assert not np.array_equal(a[:20], c[:20])


@pytest.mark.parametrize(
    "action",
    [
        np.zeros(3, np.float32),
        np.zeros((1, 2)),
        [0.0],
        [[0.0, 0.0]],
        [np.nan, 0.0],
        [0.0, np.inf],
        "up",
        None,
    ],
)
def test_bad_actions_raise_a_clear_error(action):
    env = Tennis2DEnv("serve")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must"):
        env.step(action)
    # Nothing was lost: the env still steps.
    env.step(np.zeros(2, np.float32))


def test_out_of_range_actions_are_clipped_like_the_limits():
    a, b = Tennis2DEnv("serve"), Tennis2DEnv("serve")
    a.reset(seed=1)
    b.reset(seed=1)
    for _ in range(5):
        oa = a.step(np.array([5.0, -7.0], np.float32))[0]
        ob = b.step(np.array([1.0, -1.0], np.float32))[0]
        assert np.array_equal(oa, ob)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"task": "volley"}, "unknown task 'volley'"),
        ({"reward": "quadratic"}, "unknown reward 'quadratic'"),
        ({"dynamics": "stormy"}, "unknown dynamics 'stormy'"),
        ({"dynamics": {"ball_mass": -1.0}}, "ball_mass must be"),
        ({"dynamics": {"gravity": 5.0}}, "unknown physical parameter"),
        ({"render_mode": "ascii"}, "render_mode must be one of"),
    ],
)
def test_bad_options_raise_a_clear_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Tennis2DEnv(**kwargs)


def test_reset_option_params_overrides_the_schedule_for_one_episode():
    env = Tennis2DEnv(dynamics="extrapolation")
    _, info = env.reset(seed=0, options={"params": {"wind": 5.0}})
    assert info["params"] == PhysicalParams(wind=5.0)
    assert env.reset(seed=0)[1]["params"] in tennis2d.params.param_set("extrapolation")
    with pytest.raises(ValueError, match="ball_mass must be"):
        env.reset(seed=0, options={"params": {"ball_mass": 0.0}})
    with pytest.raises(ValueError, match="unknown physical parameter"):
        env.reset(seed=0, options={"params": {"mass": 1.0}})


def test_dynamics_draw_per_episode_and_show_in_info():
    env = Tennis2DEnv("counter", dynamics="extrapolation")
    seen = set()
    for seed in range(40):
        _, info = env.reset(seed=seed)
        p = info["params"]
        assert p in tennis2d.params.param_set("extrapolation")
        assert env.physics.ball.mass == p.ball_mass
        seen.add(p)
    assert len(seen) >= 10
    fixed = Tennis2DEnv("counter", dynamics={"wind": 3.0})
    assert fixed.reset(seed=0)[1]["params"] == PhysicalParams(wind=3.0)


def test_rgb_array_renders_without_opening_a_display():
    import pygame

    env = gym.make("Tennis2D/Serve-v1", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (600, 800, 3) and frame.dtype == np.uint8
    assert not pygame.display.get_init()
    # The red target and the yellow ball are in the picture.
    assert np.any(np.all(frame == (220, 30, 30), axis=-1))
    assert np.any(np.all(frame == (215, 230, 40), axis=-1))
    env.close()


def test_the_drawn_target_is_the_rectangle_success_is_judged_against():
    env = Tennis2DEnv("serve", render_mode="rgb_array")
    env.reset(seed=3)
    target = env.unwrapped.task.target
    red = np.all(env.render() == (220, 30, 30), axis=-1)
    rows, cols = np.nonzero(red)
    assert cols.max() - cols.min() + 1 == target.width == 40
    assert rows.max() - rows.min() + 1 == target.height == 12 and rows.max() == 599
    assert abs(0.5 * (cols.min() + cols.max() + 1) - target.x) <= 0.5  # to the pixel
    env.close()


def test_old_ids_say_which_version_to_use():
    with pytest.raises(gym.error.DeprecatedEnv, match="Serve-v1"):
        gym.make("Tennis2D/Serve-v0")


def test_human_render_opens_a_window_only_then():
    import pygame

    env = Tennis2DEnv("serve", render_mode="human")
    env.reset(seed=0)
    assert pygame.display.get_init()
    env.step(np.zeros(2, np.float32))
    env.close()
    assert not pygame.display.get_init()


# -- PettingZoo ---------------------------------------------------------------------------


def test_pettingzoo_parallel_api():
    parallel_api_test(rally_v0.parallel_env(), num_cycles=400)


def test_pettingzoo_parallel_seed():
    parallel_seed_test(lambda: rally_v0.parallel_env(dynamics="gusts"), num_cycles=200)


def test_pettingzoo_aec_api():
    api_test(rally_v0.env(), num_cycles=200)


def test_pettingzoo_render():
    render_test(lambda render_mode=None: rally_v0.env(render_mode=render_mode))


def test_rally_spaces_and_bad_actions():
    env = rally_v0.parallel_env()
    obs, infos = env.reset(seed=0)
    assert set(obs) == {"player_0", "player_1"}
    for agent in env.agents:
        assert obs[agent].shape == (13,) and obs[agent].dtype == np.float32
        assert env.observation_space(agent).contains(obs[agent])
    # Each agent sees the ball first, then its own racket, then the other one.
    assert np.array_equal(obs["player_0"][:5], obs["player_1"][:5])
    assert np.array_equal(obs["player_0"][5:9], obs["player_1"][9:13])
    with pytest.raises(ValueError, match="player_1: action must be finite"):
        env.step({"player_0": np.zeros(2), "player_1": np.array([np.nan, 0.0])})
    with pytest.raises(ValueError, match="actions must have exactly the keys"):
        env.step({"player_0": np.zeros(2)})
    with pytest.raises(ValueError, match="unknown rally reward"):
        rally_v0.parallel_env(reward="points")


def test_rally_wind_gusts_change_every_100_steps_with_the_mass_kept():
    env = rally_v0.parallel_env(dynamics="gusts", max_cycles=450)
    env.reset(seed=5)
    winds, masses = [], set()
    zero = np.zeros(2, np.float32)
    for _ in range(450):
        if not env.agents:
            break
        # Keep the ball alive: hold it still in the air (a test of the schedule, not of play).
        env.physics.set_ball_state(200.0, 300.0, 0.0, 0.0)
        _, _, _, _, infos = env.step({a: zero for a in env.agents})
        p = infos["player_0"]["params"]
        winds.append(p.wind)
        masses.add(p.ball_mass)
    assert len(winds) == 450
    assert masses == {PhysicalParams().ball_mass}
    # winds[i] is the wind in force after control step i + 1; redraws follow steps 100, 200, ...
    for i in range(1, 450):
        if (i + 1) % 100 != 0:
            assert winds[i] == winds[i - 1], i
    assert len({winds[0], winds[99], winds[199], winds[299], winds[399]}) > 1
    assert set(winds) <= {-8.0, -6.0, 6.0, 8.0}
