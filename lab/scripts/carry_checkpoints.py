"""Let part-way runs' checkpoints travel to the next checkout of this repository.

A run's ``checkpoint.pt`` and ``best.pt`` are git-ignored (``results/**/*.pt``): large, never
committed. But a session's next checkout is a fresh clone plus the work tree's *uncommitted,
not ignored* files, so an ignored checkpoint is lost and a run that did not finish in one
session starts again from episode 0 (the runner moves its old logs to ``restarted-N/``). A
rally run of 2,000 episodes (~40 CPU-min) can finish in a session; a 20,000-rally swing run
(~6 CPU-h) cannot, so without this it never finishes.

This writes, in each part-way run directory (a ``checkpoint.pt`` and no ``result.json``), a
``.gitignore`` that un-ignores its two checkpoint files, and removes that file from finished
runs, so a finished run's checkpoints stay ignored and ``git add results/<table>`` never adds
one. The nested ``.gitignore`` files are ignored themselves (the root ``.gitignore``): they are
never committed, and on the next checkout the carried files are ignored again.

    .venv/bin/python lab/scripts/carry_checkpoints.py [--root results] [--every 300]

Run it before each ``git add`` of a table's runs and, during a sweep, in a loop (``--every``
seconds) so the last state of a session is marked. What travels is up to the workplace's
carry of uncommitted files; whether a checkpoint arrived shows on the next checkout as a
resumed run (``episodes.csv`` continues) or a restart.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

MARK = ".gitignore"
CARRIED = ("checkpoint.pt", "best.pt")
TEXT = (
    "# written by lab/scripts/carry_checkpoints.py: this run is part-way, so its checkpoint\n"
    "# travels to the next checkout; removed when the run finishes\n"
    + "".join(f"!{name}\n" for name in CARRIED)
)


def mark(root: Path) -> tuple[list[Path], list[Path]]:
    """Mark each part-way run under ``root`` (``*/runs/*``) and unmark each finished one;
    returns (marked, unmarked) run directories, the ones whose mark changed."""
    marked, unmarked = [], []
    for run_dir in sorted(root.glob("*/runs/*")):
        if not run_dir.is_dir():
            continue
        path = run_dir / MARK
        part_way = (run_dir / "checkpoint.pt").exists() and not (run_dir / "result.json").exists()
        if part_way and not path.exists():
            path.write_text(TEXT)
            marked.append(run_dir)
        elif not part_way and path.exists():
            if path.read_text() != TEXT:
                raise RuntimeError(f"{path} is not this script's: left alone, look at it")
            path.unlink()
            unmarked.append(run_dir)
    return marked, unmarked


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--root", type=Path, default=Path("results"))
    p.add_argument("--every", type=float, default=0.0, help="repeat every N seconds (0: once)")
    args = p.parse_args(argv)
    while True:
        marked, unmarked = mark(args.root)
        for run_dir in marked:
            print(f"carried: {run_dir}", flush=True)
        for run_dir in unmarked:
            print(f"finished, no longer carried: {run_dir}", flush=True)
        if args.every <= 0:
            return 0
        time.sleep(args.every)


if __name__ == "__main__":
    raise SystemExit(main())
