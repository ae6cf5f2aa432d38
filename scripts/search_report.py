"""The Markdown table of every ``tennis2d search`` result under a directory (one row a run).

.venv/bin/python scripts/search_report.py results/search > results/search/table.md
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

HEADER = (
    "| run | serves fitted on | landed hits | held-out landing error (px) | episodes | "
    "SR plain → searched (%) | median error plain → searched (px) | NPR plain → searched (%) |\n"
    "|---|---|---|---|---|---|---|---|"
)


def row(name: str, result: dict[str, Any]) -> str:
    """One run's row; a run whose search could not be fitted shows its plain figures alone."""
    figures, plain = result["search"], result["plain"]
    searched = result.get("searched")

    def pair(key: str, sub: str | None = None) -> str:
        def value(m: dict[str, Any]) -> float:
            return float(m[key][sub] if sub else m[key])

        if searched is None:
            return f"{value(plain):.1f} → (none fitted)"
        return f"{value(plain):.1f} → {value(searched):.1f}"

    error = figures.get("held_out_median_error_px")
    return (
        f"| {name} | {figures['episodes']:.0f} | {figures['labelled']:.0f} | "
        f"{'–' if error is None else f'{error:.1f}'} | {plain['episodes']} | {pair('SR')} | "
        f"{pair('landing_error', 'median')} | {pair('NPR')} |"
    )


def table(root: Path) -> str:
    rows = [
        row(path.parent.name, json.loads(path.read_text()))
        for path in sorted(Path(root).glob("*/result.json"))
    ]
    return "\n".join([HEADER, *rows])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", help="a directory of `tennis2d search --out` directories")
    print(table(Path(ap.parse_args().root)))


if __name__ == "__main__":
    main()
