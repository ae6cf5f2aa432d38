"""Which goal calibrator generalises best from a few hundred episodes of a policy's plain play?

Plays a finished single-task run's best policy plain (no calibration) for ``--episodes``
episodes, as the calibration phase does, fits each calibrator on the first ``--fit-share`` of
the episodes that landed and reports the held-out error of the shown goal (how far the goal it
would show for an achieved landing is from the goal that was shown) on the rest, median and
90th percentile, in observation units and px:

    .venv/bin/python lab/scripts/calibrator_probe.py results/agents/runs/<run> \
        [--episodes 1000] [--fit-share 0.3] [--save-starts starts.npz]
    .venv/bin/python lab/scripts/calibrator_probe.py <run> --starts starts.npz   # no play

The calibrators: none (show the wanted goal), the package's MLP, five MLPs, its Gaussian
process, and two scikit-learn regressions (gradient boosting, 5 nearest neighbours) on the
same inputs as the GP (the first observation's entries that vary, each once, standardised) for
the same correction ``shown − achieved``. A probe of the calibrator alone: the SR it gives
needs the policy to play with it (``tennis2d calibrate``).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from tennis2d_lab.agents.goal_calibration import (
    GoalCalibrationConfig,
    make_calibrator,
    varying_columns,
)


def _errors(predicted: np.ndarray, shown: np.ndarray) -> dict[str, float]:
    error = np.abs(np.asarray(predicted) - shown)
    return {"median": float(np.median(error)), "q90": float(np.quantile(error, 0.9))}


def compare(
    starts: np.ndarray,
    achieved: np.ndarray,
    shown: np.ndarray,
    goal_indices: list[int],
    fit_share: float = 0.3,
    seed: int = 0,
    fit_steps: int = 3000,
) -> dict[str, dict[str, float]]:
    """Held-out errors of the shown goal of each calibrator, fitted on the first ``fit_share``
    of the episodes (in their order of play), judged on the rest."""
    from sklearn.ensemble import HistGradientBoostingRegressor
    from sklearn.neighbors import KNeighborsRegressor

    n = round(len(starts) * fit_share)
    if n < 32 or len(starts) - n < 1:
        raise ValueError(f"need >= 32 fitted and >= 1 held-out episodes, got {len(starts)}")
    fit, out = slice(0, n), slice(n, None)
    results = {"none": _errors(achieved[out], shown[out])}
    dim = starts.shape[1]
    for name, settings in (
        ("MLP (256, 256)", {"fit_steps": fit_steps}),
        ("five MLPs", {"fit_steps": fit_steps, "ensemble": 5}),
        ("GP, Matérn 5/2", {"model": "gp"}),
    ):
        config = GoalCalibrationConfig(episodes=max(n, 32), held_out=0.0, **settings)
        calibrator = make_calibrator(dim, goal_indices, config, seed=seed)
        calibrator.fit(starts[fit], achieved[fit], shown[fit], torch.Generator().manual_seed(seed))
        results[name] = _errors(calibrator.shown_goal(starts[out], achieved[out]), shown[out])
    x = starts.astype(np.float64)
    x[:, goal_indices] = achieved[:, None]
    columns = varying_columns(x[fit])
    z = (x[:, columns] - x[fit][:, columns].mean(0)) / x[fit][:, columns].std(0)
    correction = shown - achieved
    for name, model in (
        ("gradient boosting", HistGradientBoostingRegressor(max_iter=300, learning_rate=0.05,
                                                            random_state=seed)),
        ("5 nearest neighbours", KNeighborsRegressor(5, weights="distance")),
    ):  # fmt: skip
        model.fit(z[fit], correction[fit])
        results[name] = _errors(achieved[out] + model.predict(z[out]), shown[out])
    return results


def _table(results: dict[str, dict[str, float]], px_per_unit: float) -> str:
    lines = [
        "| calibrator | median | 90th percentile | median (px) | 90th percentile (px) |",
        "|---|---|---|---|---|",
    ]
    for name, e in results.items():
        lines.append(
            f"| {name} | {e['median']:.4f} | {e['q90']:.4f} | {e['median'] * px_per_unit:.1f} "
            f"| {e['q90'] * px_per_unit:.1f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from tennis2d_lab.experiments import loading, rl
    from tennis2d_lab.experiments.calibration import collect_starts, goal_spec

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="a finished single-task run directory (best.pt, run.json)")
    ap.add_argument("--episodes", type=int, default=1000, help="plain episodes to play")
    ap.add_argument("--fit-share", type=float, default=0.3, help="share fitted, in play order")
    ap.add_argument("--starts", help="an .npz of --save-starts: judge on it, play nothing")
    ap.add_argument("--save-starts", help="write the played episodes here (.npz)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args(argv)
    cfg = replace(loading.read_run_config(args.run), goal_calibration=None)
    env = rl.make_env(cfg, "train")
    if args.starts:
        with np.load(args.starts, allow_pickle=False) as saved:
            starts, achieved, shown = saved["starts"], saved["achieved"], saved["shown"]
    else:
        policy, _ = loading.load_run(args.run, cfg=cfg)
        starts, achieved, shown = collect_starts(cfg, policy, args.episodes, progress=True, env=env)
    if args.save_starts:
        np.savez(args.save_starts, starts=starts, achieved=achieved, shown=shown)
    indices = list(goal_spec(cfg, env).indices)
    results = compare(starts, achieved, shown, indices, args.fit_share, cfg.seed)
    base: Any = env.unwrapped
    px_per_unit = base.x_from_obs(1.0) - base.x_from_obs(0.0)
    if args.json:
        print(json.dumps({"run": str(args.run), "episodes": len(starts), "results": results}))
    else:
        n = round(len(starts) * args.fit_share)
        print(f"{Path(args.run).name}: {n} episodes fitted, {len(starts) - n} held out\n")
        print(_table(results, px_per_unit))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
