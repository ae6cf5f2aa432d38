"""Copy finished runs one table already has into another table that plans the same runs.

Two tables often plan a run with the same config and seed under different ids: the agents
table's ``serve-sac-ours-plain-seed0`` is the learning study's ``serve-sac-ours-seed0``. Training
it twice costs an hour and gives the same numbers (on the same machine), so this copies the run
directory instead, after checking that the two configs are equal key for key, and leaves a
``COPIED.md`` that says where the run came from. The runner then treats the copy as finished.

    python lab/scripts/copy_runs.py calibration results/calibration agents results/agents \\
        --profile full --only '*-ours-plain-seed[01]'

Only finished runs (a ``result.json`` whose config is the one the source table plans) are
copied; a destination run that already exists is left alone (``--dry-run`` lists the pairs).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import shutil
import sys
from pathlib import Path

from tennis2d.files import write_json_atomic
from tennis2d_lab.experiments.reports import run_tags
from tennis2d_lab.experiments.runner import Run
from tennis2d_lab.experiments.tables import finished_result, plan_runs, profile_of, rl_spec

# The runner's own files that a copy must not carry: the lock of the process that ran it.
_NOT_COPIED = {".lock"}


def _finished_by_config(table: str, out_dir: Path, profile: str) -> dict[str, Run]:
    """The source table's finished runs, keyed by their config (as canonical JSON)."""
    spec = rl_spec(table)
    return {json.dumps(run.config, sort_keys=True): run
            for run in plan_runs(spec, profile_of(spec, profile), profile)
            if finished_result(out_dir, run) is not None}  # fmt: skip


def pairs(
    source: str, source_out: Path, dest: str, dest_out: Path, profile: str, only: str | None
) -> list[tuple[Run, Run]]:
    """(source run, destination run) for each destination run whose config a finished source
    run has exactly, and which the destination does not have yet."""
    spec = rl_spec(dest)
    finished = _finished_by_config(source, source_out, profile)
    out = []
    for run in plan_runs(spec, profile_of(spec, profile), profile):
        if only is not None and not fnmatch.fnmatchcase(run.id, only):
            continue
        if (dest_out / "runs" / run.id).exists():
            continue
        match = finished.get(json.dumps(run.config, sort_keys=True))
        if match is not None:
            out.append((match, run))
    return out


def copy_run(source_out: Path, source: Run, dest_out: Path, dest: Run, source_table: str) -> None:
    """Copy one run directory, rewriting the result's id and tags; the result lands last (and
    atomically), so an interrupted copy is not a finished run."""
    src_dir = source_out / "runs" / source.id
    dst_dir = dest_out / "runs" / dest.id
    tmp = dst_dir.with_name(dst_dir.name + ".copying")
    if tmp.exists():
        shutil.rmtree(tmp)
    shutil.copytree(src_dir, tmp, ignore=lambda _d, names: [n for n in names if n in _NOT_COPIED])
    result = json.loads((tmp / "result.json").read_text())
    (tmp / "result.json").unlink()
    group, row = run_tags(dest.id)
    result.update(id=dest.id, group=group, row=row)
    (tmp / "COPIED.md").write_text(
        f"The same run as {source_out / 'runs' / source.id} ({source_table}; identical config "
        "and seed): copied, not re-trained.\n"
    )
    tmp.rename(dst_dir)
    write_json_atomic(dst_dir / "result.json", result)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("source", help="the table whose finished runs are copied (e.g. calibration)")
    p.add_argument("source_out", type=Path, help="its output folder (e.g. results/calibration)")
    p.add_argument("dest", help="the table that plans the same runs (e.g. agents)")
    p.add_argument("dest_out", type=Path, help="its output folder (e.g. results/agents)")
    p.add_argument("--profile", default="full")
    p.add_argument("--only", help="a glob over the destination's run ids")
    p.add_argument("--dry-run", action="store_true", help="list the pairs, copy nothing")
    args = p.parse_args(argv)
    try:
        todo = pairs(args.source, args.source_out, args.dest, args.dest_out, args.profile,
                     args.only)  # fmt: skip
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for source, dest in todo:
        print(f"{args.source}/{source.id} -> {args.dest}/{dest.id}")
        if not args.dry_run:
            copy_run(args.source_out, source, args.dest_out, dest, args.source)
    if not todo:
        print("nothing to copy: no destination run has a finished source run of its config")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
