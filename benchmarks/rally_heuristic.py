"""Speed of the rally heuristic (the oracle planner of both rackets): seconds per return.

The same rallies (reset seeds 0, 1, ...) are played by the planner without its savings (the
baseline: every search runs all its CEM iterations unless a plan lands within 10 px of the
aim, and a search follows every step that found no return), then with each saving added in
turn (see ``RallyHeuristic``): a search in which no swing touches the ball stops after one
iteration; no search until the ball's predicted free flight nearly reaches the racket; a
search stops at a plan of cost at most 60; a search starts from the last returning plan;
after the hit, the ball's flight out of the racket's reach is integrated in Python instead of
stepping a world (this changes no plan: the rallies of "+ warm" and "+ flight" are the very
same); a search stops at cost 200 (the default). For each it prints the returns (hits) per
rally, the searches and simulated candidate swings per return, seconds per return, and the
speed-up in seconds per return against the baseline measured in this same run. A saving that
made the planner worse would show as fewer returns per rally.

    .venv/bin/python benchmarks/rally_heuristic.py [--rallies 5] [--reward counter_hit]
        [--max-cycles 3000] [--only NAME ...]

A rally ends at its first miss or at the time limit (3,000 steps, 200 s, about 140 returns),
so the variants play rallies of different lengths: compare seconds *per return*, and returns
per rally for skill.
"""

from __future__ import annotations

import argparse
import time

from tennis2d.episodes import play
from tennis2d.policies import RallyHeuristic
from tennis2d.rally_v0 import parallel_env

_OFF = {
    "give_up": False, "wait_for_reach": False, "warm_start": False, "tolerance": 10.0,
    "predict_flight": False,
}  # fmt: skip
_WAIT = {**_OFF, "give_up": True, "wait_for_reach": True}
VARIANTS = {
    "baseline": _OFF,
    "give up": {**_OFF, "give_up": True},
    "+ wait": _WAIT,
    "+ tolerance 60": {**_WAIT, "tolerance": 60.0},
    "+ warm": {**_WAIT, "tolerance": 60.0, "warm_start": True},
    "+ flight": {**_WAIT, "tolerance": 60.0, "warm_start": True, "predict_flight": True},
    "+ tolerance 200 (default)": {},
}


class _Counting:
    """Counts the searches and the candidate swings a policy's planners simulate."""

    def __init__(self, policy: RallyHeuristic) -> None:
        self.searches = self.candidates = 0
        for planner in policy.planners:
            planner.plan = self._wrap(planner.plan)

    def _wrap(self, plan):
        def counted(physics, score, *args, **kwargs):
            def counted_score(world, swing):
                self.candidates += 1
                return score(world, swing)

            self.searches += 1
            return plan(physics, counted_score, *args, **kwargs)

        return counted


def measure(options: dict, rallies: int, reward: str, max_cycles: int) -> dict[str, float]:
    env = parallel_env(reward=reward, max_cycles=max_cycles)
    policy = RallyHeuristic(env, **options)
    counts = _Counting(policy)
    hits = 0
    start = time.perf_counter()
    for seed in range(rallies):
        hits += play(env, policy, seed=seed).info["hits"]
    seconds = time.perf_counter() - start
    return {"hits": hits, "seconds": seconds, "searches": counts.searches,
            "candidates": counts.candidates}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rallies", type=int, default=5)
    parser.add_argument("--reward", default="counter_hit")
    parser.add_argument("--max-cycles", type=int, default=3000, help="a rally's length cap")
    parser.add_argument(
        "--only", nargs="+", choices=list(VARIANTS), help="these variants (and the baseline)"
    )
    args = parser.parse_args()
    names = ["baseline", *(n for n in args.only if n != "baseline")] if args.only else VARIANTS
    results = {
        name: measure(VARIANTS[name], args.rallies, args.reward, args.max_cycles) for name in names
    }
    base = results["baseline"]
    base_per_return = base["seconds"] / max(base["hits"], 1)
    print(f"{args.rallies} rallies ({args.reward}, at most {args.max_cycles} control steps), "
          f"seeds 0..{args.rallies - 1}")  # fmt: skip
    print(f"{'variant':<26} {'returns/rally':>13} {'searches/ret':>12} {'swings/ret':>10} "
          f"{'s/return':>9} {'speed-up':>9}")  # fmt: skip
    for name, r in results.items():
        n = max(r["hits"], 1)
        per_return = r["seconds"] / n
        print(f"{name:<26} {r['hits'] / args.rallies:>13.1f} {r['searches'] / n:>12.2f} "
              f"{r['candidates'] / n:>10.0f} {per_return:>9.3f} "
              f"{base_per_return / per_return:>8.1f}x")  # fmt: skip


if __name__ == "__main__":
    main()
