"""The Markdown table of every ``tennis2d calibrate`` result under a directory (one row a run),
then the mean SR of each task's runs, plain and calibrated.

.venv/bin/python lab/scripts/calibration_report.py results/goal-calibration \
    > results/goal-calibration/table.md
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

HEADER = (
    "| run | episodes fitted on | landed | held-out error of the shown target (px) | "
    "the policy's own error (px) | episodes | SR plain → calibrated (%) | "
    "median error plain → calibrated (px) | NPR plain → calibrated (%) |\n"
    "|---|---|---|---|---|---|---|---|---|"
)


def _px(figures: dict[str, Any], key: str) -> str:
    value = figures.get(key)
    return "–" if value is None else f"{value:.1f}"


def row(name: str, result: dict[str, Any]) -> str:
    """One run's row; a run that could not be calibrated shows its plain figures alone."""
    figures, plain = result["calibration"], result["plain"]
    calibrated = result.get("calibrated")

    def pair(key: str, sub: str | None = None) -> str:
        def value(m: dict[str, Any]) -> float:
            return float(m[key][sub] if sub else m[key])

        if calibrated is None:
            return f"{value(plain):.1f} → (none fitted)"
        return f"{value(plain):.1f} → {value(calibrated):.1f}"

    return (
        f"| {name} | {figures['episodes']:.0f} | {figures['landed']:.0f} | "
        f"{_px(figures, 'held_out_median_error_px')} | {_px(figures, 'policy_median_error_px')} | "
        f"{plain['episodes']} | {pair('SR')} | {pair('landing_error', 'median')} | "
        f"{pair('NPR')} |"
    )


def means(results: dict[str, dict[str, Any]]) -> list[str]:
    """Per task (the run name's first word): the mean SR of its runs, plain and calibrated
    (a run without a calibrator counts with its plain SR on both sides)."""
    lines = ["", "| task | runs | mean SR plain → calibrated (%) |", "|---|---|---|"]
    tasks = sorted({name.split("-")[0] for name in results})
    for task in tasks:
        runs = [r for name, r in results.items() if name.split("-")[0] == task]
        plain = [float(r["plain"]["SR"]) for r in runs]
        calibrated = [float(r.get("calibrated", r["plain"])["SR"]) for r in runs]
        lines.append(
            f"| {task} | {len(runs)} | {sum(plain) / len(plain):.1f} → "
            f"{sum(calibrated) / len(calibrated):.1f} |"
        )
    return lines


def table(root: Path) -> str:
    results = {
        path.parent.name: json.loads(path.read_text())
        for path in sorted(Path(root).glob("*/result.json"))
    }
    rows = [row(name, result) for name, result in results.items()]
    return "\n".join([HEADER, *rows, *means(results)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", help="a directory of `tennis2d calibrate --out` directories")
    print(table(Path(ap.parse_args().root)))


if __name__ == "__main__":
    main()
