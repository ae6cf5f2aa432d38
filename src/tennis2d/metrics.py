"""The thesis's metrics and one function that evaluates any policy with them.

Single agent (thesis §4.2.2), over evaluation episodes:

* **HR**, hit rate: the fraction of episodes in which the racket touched the ball;
* **NPR**, net-pass rate: the fraction in which the agent's ball crossed the net to the right;
* **SR**, success rate: the fraction in which the ball landed on the target;
* **AR**, average return.

Rally (thesis §4.3.2): **Average / Max / Min Hits**, the number of returns (hits by the racket
whose turn it was) per rally, and each agent's average return.

Episode ``i`` of an evaluation is reset with seed ``seed + i``, so an evaluation is reproducible
and any two policies evaluated with the same seed face the very same episodes.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["evaluate", "evaluate_rally", "evaluate_single"]

Policy = Callable[[Any], Any]


def _progress(total: int, desc: str, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="ep", disable=not enabled, leave=False)


def evaluate_single(
    policy: Policy, env: Any, episodes: int, seed: int = 0, progress: bool = False
) -> dict[str, Any]:
    """HR, NPR, SR (in %), AR and episode statistics of ``policy`` on a Gymnasium env."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    hits = passes = successes = 0
    returns, lengths = [], []
    outcomes: Counter[str] = Counter()
    with _progress(episodes, "evaluate", progress) as bar:
        for i in range(episodes):
            obs, info = env.reset(seed=seed + i)
            if hasattr(policy, "reset"):
                policy.reset()
            total, steps, done = 0.0, 0, False
            while not done:
                obs, reward, terminated, truncated, info = env.step(policy(obs))
                total += float(reward)
                steps += 1
                done = terminated or truncated
            hits += info["hits"] > 0
            passes += bool(info["ever_net_pass"])
            successes += bool(info["success"])
            outcomes[info["outcome"] or "time_limit"] += 1
            returns.append(total)
            lengths.append(steps)
            bar.update()
    n = float(episodes)
    return {
        "episodes": episodes,
        "HR": 100.0 * hits / n,
        "NPR": 100.0 * passes / n,
        "SR": 100.0 * successes / n,
        "AR": float(np.mean(returns)),
        "mean_length": float(np.mean(lengths)),
        "outcomes": dict(sorted(outcomes.items())),
    }


def evaluate_rally(
    policy: Policy, env: Any, episodes: int, seed: int = 0, progress: bool = False
) -> dict[str, Any]:
    """Average / Max / Min Hits and per-agent returns of ``policy`` on the PettingZoo rally.

    ``policy`` maps the observations dict to an actions dict.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    hits, lengths = [], []
    returns = {agent: [] for agent in env.possible_agents}
    outcomes: Counter[str] = Counter()
    with _progress(episodes, "evaluate", progress) as bar:
        for i in range(episodes):
            observations, infos = env.reset(seed=seed + i)
            if hasattr(policy, "reset"):
                policy.reset()
            totals = dict.fromkeys(env.possible_agents, 0.0)
            steps, info = 0, {}
            while env.agents:
                observations, rewards, terms, truncs, infos = env.step(policy(observations))
                for agent, r in rewards.items():
                    totals[agent] += float(r)
                steps += 1
                info = next(iter(infos.values()))
            hits.append(int(info["hits"]))
            outcomes[info["outcome"] or "time_limit"] += 1
            lengths.append(steps)
            for agent in env.possible_agents:
                returns[agent].append(totals[agent])
            bar.update()
    return {
        "episodes": episodes,
        "average_hits": float(np.mean(hits)),
        "max_hits": int(np.max(hits)),
        "min_hits": int(np.min(hits)),
        "hits": hits,
        "AR": {agent: float(np.mean(r)) for agent, r in returns.items()},
        "mean_length": float(np.mean(lengths)),
        "outcomes": dict(sorted(outcomes.items())),
    }


def evaluate(
    policy: Policy, env: Any, episodes: int, seed: int = 0, progress: bool = False
) -> dict[str, Any]:
    """Evaluate ``policy`` on a single-agent env or on the rally, whichever ``env`` is."""
    if hasattr(env, "possible_agents"):
        return evaluate_rally(policy, env, episodes, seed, progress)
    return evaluate_single(policy, env, episodes, seed, progress)
