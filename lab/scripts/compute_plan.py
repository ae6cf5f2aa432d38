"""What the full protocol of the thesis's tables still needs, and what it will cost, estimated
from the runs that finished.

For each table (and the held-out runs, ``headline`` and ``headline-rally``): the runs the full
profile plans, split into the thesis's rows (those it gives numbers for or its claims
compare), our agent's rows (those our claims compare, the ``OURS_ALSO`` rows the plan asks for
beside them, and every held-out run at all its seeds) and the other rows beyond the thesis
(studies of our own, optional), how many have finished (in ``results/<table>``), the CPU-hours
the missing ones need and the CPU-hours the finished ones recorded (spent, set-aside runs
included). A missing run's cost is the median CPU seconds (``result.json``'s ``compute``) of
finished runs of the same kind (``kind``: task, algorithm, style, self-play, episodes,
DynARL's predictor, and whether it starts from its twin's training) anywhere under
``results/``. Where no run of the kind recorded one (``estimate``): its learner's plain run
of the task (full-episode, no predictor) times the factor the style or predictor costs
another learner on the task; else the agent steps a finished run of the kind played (runs
from before the record have their ``episodes.csv``) times the CPU seconds per agent step
that recorded runs of its task, learner, style, self-play (and predictor, where one did)
took; else ``FALLBACK_HOURS``. ``--validate`` scores both estimates on the kinds that did
record, each estimated as if it had not. A missing run part-way through, with a checkpoint
it will continue from, costs the share of its work still to do (its kind's episode lengths
where a finished run has them: a rally's episodes grow longer as its players learn).

    .venv/bin/python lab/scripts/compute_plan.py [--root results] [--seeds-ours 3] [--rows]
        [--update results/README.md] [--validate]

Prints a Markdown table; ``--rows`` adds one line per thesis or our-agent row with runs still
to do: finished / planned, the part-way runs' checkpointed episodes, the CPU-hours left.
``--update FILE`` writes both tables and the time they were counted into FILE, in place of
the ones there (results/README.md holds the plan of its date).
"""

from __future__ import annotations

import argparse
import datetime
import json
import re
import statistics
import sys
from pathlib import Path

from tennis2d.files import write_text_atomic
from tennis2d_lab.agents.agent_training import checkpointed_episode, logged_episode_lengths
from tennis2d_lab.experiments.reports import run_tags
from tennis2d_lab.experiments.runner import Run, run_dir
from tennis2d_lab.experiments.specs import SPECS
from tennis2d_lab.experiments.table_spec import RLTable
from tennis2d_lab.experiments.tables import finished_result, plan_runs, profile_of, twin_config

TABLES = ("table-4.1", "table-4.2", "table-5.1", "table-7.1", "table-7.2", "table-7.3",
          "headline", "headline-rally")  # fmt: skip

# CPU-hours per run where no finished run of the kind recorded its compute (measured on the
# AMD EPYC these machines have, one core each: a thesis DDPG run 6-15 min, a SAC run 12-33 min,
# a 2,000-episode DDPG rally about 80 min, a 40,000-rally swing run about 12 h).
FALLBACK_HOURS = {("single", "ddpg"): 0.2, ("single", "td3"): 0.3, ("single", "sac"): 0.45,
                  ("rally", "ddpg"): 1.3, ("rally", "td3"): 1.5, ("rally", "sac"): 1.8,
                  ("swing", "sac"): 6.0}  # fmt: skip
# A run that starts from its twin's training (``tables.start_from_twin``) costs its phase and
# evaluations alone: a GP calibration on 1,000 episodes, then two final evaluations.
FALLBACK_FROM_TWIN_HOURS = 0.15


# Our agent's rows that no claim compares but the plan (issue 34) asks for: trained
# nonstationary beside the thesis's nonstationary row, the bound DynARL is read against.
OURS_ALSO = {"table-7.1": {("counter", "nonstationary-sac-ours")},
             "table-7.2": {("smash", "nonstationary-sac-ours")}}  # fmt: skip
LEARNERS = ("thesis", "ours", "other")


def learner_of(spec: RLTable, group: str, row: str) -> str:
    """Whose row it is: the thesis's, our agent's (compared by our claims, in ``OURS_ALSO``,
    or held out), or another row beyond the thesis."""
    if spec.held_out:  # our agents' held-out figures
        return "ours"
    thesis = {
        (c.group, r) for c in spec.claims if c.learner == "thesis" for r in (c.better, c.worse)
    }
    ours = {(c.group, r) for c in spec.claims if c.learner == "ours" for r in (c.better, c.worse)}
    if row in spec.thesis.get(group, {}) or (group, row) in thesis:
        return "thesis"
    return "ours" if (group, row) in ours | OURS_ALSO.get(spec.name, set()) else "other"


def kind(config: dict, from_twin: bool = False) -> tuple:
    """What sets a run's cost: its task, learner, style, self-play, budget, DynARL's
    predictor (a learned model costs a forward pass per imagined transition), and whether it
    trains at all or starts from its twin's training."""
    augment = config.get("augment") or {}
    # A config that leaves the style out plays the default, full-episode (RunConfig.style).
    return (config.get("task"), config.get("algo"), config.get("style") or "fe",
            bool(config.get("self_play")), config.get("episodes"),
            augment.get("predictor"), bool(augment.get("finetune")), from_twin)  # fmt: skip


def rate_class(key: tuple) -> tuple:
    """What sets a kind's CPU seconds per agent step: its task, learner, style, self-play and
    DynARL's predictor (on Smash a learnt model more than doubled DDPG's cost a step: 29.0
    against 11.5 ms, medians), not its budget."""
    return (*key[:4], key[5])


def plain_kind(key: tuple) -> tuple:
    """The kind's learner trained plainly on its task at its budget: full-episode, no
    predictor, no fine-tuning, trained itself."""
    task, algo, _style, self_play, episodes, *_ = key
    return (task, algo, "fe", self_play, episodes, None, False, False)


def from_twin(run: Run, planned: list[Run]) -> bool:
    """Whether ``run`` (a row with a post-training phase) will start from a twin the table
    plans: the same config without the phase (``tables.start_from_twin``)."""
    plain = twin_config(run)
    return plain is not None and any(other.config == plain for other in planned)


def recorded_results(root: Path) -> dict[Path, dict]:
    """Every finished run's ``result.json`` under ``root`` (each table's, planned or set aside),
    by its run directory, read once for the plan's figures."""
    results = {}
    for path in sorted(root.glob("*/runs/*/result.json")):
        try:
            results[path.parent] = json.loads(path.read_text())
        except (OSError, ValueError):  # a torn or unreadable file: not finished
            continue
    return results


def recorded_costs(results: dict[Path, dict]) -> dict[tuple, list[float]]:
    """Per kind, the CPU-hours its finished runs recorded."""
    costs: dict[tuple, list[float]] = {}
    for result in results.values():
        try:
            seconds = float(result["compute"]["cpu_seconds"])
        except (KeyError, TypeError, ValueError):
            continue
        twin = "trained_by" in (result.get("train") or {})
        costs.setdefault(kind(result.get("config", {}), twin), []).append(seconds / 3600)
    return costs


def spent_hours(results: dict[Path, dict], table_dir: Path) -> tuple[float, int]:
    """The CPU-hours the table's finished runs (every planned or set-aside run with a
    ``result.json``) recorded, and how many recorded it (runs from before the record did not)."""
    hours, recorded = 0.0, 0
    for directory, result in results.items():
        if directory.parent != table_dir / "runs":
            continue
        try:
            hours += float(result["compute"]["cpu_seconds"]) / 3600
            recorded += 1
        except (KeyError, TypeError, ValueError):
            continue
    return hours, recorded


def _lengths(directory: Path) -> list[int]:
    """A run's training episodes' lengths in agent steps, in order (``episodes.csv``; empty
    if it has none or they cannot be read)."""
    try:
        return logged_episode_lengths(directory)
    except (OSError, ValueError):
        return []


def recorded_rates(results: dict[Path, dict]) -> dict[tuple, list[float]]:
    """Per kind, the CPU-hours per agent step of each finished run that trained (not started
    from a twin) and recorded its compute; ``estimate`` pools them by ``rate_class``."""
    rates: dict[tuple, list[float]] = {}
    for directory, result in results.items():
        try:
            seconds = float(result["compute"]["cpu_seconds"])
        except (KeyError, TypeError, ValueError):
            continue
        if "trained_by" in (result.get("train") or {}):
            continue
        steps = sum(_lengths(directory))
        if steps > 0:
            rates.setdefault(kind(result.get("config", {})), []).append(seconds / 3600 / steps)
    return rates


WAYS = ("recorded", "factor", "per step")


def estimate(
    key: tuple,
    costs: dict,
    rates: dict | None = None,
    profiles: dict | None = None,
    ways: tuple[str, ...] = WAYS,
) -> tuple[float | None, str]:
    """The CPU-hours one run of kind ``key`` takes from start to end, and how it was found,
    the first of ``ways`` that can: ``recorded``, the median its kind recorded; ``factor``,
    its plain kind's median times the factor the kind costs another learner over that
    learner's plain kind (the median over the learners that have both); ``per step``, a
    finished run's agent steps (its work profile) times the median CPU per step of the
    recorded runs of its rate class, or where that has none of the class without the
    predictor (in the DDPG rally, 28-34 ms a step with each predictor or none: medians);
    else (None, ``fallback``)."""
    if "recorded" in ways and costs.get(key):
        return statistics.median(costs[key]), "recorded"
    plain = plain_kind(key)
    if "factor" in ways and plain != key and costs.get(plain):
        factors = []
        for other in sorted({k[1] for k in costs if k[1]} - {key[1]}):
            mine, base = (*key[:1], other, *key[2:]), (*plain[:1], other, *plain[2:])
            if costs.get(mine) and costs.get(base):
                factors.append(statistics.median(costs[mine]) / statistics.median(costs[base]))
        if factors:
            return statistics.median(costs[plain]) * statistics.median(factors), "factor"
    profile = (profiles or {}).get(key)
    if "per step" in ways and profile and not key[7]:
        for same in (rate_class, lambda k: rate_class(k)[:4]):
            per_step = [r for k, v in (rates or {}).items() if same(k) == same(key) for r in v]
            if per_step:
                return sum(profile) * statistics.median(per_step), "per step"
    return None, "fallback"


def whole_hours(
    config: dict,
    twin: bool,
    costs: dict,
    rates: dict | None = None,
    profiles: dict | None = None,
) -> float:
    """The CPU-hours one run of ``config`` takes from start to end (``estimate``, else the
    fallback)."""
    hours, _how = estimate(kind(config, twin), costs, rates, profiles)
    return fallback(config, twin) if hours is None else hours


def validation_lines(costs: dict, rates: dict, profiles: dict) -> list[str]:
    """Each kind that recorded its compute, estimated both ways as if it had not (its own
    runs' costs and rates left out): by its agent steps (its finished runs' work profile) and
    by the factor, against the median it recorded."""
    lines = ["| kind: task, learner, style, self-play, episodes, predictor, fine-tuned, from "
             "twin | runs | recorded CPU-h | per step: estimated (× recorded) | factor: "
             "estimated (× recorded) |", "|---|---|---|---|---|"]  # fmt: skip
    ratios: dict[str, list[float]] = {"per step": [], "factor": []}
    for key in sorted(costs, key=str):
        others = {k: v for k, v in costs.items() if k != key}
        left = {k: v for k, v in rates.items() if k != key}
        recorded = statistics.median(costs[key])
        cells = []
        for how in ("per step", "factor"):
            hours, _found = estimate(key, others, left, profiles, ways=(how,))
            if hours is None:
                cells.append("–")
                continue
            ratios[how].append(hours / recorded)
            cells.append(f"{hours:.3f} ({hours / recorded:.2f})")
        lines.append(
            f"| {', '.join(map(str, key))} | {len(costs[key])} | {recorded:.3f} | "
            f"{' | '.join(cells)} |"
        )
    for how, got in ratios.items():
        if got:
            lines.append(
                f"\n{how}: {len(got)} kinds, estimated / recorded median "
                f"{statistics.median(got):.2f}, from {min(got):.2f} to {max(got):.2f}"
            )
    return lines


def fallback(config: dict, twin: bool = False) -> float:
    if twin:
        return FALLBACK_FROM_TWIN_HOURS
    protocol = "swing" if config.get("style") == "swing" else (
        "rally" if config.get("task") == "rally" else "single")  # fmt: skip
    hours = FALLBACK_HOURS.get((protocol, config.get("algo")), 0.5)
    if protocol == "swing":
        return hours * config.get("episodes", 20_000) / 20_000
    return hours * config.get("episodes", 1000) / (2000 if protocol == "rally" else 1000)


def work_profiles(results: dict[Path, dict]) -> dict[tuple, list[float]]:
    """Per kind of run, the episode lengths (agent steps) of one finished run of that kind, in
    order: how a run's work spreads over its episodes. A rally learner's late episodes are its
    long ones (the 40,000-rally swing run of Table 7.3, seed 0, played 79 % of its swings after
    rally 20,750), so its episodes left are not its share of the work left."""
    profiles: dict[tuple, list[float]] = {}
    for directory, result in results.items():
        try:
            twin = "trained_by" in (result.get("train") or {})
            key = kind(result.get("config", {}), twin)
        except (AttributeError, TypeError):  # a result whose config or train is not an object
            continue
        if key in profiles:
            continue
        lengths = _lengths(directory)
        if lengths and sum(lengths) > 0:
            profiles[key] = lengths
    return profiles


def share_left(table_dir: Path, run: Run, profile: list[float] | None = None) -> float:
    """The share of ``run``'s training still to do: 1 unless it has a checkpoint to continue
    from; then the work after it, by ``profile`` (its kind's episode lengths, scaled to its
    episodes) where there is one, else its episodes left over all its episodes."""
    at = checkpointed_episode(run_dir(table_dir, run))
    episodes = int(run.config.get("episodes") or 0)
    if at is None or episodes <= 0:
        return 1.0
    if profile:
        start = min(len(profile), round(at / episodes * len(profile)))
        return sum(profile[start:]) / sum(profile)
    return max(0.0, 1.0 - at / episodes)


def cost_hours(
    table_dir: Path,
    run: Run,
    planned: list[Run],
    costs: dict,
    profiles: dict | None = None,
    rates: dict | None = None,
) -> float:
    """The CPU-hours ``run`` still needs: a whole run of its kind (``whole_hours``) times the
    share of its work still to do (``work_profiles``)."""
    twin = from_twin(run, planned)
    whole = whole_hours(run.config, twin, costs, rates, profiles)
    return whole * share_left(table_dir, run, (profiles or {}).get(kind(run.config, twin)))


def counted(spec: RLTable, run: Run, learner: str, seeds_ours: int) -> bool:
    """Whether the plan counts ``run`` for ``learner``: every seed of a thesis or held-out
    row, the first ``seeds_ours`` seeds of the others."""
    group, row = run_tags(run.id)
    return learner_of(spec, group, row) == learner and (
        learner == "thesis" or spec.held_out or run.config["seed"] < seeds_ours
    )


def row_lines(
    root: Path,
    seeds_ours: int,
    costs: dict,
    profiles: dict | None = None,
    rates: dict | None = None,
) -> list[str]:
    """One line per thesis or our-agent row with runs still to do: its finished runs, the
    part-way ones with the episode their checkpoint holds, and the CPU-hours left."""
    lines = [
        "| table | row | whose | finished / planned | part-way: checkpointed episode | "
        "CPU-h left |",
        "|---|---|---|---|---|---|",
    ]
    for name in TABLES:
        spec = SPECS[name]
        runs = plan_runs(spec, profile_of(spec, "full"), "full")
        rows: dict[tuple[str, str], list[Run]] = {}
        for run in runs:
            for learner in ("thesis", "ours"):
                if counted(spec, run, learner, seeds_ours):
                    rows.setdefault((learner, "-".join(run_tags(run.id))), []).append(run)
        for (learner, row), mine in rows.items():
            missing = [r for r in mine if finished_result(root / name, r) is None]
            if not missing:
                continue
            part_way = []
            for r in missing:
                at = checkpointed_episode(run_dir(root / name, r))
                if at is not None:
                    part_way.append(f"seed {r.config['seed']}: {at:,} of {r.config['episodes']:,}")
            hours = sum(cost_hours(root / name, r, runs, costs, profiles, rates) for r in missing)
            lines.append(
                f"| {name} | {row} | {learner} | {len(mine) - len(missing)} / {len(mine)} | "
                f"{'; '.join(part_way) or '–'} | {hours:.1f} |"
            )
    return lines


def totals_lines(
    root: Path,
    seeds_ours: int,
    results: dict,
    costs: dict,
    profiles: dict,
    rates: dict | None = None,
) -> list[str]:
    """The plan's table: per table, each learner's finished / planned runs and missing
    CPU-hours, and the CPU-hours spent; then the totals."""
    lines = [
        "| table | thesis rows: finished / 5 seeds | missing CPU-h | our rows: finished / "
        f"{seeds_ours} seeds | missing CPU-h | other rows beyond the thesis: finished / "
        f"{seeds_ours} seeds | missing CPU-h | spent CPU-h (runs that recorded it) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    total = dict.fromkeys((*LEARNERS, "spent"), 0.0)
    for name in TABLES:
        spec = SPECS[name]
        runs = plan_runs(spec, profile_of(spec, "full"), "full")
        cells = []
        for learner in LEARNERS:
            mine = [run for run in runs if counted(spec, run, learner, seeds_ours)]
            missing = [r for r in mine if finished_result(root / name, r) is None]
            hours = sum(cost_hours(root / name, r, runs, costs, profiles, rates) for r in missing)
            total[learner] += hours
            cells += [f"{len(mine) - len(missing)} / {len(mine)}", f"{hours:.1f}"]
        spent, recorded = spent_hours(results, root / name)
        total["spent"] += spent
        lines.append(f"| {name} | {' | '.join(cells)} | {spent:.1f} ({recorded}) |")
    lines.append(
        f"| **total** | | **{total['thesis']:.1f}** | | **{total['ours']:.1f}** | | "
        f"**{total['other']:.1f}** | **{total['spent']:.1f}** |"
    )
    return lines


COUNTED_ON = re.compile(r"counted on \d{4}-\d\d-\d\d at \d\d:\d\d UTC")


def updated(text: str, tables: list[list[str]], now: datetime.datetime) -> str:
    """``text`` (results/README.md) with each of ``tables`` put in place of the Markdown table
    that starts with the same header line, and its one "counted on DATE at TIME UTC" set to
    ``now``; ``ValueError`` if a table or that phrase is not there exactly once."""
    lines = text.split("\n")
    for table in tables:
        starts = [k for k, line in enumerate(lines) if line == table[0]]
        if len(starts) != 1:
            raise ValueError(f"{len(starts)} tables start with {table[0][:40]!r}..., need 1")
        end = starts[0]
        while end < len(lines) and lines[end].startswith("|"):
            end += 1
        lines[starts[0] : end] = table
    text, n = COUNTED_ON.subn(f"counted on {now:%Y-%m-%d at %H:%M} UTC", "\n".join(lines))
    if n != 1:
        raise ValueError(f"'counted on DATE at TIME UTC' occurs {n} times, need 1")
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--root", type=Path, default=Path("results"))
    p.add_argument("--seeds-ours", type=int, default=3, help="seeds our rows need (default 3)")
    p.add_argument("--rows", action="store_true",
                   help="also list each thesis or our-agent row with runs still to do")  # fmt: skip
    p.add_argument("--update", type=Path, metavar="FILE",
                   help="rewrite both tables and their date in FILE")  # fmt: skip
    p.add_argument(
        "--validate",
        action="store_true",
        help="also score the estimates on the kinds that recorded their compute",
    )
    args = p.parse_args(argv)
    results = recorded_results(args.root)
    costs, profiles = recorded_costs(results), work_profiles(results)
    rates = recorded_rates(results)
    totals = totals_lines(args.root, args.seeds_ours, results, costs, profiles, rates)
    rows = (
        row_lines(args.root, args.seeds_ours, costs, profiles, rates)
        if args.rows or args.update
        else []
    )
    print("\n".join(totals))
    if rows:
        print("\n" + "\n".join(rows))
    if args.validate:
        print("\n" + "\n".join(validation_lines(costs, rates, profiles)))
    if args.update:
        now = datetime.datetime.now(datetime.UTC)
        try:
            text = updated(args.update.read_text(), [totals, rows], now)
        except (OSError, ValueError) as e:  # FILE left as it was
            print(f"error: cannot update {args.update}: {e}", file=sys.stderr)
            return 2
        write_text_atomic(args.update, text)
        print(f"\n{args.update}: both tables and their date rewritten")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
