"""The thesis's metrics and one function that evaluates any policy with them.

Single agent (thesis §4.2.2), over evaluation episodes:

* **HR**, hit rate: the fraction of episodes in which the racket touched the ball;
* **NPR**, net-pass rate: the fraction in which the agent's ball crossed the net to the right;
* **SR**, success rate: the fraction in which the landing ball touched the target (the drawn
  40-px rectangle, ``tasks.Target``);
* **AR**, average return;
* **landing error** (ours: the thesis does not publish its target's size, so SR alone cannot be
  compared across implementations): ``|landing_x - target_x|`` in px over the episodes whose
  ball landed right of the net after a hit — its median and quartiles (``landing_error``) — and
  ``SR_10`` … ``SR_80``, the percentage of all episodes whose ball centre landed within 10, 20,
  40 or 80 px of the target's centre;
* **by target** (ours): the same per 100-px band of the target's x (``by_target``: episodes,
  SR, median landing error and its bias, the mean of ``landing_x - target_x``: + = long), which
  shows where on the court an agent misses.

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

from tennis2d.episodes import SINGLE, is_multi_agent, parallel_policy, parallel_view, play

__all__ = [
    "SR_TOLERANCES",
    "TARGET_BAND",
    "evaluate",
    "evaluate_rally",
    "evaluate_single",
    "landing_metrics",
    "target_bands",
]

Policy = Callable[[Any], Any]
SR_TOLERANCES = (10, 20, 40, 80)  # px from the target's centre


def landing_metrics(errors: list[float], episodes: int) -> dict[str, Any]:
    """Landing-error statistics of ``errors`` (px, one per landed episode) out of ``episodes``:
    ``SR_<tol>`` (% of all episodes within ``tol`` px) and ``landing_error`` quartiles (None
    when nothing landed)."""
    e = np.asarray(errors, dtype=np.float64)
    out: dict[str, Any] = {
        f"SR_{tol}": 100.0 * float(np.count_nonzero(e <= tol)) / episodes for tol in SR_TOLERANCES
    }
    if e.size:
        q25, q50, q75 = (float(v) for v in np.percentile(e, [25, 50, 75]))
        out["landing_error"] = {"median": q50, "q25": q25, "q75": q75, "landed": int(e.size)}
    else:
        out["landing_error"] = {"median": None, "q25": None, "q75": None, "landed": 0}
    return out


TARGET_BAND = 100  # px: the width of a ``by_target`` band


def target_bands(
    targets: list[float], landings: list[float | None], successes: list[bool]
) -> dict[str, dict[str, Any]]:
    """Per ``TARGET_BAND``-px band of the target's x (keyed ``"lo-hi"``): the episodes, SR (%),
    the median ``|landing_x - target_x|`` and the mean ``landing_x - target_x`` over the landed
    ones (None if none landed)."""
    bands: dict[int, list[tuple[float | None, bool]]] = {}
    for target, landing, success in zip(targets, landings, successes, strict=True):
        lo = int(target // TARGET_BAND) * TARGET_BAND
        signed = None if landing is None else float(landing) - float(target)
        bands.setdefault(lo, []).append((signed, success))
    out = {}
    for lo, rows in sorted(bands.items()):
        signed = np.array([e for e, _ in rows if e is not None], dtype=np.float64)
        out[f"{lo}-{lo + TARGET_BAND}"] = {
            "episodes": len(rows),
            "SR": 100.0 * sum(s for _, s in rows) / len(rows),
            "median_error": float(np.median(np.abs(signed))) if signed.size else None,
            "bias": float(signed.mean()) if signed.size else None,
        }
    return out


def _progress(total: int, desc: str, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="ep", disable=not enabled, leave=False)


def evaluate_single(
    policy: Policy, env: Any, episodes: int, seed: int = 0, progress: bool = False
) -> dict[str, Any]:
    """HR, NPR, SR (in %), AR, the landing error and episode statistics of ``policy`` on a
    Gymnasium env."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    hits = passes = successes = 0
    returns, lengths = [], []
    targets, landings, success_flags = [], [], []
    outcomes: Counter[str] = Counter()
    view, act = parallel_view(env), parallel_policy(policy, env)
    with _progress(episodes, "evaluate", progress) as bar:
        for i in range(episodes):
            episode = play(view, act, seed + i, reset_policy=policy)
            info = episode.info
            hits += info["hits"] > 0
            passes += bool(info["ever_net_pass"])
            successes += bool(info["success"])
            targets.append(float(info["target_x"]))
            landings.append(info["landing_x"])
            success_flags.append(bool(info["success"]))
            outcomes[info["outcome"] or "time_limit"] += 1
            returns.append(episode.returns[SINGLE])
            lengths.append(episode.length)
            bar.update()
    n = float(episodes)
    errors = [abs(float(x) - t) for t, x in zip(targets, landings, strict=True) if x is not None]
    return {
        "episodes": episodes,
        "HR": 100.0 * hits / n,
        "NPR": 100.0 * passes / n,
        "SR": 100.0 * successes / n,
        "AR": float(np.mean(returns)),
        **landing_metrics(errors, episodes),
        "by_target": target_bands(targets, landings, success_flags),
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
            episode = play(env, policy, seed + i)
            hits.append(int(episode.info["hits"]))
            outcomes[episode.info["outcome"] or "time_limit"] += 1
            lengths.append(episode.length)
            for agent in env.possible_agents:
                returns[agent].append(episode.returns[agent])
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
    if is_multi_agent(env):
        return evaluate_rally(policy, env, episodes, seed, progress)
    if getattr(env.unwrapped, "turn_based_rally", False):  # the rally, one swing per return
        view = parallel_view(env)
        return evaluate_rally(parallel_policy(policy, env), view, episodes, seed, progress)
    return evaluate_single(policy, env, episodes, seed, progress)
