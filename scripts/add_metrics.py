"""Add the final-evaluation metrics that came after a finished single-task run was evaluated
(``by_target``, SR by band of the target's x; ``target_slope``, how far the landing follows the
target) by playing its final evaluation again.

The final evaluation is deterministic (the best model, episodes from seed 0), so replaying it
reproduces every stored number; this script checks that it does (HR, NPR, SR, AR, the landing
error quartiles) on this machine and refuses to touch a run whose replay differs. Only then are
the missing ones (``ADDED``) added to the run's ``result.json`` (atomically); nothing else
changes. Runs that already have them, rally runs and runs without ``best.pt`` are skipped.

    .venv/bin/python scripts/add_metrics.py results/agents [results/calibration ...]

Then rebuild the report: ``tennis2d reproduce agents --profile full --out results/agents
--report-only``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from tennis2d.experiments.loading import load_run, read_run_config
from tennis2d.experiments.rl import final_evaluation
from tennis2d.files import write_json_atomic

CHECKED = ("HR", "NPR", "SR", "AR", "SR_10", "SR_20", "SR_40", "SR_80")
ADDED = ("by_target", "target_slope")


def _same(stored: dict, replayed: dict) -> list[str]:
    """The names of the stored numbers that the replay does not reproduce."""
    differ = [k for k in CHECKED if not math.isclose(stored[k], replayed[k], abs_tol=1e-9)]
    a, b = stored["landing_error"], replayed["landing_error"]
    differ += [f"landing_error.{k}" for k in a if a[k] != b[k]]
    return differ


def add(run_dir: Path) -> str:
    result_path = run_dir / "result.json"
    result = json.loads(result_path.read_text())
    cfg = read_run_config(run_dir)
    if cfg.rally:
        return "rally: skipped"
    if all(k in e for e in result["evaluations"].values() for k in ADDED):
        return "has them"
    if not (run_dir / "best.pt").exists():
        return "no best.pt: skipped"
    policy, predictor = load_run(run_dir, cfg=cfg)
    for name, stored in result["evaluations"].items():
        missing = [k for k in ADDED if k not in stored]
        if not missing:
            continue
        replayed = final_evaluation(cfg, policy, cfg.evaluation.dynamics[name], predictor)
        differ = _same(stored, replayed)
        if differ:
            return f"replay differs ({', '.join(differ)}): left as it was"
        stored |= {k: replayed[k] for k in missing}
    write_json_atomic(result_path, result)
    return "added"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("tables", nargs="+", type=Path, help="reproduce --out directories")
    args = parser.parse_args()
    for table in args.tables:
        for run_dir in sorted((table / "runs").iterdir()):
            if (run_dir / "result.json").exists():
                print(f"{run_dir}: {add(run_dir)}", flush=True)


if __name__ == "__main__":
    main()
