"""The tennis wrappers: stacked observations, the thesis's planning styles (chapter 5), DynARL.

* :class:`FrameStack` (Gymnasium) and :class:`RallyFrameStack` (PettingZoo parallel) give the
  agent ``[s_t, s_{t-1}, s_{t-2}, s_{t-3}]`` flattened, newest first (thesis §4.2.2); at reset
  the missing history is the first observation repeated.
* :class:`PlanningStyle` turns a single-agent task into one of the four styles:

  ====== ===================== ==================================================================
  style  name                  what the agent does
  ====== ===================== ==================================================================
  fe     full-episode          acts at every step (the plain environment)
  he     half-episode          acts at every step once the ball has crossed the net towards it;
                               until then the racket is sent the rest action (0, 0)
  sfe    single-step, full     one action from the first observation, repeated to the end: the
                               episode is a bandit, one step long for the agent
  she    single-step, half     the same, from the first observation after the net crossing
  ====== ===================== ==================================================================

  Rewards earned during steps the agent does not see are added to its next reward, so a
  style never loses return; an episode that ends before the agent's first step (a serve that
  never crosses the net) ends on that first step with its outcome in ``info``.

* :class:`DynamicsAugment` / :class:`RallyDynamicsAugment` (DynARL, chapter 7) append the
  ball's next ``k`` predicted states to the observation.

Apply :class:`PlanningStyle` first, :class:`FrameStack` around it and the augmentation last
(``tennis2d_lab.experiments.stack.make_env`` does), so the stack holds only what the agent observed.

They read the world through the environments' public API only: ``physics.ball_values()``,
``court``, ``elapsed_steps`` and the ``info`` keys the environments document.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pettingzoo.utils import BaseParallelWrapper

from tennis2d.envs.common import BALL_MIRROR, OBS_BOUND, ObservationUnits

__all__ = [
    "STYLES",
    "DynamicsAugment",
    "FrameStack",
    "PlanningStyle",
    "RallyDynamicsAugment",
    "RallyFrameStack",
    "stack_space",
]

STYLES = {
    "fe": "Full-Episode",
    "he": "Half-Episode",
    "sfe": "Single-Step Full-Episode",
    "she": "Single-Step Half-Episode",
}
REST_ACTION = np.zeros(2, dtype=np.float32)


def stack_space(space: spaces.Box, n: int) -> spaces.Box:
    """The Box of ``n`` flattened copies of ``space``."""
    if n < 1:
        raise ValueError(f"frame stack size must be >= 1, got {n}")
    low = np.tile(space.low.ravel(), n)
    high = np.tile(space.high.ravel(), n)
    return spaces.Box(low, high, dtype=space.dtype)


class _Stack:
    """The last ``n`` observations, newest first, as one flat array."""

    def __init__(self, n: int, dim: int) -> None:
        self.frames = np.zeros((n, dim), dtype=np.float32)

    def reset(self, obs: np.ndarray) -> np.ndarray:
        self.frames[:] = obs
        return self.frames.ravel().copy()

    def push(self, obs: np.ndarray) -> np.ndarray:
        self.frames[1:] = self.frames[:-1]
        self.frames[0] = obs
        return self.frames.ravel().copy()


class FrameStack(gym.Wrapper):
    """Observations ``[s_t, …, s_{t−n+1}]`` flattened, newest first."""

    def __init__(self, env: gym.Env, n: int = 4) -> None:
        super().__init__(env)
        self.n = int(n)
        self.observation_space = stack_space(env.observation_space, self.n)
        self._stack = _Stack(self.n, int(np.prod(env.observation_space.shape)))

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        return self._stack.reset(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._stack.push(obs), reward, terminated, truncated, info


class RallyFrameStack(BaseParallelWrapper):
    """:class:`FrameStack` for every agent of a PettingZoo parallel environment."""

    def __init__(self, env: Any, n: int = 4) -> None:
        super().__init__(env)
        self.n = int(n)
        self._spaces = {
            a: stack_space(env.observation_space(a), self.n) for a in env.possible_agents
        }
        self._stacks = {
            a: _Stack(self.n, int(np.prod(env.observation_space(a).shape)))
            for a in env.possible_agents
        }

    def observation_space(self, agent: str) -> spaces.Box:
        return self._spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        observations, infos = self.env.reset(seed=seed, options=options)
        return {a: self._stacks[a].reset(o) for a, o in observations.items()}, infos

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        observations, rewards, terms, truncs, infos = self.env.step(actions)
        stacked = {a: self._stacks[a].push(o) for a, o in observations.items()}
        return stacked, rewards, terms, truncs, infos


class PlanningStyle(gym.Wrapper):
    """One of the thesis's planning styles (see the module docstring) for a single-agent task."""

    def __init__(self, env: gym.Env, style: str = "fe") -> None:
        if style not in STYLES:
            raise ValueError(f"unknown planning style {style!r}; known: {sorted(STYLES)}")
        super().__init__(env)
        self.style = style
        self.half = style in ("he", "she")
        self.single_step = style in ("sfe", "she")
        self._pending: tuple[float, bool, bool, dict[str, Any]] | None = None
        self._carry = 0.0
        self._obs: np.ndarray | None = None

    def _ball_on_agent_side(self) -> bool:
        base = self.env.unwrapped
        return base.physics.ball_values()[0] < base.court.net_x

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._pending, self._carry = None, 0.0
        if self.half:
            # Idle until the ball is over the net on the agent's side (already there in Serve).
            while not self._ball_on_agent_side():
                obs, reward, terminated, truncated, info = self.env.step(REST_ACTION)
                self._carry += float(reward)
                if terminated or truncated:
                    self._pending = (self._carry, terminated, truncated, info)
                    break
        self._obs = obs
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._pending is not None:  # the episode ended before the agent could act
            reward, terminated, truncated, info = self._pending
            self._pending = None
            return self._obs, reward, terminated, truncated, info
        total, self._carry = self._carry, 0.0
        while True:
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            if not self.single_step or terminated or truncated:
                break
        if self.single_step:
            # A bandit: the agent's only step ends its episode, whichever way the flight ended.
            terminated, truncated = True, False
        self._obs = obs
        return obs, total, terminated, truncated, info


def _ball_state(base: Any) -> np.ndarray:
    return np.array(base.physics.ball_values()[:4], dtype=np.float64)


class _Foresight:
    """The ball's recent true states and the predictor's next ``k`` in observation units
    (:class:`~tennis2d.envs.common.ObservationUnits`), for one environment."""

    def __init__(self, base: Any, predictor: Any, k: int, learn: bool) -> None:
        if k < 1:
            raise ValueError(f"the number of predicted states k must be >= 1, got {k}")
        self.base, self.predictor, self.k, self.learn = base, predictor, int(k), learn
        units = ObservationUnits(base.court)
        self.scale, self.offset = units.ball_xyv_scale, units.ball_xyv_offset
        self.window = np.zeros((max(1, predictor.history), 4))
        self.space = spaces.Box(-OBS_BOUND, OBS_BOUND, (4 * self.k,), np.float32)

    def reset(self) -> np.ndarray:
        self.window[:] = _ball_state(self.base)  # no history yet: the current state repeated
        self._steps = self.base.elapsed_steps
        return self.predict()

    def step(self, clean: bool) -> np.ndarray:
        state = _ball_state(self.base)
        one_step = self.base.elapsed_steps == self._steps + 1
        observe = getattr(self.predictor, "observe", None)
        if self.learn and observe is not None and clean and one_step:
            # A free-flight transition of the ball (no contact this step) for online fine-tuning,
            # labelled by the parameters in force, as in pretraining: which transitions share
            # dynamics, not what the dynamics are. (Floats hash alike in every process.)
            label = hash(tuple(self.base.physics.params.as_dict().values()))
            observe(self.window.copy(), state, label)
        self.window[1:] = self.window[:-1]
        self.window[0] = state
        self._steps = self.base.elapsed_steps
        return self.predict()

    def predict(self) -> np.ndarray:
        future = self.predictor.rollout(self.window[None], self.k)[0]  # (k, 4), px and px/s
        out = (future * self.scale + self.offset).ravel().astype(np.float32)
        return np.clip(out, -OBS_BOUND, OBS_BOUND)


class DynamicsAugment(gym.Wrapper):
    """DynARL's input: the observation followed by the ball's next ``k`` predicted states.

    ``predictor`` is any object with ``history`` (true states it needs, newest first) and
    ``rollout(states (B, history, 4), k) -> (B, k, 4)`` in px and px/s — the true dynamics or
    a learnt model (:mod:`tennis2d_lab.dynamics.predictors`); it rolls out from the true current
    state at every agent step. If the predictor has ``observe(window, next_state, label)`` and
    ``learn`` is true, it is shown every free-flight transition (online fine-tuning).
    """

    def __init__(self, env: gym.Env, predictor: Any, k: int = 4, learn: bool = True) -> None:
        super().__init__(env)
        self.foresight = _Foresight(env.unwrapped, predictor, k, learn)
        inner = env.observation_space
        self.observation_space = spaces.Box(
            np.concatenate([inner.low, self.foresight.space.low]),
            np.concatenate([inner.high, self.foresight.space.high]),
            dtype=np.float32,
        )

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        return np.concatenate([obs, self.foresight.reset()]), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        clean = not (
            info["hit"] or info["bounces"] or info["net_contact"] or info["ceiling_contact"]
        )
        future = self.foresight.step(clean and not terminated)
        return np.concatenate([obs, future]), reward, terminated, truncated, info


class RallyDynamicsAugment(BaseParallelWrapper):
    """:class:`DynamicsAugment` for the rally: both players get the same predicted flight (in
    ``player_1``'s reflected frame when the rally is mirrored)."""

    def __init__(self, env: Any, predictor: Any, k: int = 4, learn: bool = True) -> None:
        super().__init__(env)
        self.foresight = _Foresight(env.unwrapped, predictor, k, learn)
        mirrored = getattr(env.unwrapped, "mirror", False)
        flip = np.tile(np.array(BALL_MIRROR[:4], dtype=np.float32), self.foresight.k)
        self._frames = {"player_1": flip} if mirrored else {}
        f = self.foresight.space
        self._spaces = {
            a: spaces.Box(
                np.concatenate([env.observation_space(a).low, f.low]),
                np.concatenate([env.observation_space(a).high, f.high]),
                dtype=np.float32,
            )
            for a in env.possible_agents
        }

    def observation_space(self, agent: str) -> spaces.Box:
        return self._spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        observations, infos = self.env.reset(seed=seed, options=options)
        return self._augment(observations, self.foresight.reset()), infos

    def _augment(self, observations: dict[str, Any], future: np.ndarray) -> dict[str, Any]:
        return {
            a: np.concatenate([o, future * self._frames[a] if a in self._frames else future])
            for a, o in observations.items()
        }

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        observations, rewards, terms, truncs, infos = self.env.step(actions)
        info = next(iter(infos.values()), {})
        ended = any(terms.values())
        clean = not (info.get("hitters") or info.get("bounces") or info.get("net_contact"))
        future = self.foresight.step(clean and not ended)
        return self._augment(observations, future), rewards, terms, truncs, infos
