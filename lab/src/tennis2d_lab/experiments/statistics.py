"""Statistics over training seeds, as the field reports them (Agarwal et al., 2021, *Deep RL at
the edge of the statistical precipice*), computed by ``rliable``.

A row of a table is a handful of seeds, each one final evaluation. Over them:

* :func:`over_seeds`: the mean and the standard deviation (ddof 1), the interquartile mean
  (IQM) and its 95 % stratified-bootstrap interval;
* :func:`improvement`: the probability that a run of one row scores higher than a run of the
  other (ties count half), with its bootstrap interval — how far apart two rows are.

The verdicts' rule (which decides) is :mod:`tennis2d_lab.experiments.rule`'s.

The bootstrap is seeded, so a report rebuilt from the same runs says the same. It is also slow
(rliable resamples in Python: seconds per row), so a report keeps what it computed in a
``cache`` dict (keyed by the inputs, written beside the report) and a rebuild from the same
runs computes nothing again.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.files import write_json_atomic

__all__ = ["REPS", "Improvement", "SeedStats", "StatisticsCache", "improvement", "over_seeds"]

# Bootstrap resamples: at n ≤ 10 seeds there are few distinct resamples to draw. Read at each
# call (a function given no ``reps`` uses the module's value then), so a test of how reports read
# their statistics may lower it; what the reports commit is computed at this value.
REPS = 2000
CONFIDENCE = 0.95


@dataclass(frozen=True)
class SeedStats:
    n: int
    mean: float
    std: float | None  # ddof 1; None for one seed
    iqm: float
    low: float  # the IQM's 95 % stratified-bootstrap interval (the IQM itself when n = 1)
    high: float


@dataclass(frozen=True)
class Improvement:
    """P(X > Y): a run of row X against a run of row Y, with its bootstrap interval."""

    probability: float
    low: float
    high: float
    n_x: int
    n_y: int


def _scores(values: Sequence[float], what: str) -> np.ndarray:
    x = np.asarray([float(v) for v in values], dtype=np.float64)
    if x.ndim != 1 or len(x) == 0:
        raise ValueError(f"{what}: need at least one value, got {list(values)!r}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{what}: values must be finite, got {x.tolist()}")
    return x.reshape(-1, 1)  # rliable's (runs, tasks): one task


@contextmanager
def _seeded(seed: int) -> Iterator[None]:
    """The bootstrap drawn from ``seed``, the caller's global NumPy state left as it was.
    rliable 1.2's stratified bootstraps draw their indices from the global ``np.random``
    (``update_indices``), not from the ``random_state`` they are given."""
    saved = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)


class StatisticsCache:
    """What a report's bootstraps computed, in a JSON file beside it: entries are read from the
    file, and only the entries this report used are written back (so it never grows stale).
    A missing or damaged file only costs the time to compute it again."""

    def __init__(self, path: Path | None, known: dict[str, Any] | None = None) -> None:
        self.path, self.known, self.used = path, dict(known or {}), {}

    @classmethod
    def load(cls, path: Path) -> StatisticsCache:
        try:
            known = json.loads(path.read_text()) if path.exists() else {}
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            known = {}
        return cls(path, known if isinstance(known, dict) else {})

    def get(self, key: str) -> dict[str, Any] | None:
        value = self.used.get(key, self.known.get(key))
        if isinstance(value, dict):
            self.used[key] = value
            return value
        return None

    def put(self, key: str, value: dict[str, Any]) -> None:
        self.used[key] = value

    def save(self) -> None:
        if self.path is not None:
            write_json_atomic(self.path, self.used)


def _cached(cache: StatisticsCache | None, key: str, kind: type, compute: Any) -> Any:
    """``kind(**cache[key])`` if the cache has a well-formed entry, else ``compute()``
    (recorded in the cache)."""
    known = cache.get(key) if cache is not None else None
    if known is not None:
        try:
            return kind(**known)
        except TypeError:
            pass  # an entry of another shape: computed again
    value = compute()
    if cache is not None:
        cache.put(key, asdict(value))
    return value


def _key(kind: str, *arrays: np.ndarray, reps: int, seed: int) -> str:
    return json.dumps([kind, [a.ravel().tolist() for a in arrays], reps, seed, CONFIDENCE])


def over_seeds(
    values: Sequence[float],
    reps: int | None = None,
    seed: int = 0,
    cache: StatisticsCache | None = None,
) -> SeedStats:
    """Mean, std (ddof 1), IQM and the IQM's 95 % stratified-bootstrap interval of one row
    (``reps``: :data:`REPS` when not given; ``cache``: see the module docstring)."""
    reps = REPS if reps is None else reps
    x = _scores(values, "over_seeds")
    key = _key("over_seeds", x, reps=reps, seed=seed)
    return _cached(cache, key, SeedStats, lambda: _over_seeds(x, reps, seed))


def _over_seeds(x: np.ndarray, reps: int, seed: int) -> SeedStats:
    from rliable import library, metrics

    n = len(x)
    iqm = float(metrics.aggregate_iqm(x))
    if n == 1:
        low = high = iqm
    else:
        with _seeded(seed):
            _, intervals = library.get_interval_estimates(
                {"row": x}, lambda s: np.array([metrics.aggregate_iqm(s)]), reps=reps,
                confidence_interval_size=CONFIDENCE,
            )  # fmt: skip
        low, high = (float(v) for v in intervals["row"][:, 0])
    std = float(np.std(x, ddof=1)) if n >= 2 else None
    return SeedStats(n, float(x.mean()), std, iqm, low, high)


def improvement(
    x: Sequence[float],
    y: Sequence[float],
    reps: int | None = None,
    seed: int = 0,
    cache: StatisticsCache | None = None,
) -> Improvement:
    """P(a run of ``x`` scores above a run of ``y``) with its 95 % bootstrap interval
    (``reps``: :data:`REPS` when not given)."""
    reps = REPS if reps is None else reps
    sx, sy = _scores(x, "improvement (x)"), _scores(y, "improvement (y)")
    key = _key("improvement", sx, sy, reps=reps, seed=seed)
    return _cached(cache, key, Improvement, lambda: _improvement(sx, sy, reps, seed))


def _improvement(sx: np.ndarray, sy: np.ndarray, reps: int, seed: int) -> Improvement:
    from rliable import library, metrics

    with _seeded(seed):
        points, intervals = library.get_interval_estimates(
            {"x,y": (sx, sy)}, metrics.probability_of_improvement, reps=reps,
            confidence_interval_size=CONFIDENCE,
        )  # fmt: skip
    low, high = (float(v) for v in np.ravel(intervals["x,y"]))
    return Improvement(float(points["x,y"]), low, high, len(sx), len(sy))
