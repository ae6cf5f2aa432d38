"""Rebuild every committed report from its committed runs, then the verdicts page.

Each ``results/<table>/report.md`` names the command that wrote it; this runs that command's
report-only form for every table that has a report (no run is trained), then ``tennis2d
verdicts --root results``. ``--check`` instead rebuilds each into a scratch copy (the runs
linked, not copied) and exits 1 naming every report whose rebuild differs from the committed
one (figures are not drawn there: only the Markdown is compared).

    .venv/bin/python lab/scripts/rebuild_reports.py [--root results] [--check]
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
import tempfile
from pathlib import Path

from tennis2d_lab.experiments import tables
from tennis2d_lab.experiments.dynamics import reproduce_table_6_1
from tennis2d_lab.experiments.specs import SPECS
from tennis2d_lab.experiments.verdicts import write_verdicts

COMMAND = re.compile(r"Command: `(tennis2d reproduce [^`]*)`")


def committed_reports(root: Path) -> dict[str, str]:
    """Each table with a committed report under ``root``: the command it says wrote it."""
    found = {}
    for name in SPECS:
        path = root / name / "report.md"
        if path.exists() and (m := COMMAND.search(path.read_text())):
            found[name] = m.group(1)
    return found


def rebuild(name: str, out: Path, command: str) -> Path:
    """The report of table ``name`` rewritten in ``out`` from the runs there (trains nothing)."""
    profile = re.search(r"--profile (\S+)", command).group(1)
    if SPECS[name].kind == "rl":
        return tables.reproduce(name, out, profile, 1, False, command, True)
    seed = re.search(r"--seed (\d+)", command)
    return reproduce_table_6_1(out, profile, 1, int(seed.group(1)) if seed else 0, False,
                               command, True)  # fmt: skip


def _scratch_copy(source: Path, dest: Path) -> None:
    """``source`` (a table's folder) in ``dest``: its runs linked, its other files copied."""
    dest.mkdir(parents=True)
    for item in source.iterdir():
        if item.name == "runs":
            (dest / "runs").symlink_to(item.resolve(), target_is_directory=True)
        elif item.is_file():
            shutil.copy2(item, dest / item.name)


def check(root: Path) -> list[str]:
    """The tables whose committed report differs from its rebuild."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    saved = Figure.savefig
    Figure.savefig = lambda self, path, *a, **k: Path(path).write_bytes(b"")  # no drawing
    stale = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for name, command in committed_reports(root).items():
                out = Path(tmp) / name
                _scratch_copy(root / name, out)
                rebuilt = rebuild(name, out, command).read_text()
                if rebuilt != (root / name / "report.md").read_text():
                    stale.append(name)
    finally:
        Figure.savefig = saved
    return stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", type=Path, default=Path("results"))
    parser.add_argument("--check", action="store_true")
    ns = parser.parse_args(argv)
    if ns.check:
        stale = check(ns.root)
        for name in stale:
            print(f"{ns.root}/{name}/report.md differs from its rebuild", file=sys.stderr)
        return 1 if stale else 0
    for name, command in committed_reports(ns.root).items():
        print(f"wrote {rebuild(name, ns.root / name, command)}", flush=True)
    print(f"wrote {write_verdicts(ns.root, command=f'tennis2d verdicts --root {ns.root}')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
