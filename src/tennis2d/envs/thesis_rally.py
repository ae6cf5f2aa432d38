"""The ``thesis`` preset's rally, as the thesis's author ran it (PettingZoo ParallelEnv).

``rally_v0.parallel_env(preset="thesis")`` gives this environment: the author's rally scene
(:class:`tennis2d.thesis_world.ThesisRallyWorld`: gravity 500, no drag, a ball of elasticity 0.7
capped at 400 px/s, rackets at x = 120 and 680) and rules
(:class:`tennis2d.thesis_tasks.RallyTally`), from github:maytusp/tennis2d_RL
(``tennis2d_multi.py``, ``main_multi_agent.py``); docs/thesis-preset.md lists them.

**Agents** ``player_0`` (the author's player 1, left) and ``player_1`` (right). A racket acts only
on its turn (the code's ``execute``); off its turn its action is ignored and it coasts.

**Action** ``Box(-1, 1, (2,))`` per agent: (torque, force) as fractions of the limits, positive
torque clockwise and positive force to the right, as in ``-v1``; the author's agents act in
(force, counter-clockwise torque) ∈ [0, 1]², mapped by ``2a − 1``.

**Observation** ``Box(-100, 100, (16,), float32)``, the same for both agents: the author's 16
values (each racket's x, y /1,000 px, angle /2π, vx, vy /200 px/s, spin /12; the ball's x, y
/1,000, vx, vy /200). The author's learners see the last 4 (:class:`ThesisRallyFrameStack`).

**Reward** the code's only one, counter-hit: 1 to a player whose ball, once it has bounced on
the other side, the other player hits back. **Episode end** a third bounce on one side, the
ball off the screen, or ``max_cycles`` decisions (the author trains at 1,500 and evaluates at
150,000); every end is a termination.

**Parameters** (``dynamics=``, a set of :data:`tennis2d.thesis_tasks.PARAMETER_SETS` such as
``"rally-winds"``): drawn once a rally; with ``switch_every=100``, the author's nonstationary
rally instead: the parameters hold across rallies and a new draw comes after every 100th
decision, counted across rallies (each rally's opening decisions of
:class:`ThesisRallyFrameStack` not counted), its wind acting at once and its mass from the next
serve; a seeded ``reset`` restarts the count at mass 10 and no wind. The rally has no drag: a
``params`` reset option gets none unless it names one.

**Info** (each agent): ``hits`` (the counter-hits paid, both players: the thesis's "hits"),
``outcome``, ``turn`` (whose turn it is), ``decisions``, ``params``.
"""

from __future__ import annotations

import functools
from collections import deque
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from tennis2d.envs.common import check_action
from tennis2d.envs.rendering import check_render_mode
from tennis2d.envs.thesis import episode_params, thesis_params_schedule
from tennis2d.thesis_tasks import RALLY_MAX_DECISIONS, RallyTally, draw_rally_start
from tennis2d.thesis_world import DECISION_SUBSTEPS, ThesisParams, ThesisRallyWorld

__all__ = ["ThesisRallyEnv", "ThesisRallyFrameStack"]

OBS_DIM, OBS_BOUND = 16, 100.0
AGENTS = ("player_0", "player_1")
# The author's rally env starts with mass 10, no wind and no drag (tennis2d_multi.py l. 51-59)
NOMINAL_RALLY = ThesisParams(ball_mass=10.0, wind=0.0, drag=0.0)


class ThesisRallyEnv(ParallelEnv):
    """The author's two-player rally; see the module docstring."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": [],
        "name": "tennis2d_rally_thesis_v0",
        "is_parallelizable": True,
    }

    def __init__(
        self,
        reward: str = "counter_hit",
        dynamics: Any = None,
        render_mode: str | None = None,
        max_cycles: int = RALLY_MAX_DECISIONS,
        switch_every: int | None = None,
    ) -> None:
        if reward != "counter_hit":
            raise ValueError(
                f"the thesis preset's rally has the author's one reward, counter_hit, not "
                f"{reward!r} (the published code has no drop reward)"
            )
        check_render_mode(render_mode, self.metadata["render_modes"])
        if int(max_cycles) != max_cycles or max_cycles < 1:
            raise ValueError(f"max_cycles must be a positive integer, got {max_cycles!r}")
        if switch_every is not None and (int(switch_every) != switch_every or switch_every < 1):
            raise ValueError(f"switch_every must be a positive integer, got {switch_every!r}")
        self.render_mode, self.max_cycles = render_mode, int(max_cycles)
        # The rally has no drag (tennis2d_multi.py l. 57), whichever set its masses and winds
        # come from (and a ``params`` reset option, unless it names a drag).
        self.schedule = tuple(p.replace(drag=0.0) for p in thesis_params_schedule(dynamics))
        self.switch_every = None if switch_every is None else int(switch_every)
        # Each episode's first ``opening_decisions`` are not counted towards a switch (the
        # author's loop counts its learners' decisions only; ThesisRallyFrameStack sets it).
        self.opening_decisions = 0
        self._counted = 0  # decisions counted towards the switches, across episodes
        self._current = NOMINAL_RALLY
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self._obs_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (OBS_DIM,), np.float32)
        self._act_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.world = ThesisRallyWorld()
        self.tally = RallyTally()
        self.decisions = 0
        self.np_random, _ = gymnasium.utils.seeding.np_random(None)

    @functools.cache  # noqa: B019 - the spaces are fixed per agent
    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space

    @functools.cache  # noqa: B019
    def action_space(self, agent: str) -> spaces.Box:
        return self._act_space

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self.np_random, _ = gymnasium.utils.seeding.np_random(seed)
        if seed is not None:  # a seeded reset starts the run afresh: count and parameters
            self._counted, self._current = 0, NOMINAL_RALLY
        options, params = episode_params(options, self.schedule, self.np_random)
        if options.get("params") is not None:
            named = options["params"]
            if not (isinstance(named, dict) and "drag" in named):
                params = params.replace(drag=0.0)
        elif self.switch_every is not None:
            params = self._current  # the parameters hold across episodes between switches
        self._current = params
        start = draw_rally_start(self.np_random)
        if options.get("start") is not None:
            start = _rally_start_option(options["start"])
        self.world.reset(params, start["ball"], start["impulse"])
        self.tally = RallyTally()
        self.tally.turns[start["served"]] = True
        self.decisions = 0
        self.agents = list(self.possible_agents)
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("the rally has ended: call reset()")
        moves = []
        for agent in self.possible_agents:
            torque_cw, force = check_action(actions[agent])
            moves.append((force, -torque_cw))
        world, tally = self.world, self.tally
        for _ in range(DECISION_SUBSTEPS):
            for racket in (0, 1):  # in the code's order: a touch by 0 gives 1 its turn at once
                if tally.turns[racket]:
                    world.act(racket, *moves[racket])
                    if world.touches_racket(racket):
                        tally.touched(racket)
            x, y, *_ = world.ball_state()
            tally.off_screen(x, y)
            world.advance()
            if world.touches_floor():
                tally.floor(world.ball_state()[0])
        x, _, vx, _, _ = world.ball_state()
        paid = tally.after_decision(x, vx)
        self.decisions += 1
        if self.switch_every is not None and self.decisions > self.opening_decisions:
            self._count_towards_switch()
        if self.decisions >= self.max_cycles:
            tally.end_by_time()
        rewards = {a: float(p) for a, p in zip(self.possible_agents, paid, strict=True)}
        ended = tally.ended
        observations, infos = self._observations(), self._infos()
        terminations = dict.fromkeys(self.possible_agents, ended)
        truncations = dict.fromkeys(self.possible_agents, False)
        if ended:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _count_towards_switch(self) -> None:
        """The author's nonstationary rally (main_multi_agent.py l. 252-257, 328-333): after
        every ``switch_every``-th counted decision a new draw from the set; its wind acts from
        the next substep, its ball mass from the next serve."""
        if self._counted % self.switch_every == self.switch_every - 1:
            drawn = self.schedule[int(self.np_random.integers(len(self.schedule)))]
            self._current = drawn
            self.world.change_air(drawn)
        self._counted += 1

    def _observations(self) -> dict[str, np.ndarray]:
        obs = np.array(self.world.observation(), dtype=np.float32)
        obs.clip(-OBS_BOUND, OBS_BOUND, out=obs)
        return {a: obs.copy() for a in self.possible_agents}

    def _infos(self) -> dict[str, dict[str, Any]]:
        t = self.tally
        info = {"hits": sum(t.paid), "outcome": t.outcome, "turn": list(t.turns),
                "decisions": self.decisions, "params": self.world.params}  # fmt: skip
        return {a: dict(info) for a in self.possible_agents}

    def render(self) -> None:
        gymnasium.logger.warn("the thesis preset's rally draws no pictures yet")

    def close(self) -> None:
        pass


def _rally_start_option(spec: Any) -> dict[str, Any]:
    if not isinstance(spec, dict) or set(spec) != {"served", "ball", "impulse"}:
        raise ValueError(
            f"reset option 'start' must be a dict of served, ball, impulse; got {spec!r}"
        )
    served = int(spec["served"])
    if served not in (0, 1):
        raise ValueError(f"start 'served' must be 0 or 1, got {spec['served']!r}")
    return {"served": served, "ball": (float(spec["ball"][0]), float(spec["ball"][1])),
            "impulse": (float(spec["impulse"][0]), float(spec["impulse"][1]))}  # fmt: skip


class ThesisRallyFrameStack:
    """The author's rally learners' view: each agent the last ``n`` observations, oldest first,
    after each rally opens with ``n − 1`` zero-action decisions (main_multi_agent.py l. 190-200),
    which ``reset`` plays. Should the rally end among them, the next ``step`` reports the end."""

    def __init__(self, env: ThesisRallyEnv, n: int = 4) -> None:
        if int(n) != n or n < 1:
            raise ValueError(f"ThesisRallyFrameStack n must be a positive integer, got {n!r}")
        self.env, self.n = env, int(n)
        env.opening_decisions = self.n - 1  # the author counts its learners' decisions only
        self.possible_agents = env.possible_agents
        self.metadata = env.metadata
        inner = env.observation_space(AGENTS[0])
        self._space = spaces.Box(np.tile(inner.low, self.n), np.tile(inner.high, self.n),
                                 (inner.shape[0] * self.n,), np.float32)  # fmt: skip
        self._frames: deque[np.ndarray] = deque(maxlen=self.n)
        self._ended: tuple[dict, dict] | None = None

    @property
    def agents(self) -> list[str]:
        return [] if self._ended is None and not self.env.agents else list(self.possible_agents)

    def observation_space(self, agent: str) -> spaces.Box:
        return self._space

    def action_space(self, agent: str) -> spaces.Box:
        return self.env.action_space(agent)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        obs, infos = self.env.reset(seed=seed, options=options)
        self._frames.clear()
        self._frames.append(obs[AGENTS[0]])
        self._ended = None
        zero = {a: np.zeros(2, np.float32) for a in self.possible_agents}
        for _ in range(self.n - 1):
            obs, rewards, terms, _, infos = self.env.step(zero)
            self._frames.append(obs[AGENTS[0]])
            if any(terms.values()):
                self._ended = (rewards, infos)
                break
        while len(self._frames) < self.n:
            self._frames.append(self._frames[-1])
        return self._stacked(), infos

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if self._ended is not None:
            rewards, infos = self._ended
            self._ended = None
            ended = dict.fromkeys(self.possible_agents, True)
            return (
                self._stacked(),
                rewards,
                ended,
                dict.fromkeys(self.possible_agents, False),
                infos,
            )
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        self._frames.append(obs[AGENTS[0]])
        return self._stacked(), rewards, terms, truncs, infos

    def _stacked(self) -> dict[str, np.ndarray]:
        stacked = np.concatenate(self._frames).astype(np.float32, copy=False)
        return {a: stacked.copy() for a in self.possible_agents}

    def close(self) -> None:
        self.env.close()
