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
  shows where on the court an agent misses;
* **target slope** (ours): the least-squares slope of ``landing_x`` on ``target_x`` over the
  landed episodes (``target_slope``): 1 when the landing follows the target, 0 when the agent
  serves to one place whatever the target (a goal-blind policy); None with fewer than two
  landed episodes.

Rally (thesis §4.3.2): **Average / Max / Min Hits**, the number of returns (hits by the racket
whose turn it was) per rally, and each agent's average return.

Intervals (ours): ``SR_interval`` (Wilson score) and ``average_hits_interval`` (BCa bootstrap
of the mean over the rallies), 95 %, in the metric's unit. They say how far the one evaluated
policy's figure could move with other evaluation episodes, not how far another seed's could.

Episode ``i`` of an evaluation is reset with seed ``seed + i``, so an evaluation is reproducible
and any two policies evaluated with the same seed face the very same episodes.
"""

from __future__ import annotations

import sys
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from typing import Any

import numpy as np
import scipy.stats

from tennis2d.episodes import SINGLE, is_multi_agent, parallel_policy, parallel_view, play

__all__ = [
    "SR_TOLERANCES",
    "TARGET_BAND",
    "evaluate",
    "evaluate_parallel",
    "evaluate_rally",
    "evaluate_single",
    "landing_metrics",
    "mean_interval",
    "proportion_interval",
    "summarize_rally",
    "summarize_single",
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


INTERVAL_LEVEL = 0.95


def proportion_interval(successes: int, n: int, level: float = INTERVAL_LEVEL) -> list[float]:
    """The Wilson score interval of a rate of ``successes`` in ``n``, in %."""
    ci = scipy.stats.binomtest(successes, n).proportion_ci(level, method="wilson")
    return [100.0 * float(ci.low), 100.0 * float(ci.high)]


def mean_interval(values: list[float], level: float = INTERVAL_LEVEL) -> list[float]:
    """A BCa bootstrap interval of the mean of ``values`` (9,999 resamples from a fixed seed,
    so the same values give the same interval). Values all alike: that value twice (no
    resample can differ)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        raise ValueError("mean_interval of no values")
    if np.all(v == v[0]):
        return [float(v[0]), float(v[0])]
    ci = scipy.stats.bootstrap(
        (v,), np.mean, confidence_level=level, n_resamples=9999, method="BCa",
        rng=np.random.default_rng(0),
    ).confidence_interval  # fmt: skip
    return [float(ci.low), float(ci.high)]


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


def target_slope(targets: list[float], landings: list[float | None]) -> float | None:
    """The least-squares slope of the landing's x on the target's x over the landed episodes
    (see the module docstring), or None where fewer than two landed or their targets agree."""
    pairs = np.array([(t, x) for t, x in zip(targets, landings, strict=True) if x is not None])
    if len(pairs) < 2 or float(np.var(pairs[:, 0])) == 0.0:
        return None
    t, x = pairs[:, 0], pairs[:, 1]
    return float(np.cov(t, x, bias=True)[0, 1] / np.var(t))


def _progress(total: int, desc: str, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="ep", disable=not enabled, leave=False)


def _single_record(policy: Policy, env: Any, seed: int) -> dict[str, Any]:
    """One evaluation episode of a Gymnasium env, as :func:`summarize_single` reads it."""
    episode = play(parallel_view(env), parallel_policy(policy, env), seed, reset_policy=policy)
    info = episode.info
    return {
        "hit": info["hits"] > 0,
        "net_pass": bool(info["ever_net_pass"]),
        "success": bool(info["success"]),
        "target_x": float(info["target_x"]),
        "landing_x": None if info["landing_x"] is None else float(info["landing_x"]),
        "outcome": info["outcome"] or "time_limit",
        "return": float(episode.returns[SINGLE]),
        "length": episode.length,
    }


def _rally_record(policy: Policy, env: Any, seed: int) -> dict[str, Any]:
    """One rally (a parallel env), as :func:`summarize_rally` reads it."""
    episode = play(env, policy, seed)
    return {
        "hits": int(episode.info["hits"]),
        "outcome": episode.info["outcome"] or "time_limit",
        "length": episode.length,
        "returns": {agent: float(episode.returns[agent]) for agent in env.possible_agents},
    }


def summarize_single(records: list[dict[str, Any]]) -> dict[str, Any]:
    """HR, NPR, SR, AR, landing error and episode statistics of single-agent episodes."""
    n = float(len(records))
    targets = [r["target_x"] for r in records]
    landings = [r["landing_x"] for r in records]
    flags = [r["success"] for r in records]
    errors = [abs(x - t) for t, x in zip(targets, landings, strict=True) if x is not None]
    return {
        "episodes": len(records),
        "HR": 100.0 * sum(r["hit"] for r in records) / n,
        "NPR": 100.0 * sum(r["net_pass"] for r in records) / n,
        "SR": 100.0 * sum(flags) / n,
        "SR_interval": proportion_interval(sum(flags), len(records)),
        "AR": float(np.mean([r["return"] for r in records])),
        **landing_metrics(errors, len(records)),
        "by_target": target_bands(targets, landings, flags),
        "target_slope": target_slope(targets, landings),
        "mean_length": float(np.mean([r["length"] for r in records])),
        "outcomes": dict(sorted(Counter(r["outcome"] for r in records).items())),
    }


def summarize_rally(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Average / Max / Min Hits, per-agent returns and episode statistics of rallies."""
    hits = [r["hits"] for r in records]
    agents = list(records[0]["returns"])
    return {
        "episodes": len(records),
        "average_hits": float(np.mean(hits)),
        "average_hits_interval": mean_interval(hits),
        "max_hits": int(np.max(hits)),
        "min_hits": int(np.min(hits)),
        "hits": hits,
        "AR": {a: float(np.mean([r["returns"][a] for r in records])) for a in agents},
        "mean_length": float(np.mean([r["length"] for r in records])),
        "outcomes": dict(sorted(Counter(r["outcome"] for r in records).items())),
    }


def _record_and_summary(policy: Policy, env: Any) -> tuple[Policy, Any, Callable, Callable]:
    """How to play and summarise evaluation episodes of ``policy`` on ``env``, whichever kind
    of env it is: ``(policy, env, record, summarize)`` as the episodes are played."""
    if is_multi_agent(env):
        return policy, env, _rally_record, summarize_rally
    if getattr(env.unwrapped, "turn_based_rally", False):  # the rally, one swing per return
        return parallel_policy(policy, env), parallel_view(env), _rally_record, summarize_rally
    return policy, env, _single_record, summarize_single


def _check_episodes(episodes: int) -> None:
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")


def _evaluate(
    record: Callable, summarize: Callable, policy: Policy, env: Any, episodes: int, seed: int,
    progress: bool,
) -> dict[str, Any]:  # fmt: skip
    """``summarize`` of ``record``'s episodes ``seed``, ``seed + 1``, ... of one policy."""
    _check_episodes(episodes)
    with _progress(episodes, "evaluate", progress) as bar:
        return summarize([record(policy, env, seed + i) for i in _iterate(range(episodes), bar)])


def evaluate_single(
    policy: Policy, env: Any, episodes: int, seed: int = 0, progress: bool = False
) -> dict[str, Any]:
    """HR, NPR, SR (in %), AR, the landing error and episode statistics of ``policy`` on a
    Gymnasium env."""
    return _evaluate(_single_record, summarize_single, policy, env, episodes, seed, progress)


def evaluate_rally(
    policy: Policy, env: Any, episodes: int, seed: int = 0, progress: bool = False
) -> dict[str, Any]:
    """Average / Max / Min Hits and per-agent returns of ``policy`` on the PettingZoo rally.

    ``policy`` maps the observations dict to an actions dict.
    """
    return _evaluate(_rally_record, summarize_rally, policy, env, episodes, seed, progress)


def evaluate(
    policy: Policy, env: Any, episodes: int, seed: int = 0, progress: bool = False
) -> dict[str, Any]:
    """Evaluate ``policy`` on a single-agent env or on the rally, whichever ``env`` is."""
    policy, env, record, summarize = _record_and_summary(policy, env)
    return _evaluate(record, summarize, policy, env, episodes, seed, progress)


# -- one policy per episode, in parallel ---------------------------------------------------
PolicyFactory = Callable[[], tuple[Any, Callable[[int], Policy]]]
_worker_built: Any = None  # a worker process's (env, policy_for) from its factory


def _start_worker(factory: PolicyFactory) -> None:
    global _worker_built
    _worker_built = factory()
    if "torch" in sys.modules:  # (a trained policy) a second thread per worker only fights
        sys.modules["torch"].set_num_threads(1)


def _play_built(built: tuple[Any, Callable[[int], Policy]], seed: int) -> dict[str, Any]:
    env, policy_for = built
    policy, env, record, _ = _record_and_summary(policy_for(seed), env)
    return record(policy, env, seed)


def _play_in_worker(seed: int) -> dict[str, Any]:
    return _play_built(_worker_built, seed)


def evaluate_parallel(
    factory: PolicyFactory,
    episodes: int,
    seed: int = 0,
    workers: int = 1,
    progress: bool = False,
) -> dict[str, Any]:
    """:func:`evaluate` with episode ``i`` (reset seed ``seed + i``) played by its own policy,
    ``policy_for(seed + i)``, in ``workers`` processes.

    ``factory()`` (picklable: a module-level function or a ``functools.partial`` of one) builds
    ``(env, policy_for)`` once per process. A policy seeded per episode plays the same
    episodes whatever the number of workers, so the result does not depend on it (a seeded
    policy evaluated with :func:`evaluate` draws one random stream through all episodes
    instead). Workers are spawned processes of one BLAS thread each.
    """
    _check_episodes(episodes)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    seeds = range(seed, seed + episodes)
    env, _ = built = factory()
    summarize = _record_and_summary(None, env)[3]
    with _progress(episodes, "evaluate", progress) as bar:
        if workers == 1:
            records = [_play_built(built, s) for s in _iterate(seeds, bar)]
        else:
            context = get_context("spawn")
            with ProcessPoolExecutor(
                workers, mp_context=context, initializer=_start_worker, initargs=(factory,)
            ) as pool:
                records = list(_iterate(pool.map(_play_in_worker, seeds), bar))
    return summarize(records)


def _iterate(items: Any, bar: Any) -> Any:
    for item in items:
        yield item
        bar.update()
