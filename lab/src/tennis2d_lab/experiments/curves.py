"""Statistics of one run's learning curve and instruments: its late SR spread (stability), the
late mean of an instrument, the episodes to its plateau, the first episode reaching a level."""

from __future__ import annotations

import numpy as np

STABILITY_WINDOW = 250  # training episodes at the end of a run whose evaluations' SR spread


def stability(run: dict, window: int = STABILITY_WINDOW) -> float | None:
    """The std of the periodic evaluations' SR over the last ``window`` training episodes of a
    run (percentage points; low: the policy settled), or None without enough evaluations."""
    rows = run.get("periodic") or []
    if not rows:
        return None
    last = max(r["episode"] for r in rows)
    sr = [r["SR"] for r in rows if r["episode"] >= last - window and "SR" in r]
    # The spread of one run's own evaluations over a window (all of them, not a sample of
    # seeds): the population std, ddof 0.
    return float(np.std(sr)) if len(sr) >= 2 else None


# The learner's instruments, read from the periodic evaluations: mean over the last
# ``STABILITY_WINDOW`` training episodes (agent_training.evaluation_diagnostics).
LATE_INSTRUMENTS = {"q_overestimate_late": "q_overestimate", "saturated_late": "saturated",
                    "preact_abs_late": "preact_abs"}  # fmt: skip


def late_mean(run: dict, key: str, window: int = STABILITY_WINDOW) -> float | None:
    """The mean of periodic entry ``key`` over the last ``window`` training episodes, or None
    where the run's evaluations do not have it (runs from before the instruments)."""
    rows = [r for r in run.get("periodic") or [] if key in r]
    if not rows:
        return None
    last = max(r["episode"] for r in rows)
    return float(np.mean([r[key] for r in rows if r["episode"] >= last - window]))


# How fast a run converges (thesis Figs. 7.2-7.4 compare learning curves by eye): the first
# periodic evaluation at which the curve, smoothed over PLATEAU_WINDOW evaluations, has made
# PLATEAU_SHARE of its rise from its first evaluation to its peak. The rise, not the peak:
# an untrained rally player already returns the ball about once, and a curve that starts
# within a tenth of its peak would otherwise be timed at episode 0. Where the first
# evaluation scores 0 (every SR curve of Tables 7.1-7.2) the two are the same.
PLATEAU_WINDOW = 5


PLATEAU_SHARE = 0.9


# A curve has reached its plateau only if it got there by this share of its budget (its last
# evaluation's episode): one still rising at the end is cut off by the budget, not timed.
PLATEAU_BY = 0.8


def episodes_to_plateau(run: dict) -> float | None:
    """Training episodes until a run's smoothed periodic SR (the rally's: average hits) first
    makes ``PLATEAU_SHARE`` of its rise from its first evaluation to its peak; None without
    evaluations, where the curve never rises above its first evaluation (nothing learned: no
    plateau to time), or where it gets there only in the last ``1 − PLATEAU_BY`` of its budget
    (still rising: not measurable)."""
    rows = sorted(run.get("periodic") or [], key=lambda r: r["episode"])
    key = "SR" if any("SR" in r for r in rows) else "average_hits"
    rows = [r for r in rows if key in r]
    if not rows:
        return None
    values = np.array([float(r[key]) for r in rows])
    # a trailing mean: each evaluation with up to PLATEAU_WINDOW - 1 before it
    smoothed = np.array([values[max(0, i - PLATEAU_WINDOW + 1): i + 1].mean()
                         for i in range(len(values))])  # fmt: skip
    start, peak = float(smoothed[0]), float(smoothed.max())
    if peak <= start:
        return None
    first = int(np.argmax(smoothed >= start + PLATEAU_SHARE * (peak - start)))
    episode = float(rows[first]["episode"])
    return None if episode > PLATEAU_BY * float(rows[-1]["episode"]) else episode


def first_reaching(run: dict, level: float) -> int | None:
    """The first training episode whose periodic evaluation has SR ≥ ``level``, or None."""
    for row in sorted(run.get("periodic") or [], key=lambda r: r["episode"]):
        if row.get("SR") is not None and row["SR"] >= level:
            return int(row["episode"])
    return None
