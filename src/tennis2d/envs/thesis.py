"""The ``thesis`` preset: Serve, Counter and Smash as the thesis's author ran them (Gymnasium).

``gym.make("Tennis2D/Serve-v1", preset="thesis")`` (or :func:`tennis2d.envs.make_env`) gives
this environment: the author's world (:mod:`tennis2d.thesis_world`), starts, target, tally and
rewards (:mod:`tennis2d.thesis_tasks`), and the author's episode end for the learner. The
thesis's tables were made in this system; ``-v1`` (:mod:`tennis2d.envs.single`) is ours, with
constants the thesis does not print, and differs from it (docs/thesis-preset.md).

**Action** ``Box(-1, 1, (2,))``: (torque, force) as fractions of the racket's limits, positive
torque clockwise and positive force to the right, as in ``-v1``. (The author's agent acts in
(force, counter-clockwise torque) ∈ [0, 1]² mapped by ``2a − 1``; the preset's thesis DDPG maps
the same way, so its exploration pushes the same physical way.) Out-of-range values are clipped;
a wrong shape, NaN or inf raises ``ValueError``.

**Observation** ``Box(-100, 100, (13,), float32)``: the author's 13 values (main_rl.py stacks
the last 4: :class:`ThesisFrameStack`), clipped to ±100, which no ball reaches (40,000 px/s):
the racket's x, y (/1,000 px), angle (/2π, rad counter-clockwise from pointing right, π at the
start), vx, vy (/400 px/s), spin (/12 rad/s); the ball's x, y, vx, vy, spin, same units; the
target's x, y.

**Episode end** (``short_episodes=True``, the author's ``short_eps``): once the racket has
touched the ball, the decision that touched it plays the rest of the point with zero action
before it returns, so the hit is the learner's last, terminal decision and carries the landing's
reward (main_rl.py l. 113; tennis2d.py l. 720-722). Otherwise an episode ends by the tally's
rules or after 150 decisions (including those played out); every end is ``terminated`` (the
author's learner bootstraps from none), ``truncated`` is never set.

**Reward** ``reward="rbf" | "linear" | "polynomial"``, paid once at the end (thesis_tasks).

**Ablation knobs** (each puts one detail of ``-v1`` into the author's system):
``short_episodes=False`` (the episode goes on after the hit), ``target_range=(440, 760)``
(``-v1``'s target range), ``reward_form="v1"`` (``-v1``'s rewards, of the landing's x / 400).

**Dynamics** ``dynamics=None`` (nominal: mass 10, no wind), a :data:`PARAMETER_SETS` name (a set
member drawn per episode), a ``ThesisParams``, or ``(mass, wind)``; ``reset(options={"params":
{"ball_mass": m, "wind": w}})`` plays one episode with those. ``reset(options={"start": {...}})``
fixes the episode's start (``racket_x``, ``ball``, ``impulse``, ``target_x``), e.g. to replay an
episode of the author's code.

**Info**: ``hits``, ``left_bounces``, ``right_bounces``, ``success``, ``ever_net_pass``,
``outcome`` (``target``, ``landed``, ``second_bounce``, ``hit_before_bounce``, ``out``,
``time_limit``; None while playing), ``target_x``, ``landing_x``, ``params``, ``decisions``.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tennis2d.envs.common import check_action
from tennis2d.envs.rendering import check_render_mode
from tennis2d.thesis_tasks import (
    ANGLE_LIMITS,
    MAX_DECISIONS,
    PARAMETER_SETS,
    TARGET_RANGE,
    THESIS_REWARDS,
    THESIS_TASKS,
    V1_DISTANCE_SCALE,
    V1_REWARDS,
    Tally,
    draw_start,
    target_reward,
)
from tennis2d.thesis_world import NET_X, SCREEN, ThesisParams, ThesisWorld

__all__ = [
    "ThesisEnv",
    "ThesisFrameStack",
    "episode_params",
    "params_option",
    "thesis_params_schedule",
]

OBS_DIM = 13
OBS_BOUND = 100.0
START_KEYS = ("racket_x", "ball", "impulse", "target_x")


def thesis_params_schedule(dynamics: Any) -> tuple[ThesisParams, ...]:
    """The parameters an episode may draw from (one: fixed), from a ``dynamics`` spec."""
    if dynamics is None or dynamics == "nominal":
        return PARAMETER_SETS["nominal"]
    if isinstance(dynamics, ThesisParams):
        return (dynamics,)
    if isinstance(dynamics, str):
        if dynamics not in PARAMETER_SETS:
            raise ValueError(
                f"unknown thesis parameter set {dynamics!r}; known: {sorted(PARAMETER_SETS)}"
            )
        return PARAMETER_SETS[dynamics]
    if isinstance(dynamics, tuple | list) and len(dynamics) == 2:
        return (ThesisParams(ball_mass=float(dynamics[0]), wind=float(dynamics[1])),)
    raise ValueError(
        f"dynamics must be None, a set name, ThesisParams or (mass, wind), got {dynamics!r}"
    )


def params_option(spec: Any) -> ThesisParams:
    """The ``params`` reset option (ThesisParams or a dict of its fields), checked."""
    if isinstance(spec, ThesisParams):
        return spec
    if not isinstance(spec, dict) or not set(spec) <= {"ball_mass", "wind", "drag"}:
        raise ValueError(
            f"reset option 'params' must be ThesisParams or a dict of ball_mass, wind, drag; "
            f"got {spec!r}"
        )
    return ThesisParams(**{k: float(v) for k, v in spec.items()})


def episode_params(
    options: dict[str, Any] | None, schedule: tuple[ThesisParams, ...], rng: np.random.Generator
) -> tuple[dict[str, Any], ThesisParams]:
    """A reset's options (``params``, ``start``; others are warned of and ignored) and its
    episode's parameters: the ``params`` option's, else a draw from ``schedule``."""
    options = dict(options or {})
    unknown = sorted(set(options) - {"params", "start"})
    if unknown:
        gym.logger.warn(f"ignoring unknown reset option(s) {unknown}; known: params, start")
    if options.get("params") is not None:
        return options, params_option(options["params"])
    return options, schedule[int(rng.integers(len(schedule)))]


def _start_option(spec: Any) -> dict[str, Any]:
    if not isinstance(spec, dict) or set(spec) != set(START_KEYS):
        raise ValueError(f"reset option 'start' must be a dict of {list(START_KEYS)}, got {spec!r}")
    return {
        "racket_x": float(spec["racket_x"]),
        "ball": (float(spec["ball"][0]), float(spec["ball"][1])),
        "impulse": (float(spec["impulse"][0]), float(spec["impulse"][1])),
        "target": (float(spec["target_x"]), 60.0),
    }


class ThesisEnv(gym.Env):
    """One single-agent task of the ``thesis`` preset; see the module docstring."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(
        self,
        task: str = "serve",
        reward: str = "rbf",
        dynamics: Any = None,
        render_mode: str | None = None,
        short_episodes: bool = True,
        target_range: tuple[float, float] = TARGET_RANGE,
        reward_form: str = "author",
    ) -> None:
        if task not in THESIS_TASKS:
            raise ValueError(f"unknown task {task!r} for the thesis preset; known: {THESIS_TASKS}")
        if reward not in THESIS_REWARDS:
            raise ValueError(f"unknown reward {reward!r}; known: {sorted(THESIS_REWARDS)}")
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.task, self.reward_name, self.render_mode = task, reward, render_mode
        self.schedule = thesis_params_schedule(dynamics)
        self.short_episodes = bool(short_episodes)
        low, high = (float(v) for v in target_range)
        if not 400.0 < low <= high < 800.0:
            raise ValueError(f"target_range {target_range} must lie right of the net")
        self.target_range = (low, high)
        if reward_form not in ("author", "v1"):
            raise ValueError(f"reward_form must be 'author' or 'v1', got {reward_form!r}")
        self.reward_form = reward_form
        low, high = ANGLE_LIMITS[task]
        self.angle_limits = (math.radians(low), math.radians(high))
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (OBS_DIM,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.world = ThesisWorld()
        self.tally = Tally(task)
        self.decisions = 0
        self._painter: Any = None

    # -- the episode ---------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options, params = episode_params(options, self.schedule, self.np_random)
        start = draw_start(self.task, params, self.np_random, self.target_range)
        if options.get("start") is not None:
            start = _start_option(options["start"])
        self.world.reset(params, self.angle_limits, start["racket_x"], start["ball"],
                         start["impulse"], start["target"])  # fmt: skip
        self.tally = Tally(self.task)
        self.decisions = 0
        return self._observation(), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.tally.ended:
            raise RuntimeError("the episode has ended: call reset()")
        torque_cw, force = check_action(action)
        self._decide(force, -torque_cw)
        while self.short_episodes and not self.tally.ended and self.tally.hits > 0:
            self._decide(0.0, 0.0)  # the rest of the point, inside this step (short_eps)
        reward = self._reward() if self.tally.ended else 0.0
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, self.tally.ended, False, self._info()

    def _reward(self) -> float:
        """The end's reward: the author's (of the ball's distance to the target's centre as the
        last substep saw it, if the ball is right of the net), or ``-v1``'s (of the landing's
        x after a hit; the ablation's ``reward_form="v1"``)."""
        t = self.tally
        if self.reward_form == "v1":
            if t.hits == 0 or t.landing_x is None:
                return 0.0
            d = abs(t.landing_x - self.world.target[0]) / V1_DISTANCE_SCALE
            return V1_REWARDS[self.reward_name](d)
        if self.world.ball_state()[0] <= NET_X:
            return 0.0
        tx, ty = self.world.target
        return target_reward(self.reward_name, math.hypot(t.last.ball_x - tx, t.last.ball_y - ty))

    def _decide(self, force: float, torque_ccw: float) -> None:
        for seen in self.world.step(force, torque_ccw):
            self.tally.update(seen)
        self.decisions += 1
        if self.decisions >= MAX_DECISIONS:
            self.tally.end_by_time()

    def _observation(self) -> np.ndarray:
        obs = np.array(self.world.observation(), dtype=np.float32)
        return obs.clip(-OBS_BOUND, OBS_BOUND, out=obs)

    def _info(self) -> dict[str, Any]:
        t = self.tally
        return {
            "hits": t.hits, "left_bounces": t.left, "right_bounces": t.right,
            "success": t.success, "ever_net_pass": t.net_pass, "outcome": t.outcome,
            "target_x": self.world.target[0], "landing_x": t.landing_x,
            "params": self.world.params, "decisions": self.decisions,
        }  # fmt: skip

    # -- pictures ------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array'")
            return None
        if self._painter is None:
            self._painter = _Painter(self.render_mode, self.metadata["render_fps"])
        return self._painter.draw(self.world, self.decisions / MAX_DECISIONS)

    def close(self) -> None:
        if self._painter is not None:
            self._painter.close()
            self._painter = None


class ThesisFrameStack(gym.Wrapper):
    """The author's learner's view: the last ``n`` observations, oldest first, after each
    episode opens with ``n − 1`` zero-action decisions that fill the stack (main_rl.py l. 256-
    275). Those decisions are the environment's, not the agent's: ``reset`` plays them. Should
    the episode end among them (no task's start allows it), the next ``step`` reports the end."""

    def __init__(self, env: gym.Env, n: int = 4) -> None:
        super().__init__(env)
        if int(n) != n or n < 1:
            raise ValueError(f"ThesisFrameStack n must be a positive integer, got {n!r}")
        self.n = int(n)
        inner = env.observation_space
        self.observation_space = spaces.Box(
            np.tile(inner.low, self.n), np.tile(inner.high, self.n), (inner.shape[0] * self.n,),
            np.float32,
        )  # fmt: skip
        self._frames: deque[np.ndarray] = deque(maxlen=self.n)
        self._ended: tuple[float, dict[str, Any]] | None = None

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._frames.clear()
        self._frames.append(obs)
        self._ended = None
        zero = np.zeros(2, np.float32)
        for _ in range(self.n - 1):
            obs, reward, terminated, _, info = self.env.step(zero)
            self._frames.append(obs)
            if terminated:
                self._ended = (float(reward), info)
                break
        while len(self._frames) < self.n:
            self._frames.append(self._frames[-1])
        return self._stacked(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._ended is not None:
            reward, info = self._ended
            self._ended = None
            return self._stacked(), reward, True, False, info
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._frames.append(obs)
        return self._stacked(), reward, terminated, truncated, info

    def _stacked(self) -> np.ndarray:
        return np.concatenate(self._frames).astype(np.float32, copy=False)


class _Painter:
    """The preset's scene drawn with PyGame (imported on first use)."""

    def __init__(self, render_mode: str, fps: int) -> None:
        import os

        if render_mode != "human":
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        import pygame

        self.pg, self.mode, self.fps = pygame, render_mode, fps
        self.size = (int(SCREEN[0]), int(SCREEN[1]))
        self.surface = pygame.Surface(self.size)
        self.window = self.clock = None
        if render_mode == "human":
            pygame.display.init()
            self.window = pygame.display.set_mode(self.size)
            self.clock = pygame.time.Clock()

    def _p(self, x: float, y: float) -> tuple[int, int]:
        return round(x), round(SCREEN[1] - y)

    def draw(self, world: ThesisWorld, time_fraction: float) -> np.ndarray | None:
        pg, s, p = self.pg, self.surface, self._p
        s.fill((236, 242, 248))
        for a, b in (((0, 50), (800, 50)), ((400, 50), (400, 130)), ((0, 550), (800, 550))):
            pg.draw.line(s, (60, 60, 60), p(*a), p(*b), 8)
        tx, ty = world.target
        pg.draw.rect(s, (220, 30, 30), (*p(tx - 20, ty + 5), 40, 10))
        rx, ry, angle, *_ = world.racket_state()
        tip = (rx + 80 * math.cos(angle), ry + 80 * math.sin(angle))
        pg.draw.line(s, (40, 70, 200), p(rx, ry), p(*tip), 20)
        bx, by, *_ = world.ball_state()
        pg.draw.circle(s, (215, 230, 40), p(bx, by), 10)
        pg.draw.rect(s, (40, 110, 230), (0, 0, round(SCREEN[0] * time_fraction), 6))
        if self.mode == "human":
            self.window.blit(s, (0, 0))
            pg.event.pump()
            pg.display.flip()
            self.clock.tick(self.fps)
            return None
        return np.transpose(pg.surfarray.array3d(s), (1, 0, 2)).copy()

    def close(self) -> None:
        if self.window is not None:
            self.pg.display.quit()
