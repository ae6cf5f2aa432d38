"""The one episode loop, for both APIs: a Gymnasium env is seen as a one-agent parallel env.

Training, evaluation, video and ``tennis2d watch`` all play their episodes through
:func:`play`, so an episode means the same thing everywhere: reset with a seed, the policy's
``reset()`` if it has one, then steps until no agent is left (a Gymnasium env's agent leaves when
its episode terminates or is truncated).

* :func:`parallel_view` gives the parallel (PettingZoo) view of either kind of env; a Gymnasium
  env's one agent is named ``"agent"`` (:data:`SINGLE`).
* :func:`parallel_policy` gives the matching view of a policy: a single-agent policy (observation
  → action) becomes one of the observations dict (``{"agent": obs}`` → ``{"agent": action}``).

It knows nothing of tennis or of learning: the ``on_step`` hook sees every step and may stop the
episode (it returns ``True``), which is how a learner stores its transitions and a viewer draws.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "SINGLE",
    "Episode",
    "Step",
    "is_multi_agent",
    "parallel_policy",
    "parallel_view",
    "play",
]

SINGLE = "agent"  # the one agent's name when the environment is a Gymnasium env


def is_multi_agent(env: Any) -> bool:
    """Whether ``env`` speaks the PettingZoo parallel API (else: Gymnasium)."""
    return hasattr(env, "possible_agents")


class OneAgentView:
    """A Gymnasium env through the parallel API, with one agent named ``"agent"``."""

    def __init__(self, env: Any) -> None:
        self.env = env
        self.possible_agents = [SINGLE]
        self.agents: list[str] = []

    @property
    def unwrapped(self) -> Any:
        return self.env.unwrapped

    @property
    def metadata(self) -> dict[str, Any]:
        return self.env.metadata

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.agents = [SINGLE]
        return {SINGLE: obs}, {SINGLE: info}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        obs, reward, terminated, truncated, info = self.env.step(actions[SINGLE])
        if terminated or truncated:
            self.agents = []
        return (
            {SINGLE: obs}, {SINGLE: reward}, {SINGLE: terminated}, {SINGLE: truncated},
            {SINGLE: info},
        )  # fmt: skip

    def render(self) -> Any:
        return self.env.render()


def parallel_view(env: Any) -> Any:
    """``env`` itself if it is a parallel env, else its :class:`OneAgentView`."""
    return env if is_multi_agent(env) else OneAgentView(env)


def parallel_policy(policy: Callable[[Any], Any], env: Any) -> Callable[[dict], dict]:
    """``policy`` as a map of the observations dict of :func:`parallel_view` ``(env)``."""
    if is_multi_agent(env):
        return policy

    def act(observations: dict[str, Any]) -> dict[str, Any]:
        return {SINGLE: policy(observations[SINGLE])}

    return act


@dataclass
class Step:
    """One step of every agent still in play."""

    observations: dict[str, Any]
    actions: dict[str, Any]
    rewards: dict[str, float]
    next_observations: dict[str, Any]
    terminations: dict[str, bool]
    truncations: dict[str, bool]
    infos: dict[str, dict[str, Any]]


@dataclass
class Episode:
    """What an episode left: its length, each agent's return and the last step's infos."""

    length: int = 0
    returns: dict[str, float] = field(default_factory=dict)
    infos: dict[str, dict[str, Any]] = field(default_factory=dict)  # the last step's
    stopped: bool = False  # the on_step hook ended it

    @property
    def info(self) -> dict[str, Any]:
        """The last step's info of the first agent (the rally's agents share theirs)."""
        return next(iter(self.infos.values()), {})


def play(
    env: Any,
    policy: Callable[[dict], dict],
    seed: int | None,
    on_step: Callable[[Step], bool | None] | None = None,
    reset_policy: Any = None,
    on_reset: Callable[[dict[str, Any]], None] | None = None,
) -> Episode:
    """Play one episode of ``policy`` (observations dict → actions dict) on the parallel env
    ``env`` from reset seed ``seed``. ``reset_policy``: the object whose ``reset()`` starts the
    episode (default: ``policy``'s, if it has one); ``on_reset`` sees the first observations."""
    observations, infos = env.reset(seed=seed)
    owner = policy if reset_policy is None else reset_policy
    if hasattr(owner, "reset"):
        owner.reset()
    if on_reset is not None:
        on_reset(observations)
    episode = Episode(returns=dict.fromkeys(env.possible_agents, 0.0), infos=infos)
    while env.agents:
        actions = policy(observations)
        next_obs, rewards, terms, truncs, infos = env.step(actions)
        for agent, reward in rewards.items():
            episode.returns[agent] += float(reward)
        episode.length += 1
        episode.infos = infos
        if on_step is not None and on_step(
            Step(observations, actions, rewards, next_obs, terms, truncs, infos)
        ):
            episode.stopped = True
            break
        observations = next_obs
    return episode
