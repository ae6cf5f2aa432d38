"""What a table spec is: a small frozen dataclass, checked when it is built.

An RL table (:class:`RLTable`) is a grid of runs — groups (tasks) × rows (the thesis's variants,
and ours) × seeds — whose run configs are ``fixed`` updated by the group's, the profile's and
the row's settings (:func:`merge_settings`: a nested dict such as ``agent`` merges key by key);
its report shows ``metrics`` of each final evaluation named in ``evaluations`` beside the
thesis's numbers. Table 6.1 trains dynamics models, not agents:
:class:`DynamicsTable`. The thesis's tables as data are in :mod:`tennis2d_lab.experiments.specs`;
nothing here runs anything.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "LOWER_IS_BETTER", "METRICS", "Claim", "DynamicsTable", "Goal", "RLTable", "merge_settings",
]  # fmt: skip

# What an RL report can show in a column (run_values.METRIC_NAMES names each).
METRICS = (
    "HR", "NPR", "SR", "AR", "average_hits", "max_hits", "min_hits", "median_error",
    "SR_10", "SR_20", "SR_40", "SR_80", "stability", "q_overestimate_late", "saturated_late",
    "preact_abs_late", "target_slope", "episodes_to_plateau",
)  # fmt: skip
# Metrics where less is better (a claim "X beats Y" on them means X's is the lower).
LOWER_IS_BETTER = frozenset({"median_error", "episodes_to_plateau", "position_rmse",
                             "velocity_rmse"})  # fmt: skip
# What a Table 6.1 claim can compare: the one-step errors, and z's separation score (the
# held-out k-NN accuracy of the parameter from z; experiments.dynamics).
DYNAMICS_METRICS = ("position_rmse", "velocity_rmse", "separation")
PROTOCOLS = ("single", "rally")


def merge_settings(*layers: dict[str, Any]) -> dict[str, Any]:
    """The layers of a run's settings (fixed, group, profile, row), later ones winning; a key
    whose value is a dict in two layers (``agent``, ``augment``) merges key by key, so a row
    that sets ``agent.batch_size`` keeps its group's ``agent.hidden``."""
    out: dict[str, Any] = {}
    for layer in layers:
        for key, value in layer.items():
            if isinstance(value, dict) and isinstance(out.get(key), dict):
                out[key] = merge_settings(out[key], value)
            else:
                out[key] = value
    return out


CURVES = ("score", "SR")


@dataclass(frozen=True)
class Claim:
    """A claim of the thesis a table tests: row ``better`` beats row ``worse`` (``no_worse``:
    is at least as good) on ``metric`` of ``evaluation``, in ``group`` (``worse_group``: the
    worse row's group, where the claim compares two tasks). ``learner`` says whose rows they
    are: ``thesis`` (the thesis's DDPG) or ``ours`` (our agent on the same question). The report
    reads it by the exact rank test (rule.rank_test); on a metric of
    ``LOWER_IS_BETTER``, "beats" means "is lower". Table 6.1's claims use the same record: its
    group is an evaluation set, its rows are model variants, ``evaluation`` is unused."""

    text: str
    group: str
    better: str
    worse: str
    metric: str = "SR"
    evaluation: str = "in"
    no_worse: bool = False
    learner: str = "thesis"
    worse_group: str | None = None

    @property
    def against(self) -> str:
        """The worse row's group."""
        return self.worse_group or self.group


@dataclass(frozen=True)
class Goal:
    """A figure our agent is to beat: row ``row`` of ``group`` above ``threshold`` on
    ``metric`` of ``evaluation``; ``source`` says where the threshold comes from (the thesis's
    best row there). The row is fixed in the spec, before any of its runs: the row we ship,
    never the best of several on the same held-out episodes."""

    text: str
    group: str
    row: str
    metric: str
    evaluation: str
    threshold: float
    source: str
    threshold_std: float | None = None  # the thesis's spread over its 5 seeds, where it gives one
    note: str | None = None  # how our row differs from the thesis's beyond the learner (a footnote)


@dataclass(frozen=True)
class RLTable:
    """One RL table (see the module docstring). The optional parts:

    ``thesis``: ``{group: {row: {metric: (mean, std)}}}``, per evaluation where the thesis has
    several (``{row: {"in": ..., "out": ...}}``); ``profiles``: the table's own profiles (else
    ``specs.RL_PROFILES``); ``evaluation_dynamics``: the dynamics of each final evaluation;
    ``figures``: ``learning_curves`` (bool), ``flights`` (groups), ``hits`` (group → row);
    ``curve``: what the learning curves show (``score``,
    the best-model rule's, or ``SR``); ``sample_efficiency``: row → the row it is timed
    against; ``collapse_check``: the random policy's AR to beat; ``notes``: a file in the
    output directory shown above the tables; ``in_all``: part of ``reproduce all``;
    ``held_out``: its seeds and evaluation episodes are ones no other spec trains or plays
    (our agents' headline figures); ``claims``: the thesis's claims the table tests
    (:class:`Claim`); ``goals``: figures its rows are to beat (:class:`Goal`).
    A row may carry ``episodes_factor`` (its own training budget) and ``profiles`` (the
    profiles it is planned under)."""

    name: str
    title: str
    protocol: str
    fixed: dict[str, Any]
    groups: dict[str, dict[str, Any]]
    rows: dict[str, dict[str, Any]]
    labels: dict[str, str]
    evaluations: tuple[str, ...]
    metrics: tuple[str, ...]
    thesis: dict[str, Any] = field(default_factory=dict)
    profiles: dict[str, Any] | None = None
    evaluation_dynamics: dict[str, Any] | None = None
    figures: dict[str, Any] = field(default_factory=dict)
    curve: str = "score"
    sample_efficiency: dict[str, str] = field(default_factory=dict)
    collapse_check: dict[str, Any] | None = None
    notes: str | None = None
    in_all: bool = True
    held_out: bool = False
    claims: tuple[Claim, ...] = ()
    goals: tuple[Goal, ...] = ()

    kind = "rl"

    @property
    def headline(self) -> str:
        """The metric the over-seeds statistics are given for: SR, or the rally's hits."""
        return "SR" if self.protocol == "single" else "average_hits"

    def __post_init__(self) -> None:
        object.__setattr__(self, "evaluations", tuple(self.evaluations))
        object.__setattr__(self, "metrics", tuple(self.metrics))

        def bad(what: str) -> ValueError:
            return ValueError(f"table spec {self.name!r}: {what}")

        if self.protocol not in PROTOCOLS:
            raise bad(f"protocol {self.protocol!r} is not one of {PROTOCOLS}")
        if any("-" in g for g in self.groups):
            raise bad("group names may not contain '-' (they start run ids)")
        for row, base in self.derived_rows.items():
            if base[0] not in self.rows or base[0] in self.derived_rows or int(base[1]) < 1:
                raise bad(f"row {row!r}: top_of must name a trained row, top a count >= 1")
        unlabelled = [r for r in self.rows if r not in self.labels]
        if unlabelled:
            raise bad(f"rows without a label: {unlabelled}")
        unknown = [m for m in self.metrics if m not in METRICS]
        if unknown:
            raise bad(f"unknown metric(s) {unknown}; known: {list(METRICS)}")
        named = set(self.evaluation_dynamics or {"in": None})
        if not set(self.evaluations) <= named:
            raise bad(f"evaluations {list(self.evaluations)} not all in {sorted(named)}")
        if self.curve not in CURVES:
            raise bad(f"curve {self.curve!r} is not one of {CURVES}")
        # The score is each run's best-model rule's (AR is in [0, 1], SR in %): single-task rows
        # that pick by different rules cannot share one axis. (Unset is the task's default,
        # AR; a rally's rule is always its average hits.)
        if self.protocol == "single" and self.curve == "score":
            rules = {
                merge_settings(self.fixed, group, row).get("select_by")
                for group in self.groups.values()
                for row in self.rows.values()
            }
            if len(rules) > 1:
                raise bad(
                    f"its rows pick their best model by {sorted(map(str, rules))}: curve "
                    "'score' would draw different metrics on one axis; use curve 'SR'"
                )
        for row, base in self.sample_efficiency.items():
            if row not in self.rows or base not in self.rows:
                raise bad(f"sample_efficiency {row!r} -> {base!r} names a row it does not have")
        object.__setattr__(self, "claims", tuple(self.claims))
        object.__setattr__(self, "goals", tuple(self.goals))
        self._check_claims_goals_and_numbers(bad)

    def goal(self, text: str) -> Goal | None:
        """The goal of this table named ``text``."""
        return next((g for g in self.goals if g.text == text), None)

    @property
    def derived_rows(self) -> dict[str, tuple[str, int]]:
        """Rows that train nothing: ``{"top_of": ROW, "top": k}`` is ROW's k seeds with the
        highest best validation return (the thesis author's protocol, utils.py l. 120-133)."""
        return {name: (r["top_of"], int(r["top"])) for name, r in self.rows.items()
                if "top_of" in r}  # fmt: skip

    def _check_claims_goals_and_numbers(self, bad: Callable[[str], ValueError]) -> None:
        """Each claim, goal and thesis number names groups, rows and metrics the table has."""
        for c in self.claims:
            if (
                c.group not in self.groups
                or c.against not in self.groups
                or c.better not in self.rows
                or c.worse not in self.rows
            ):
                raise bad(f"claim {c.text!r} names a group or row it does not have")
            if c.metric not in METRICS or c.evaluation not in self.evaluations:
                raise bad(f"claim {c.text!r}: metric {c.metric!r} / {c.evaluation!r} not shown")
            if c.learner not in ("thesis", "ours"):
                raise bad(f"claim {c.text!r}: learner must be 'thesis' or 'ours'")
        for g in self.goals:
            if g.group not in self.groups or g.row not in self.rows:
                raise bad(f"goal {g.text!r} names a group or row it does not have")
            if g.metric not in METRICS or g.evaluation not in self.evaluations:
                raise bad(f"goal {g.text!r}: metric {g.metric!r} / {g.evaluation!r} not shown")
        for group, by_row in self.thesis.items():
            if group not in self.groups:
                raise bad(f"thesis numbers for a group it does not have: {group!r}")
            extra = [r for r in by_row if r not in self.rows]
            if extra:
                raise bad(f"thesis numbers for rows it does not have: {extra}")


@dataclass(frozen=True)
class DynamicsTable:
    """Table 6.1: dynamics-model variants × evaluation sets, per profile's seeds and epochs;
    ``thesis``: ``{variant: {set: (position RMSE, std, velocity RMSE, std)}}``."""

    name: str
    title: str
    variants: tuple[str, ...]
    labels: dict[str, str]
    eval_sets: tuple[str, ...]
    profiles: dict[str, dict[str, int]]
    thesis: dict[str, dict[str, tuple[float, ...]]]
    in_all: bool = True
    claims: tuple[Claim, ...] = ()  # metric one of DYNAMICS_METRICS, group a set

    kind = "dynamics"

    def __post_init__(self) -> None:
        object.__setattr__(self, "variants", tuple(self.variants))
        object.__setattr__(self, "eval_sets", tuple(self.eval_sets))
        missing = [v for v in self.variants if v not in self.labels or v not in self.thesis]
        if missing:
            raise ValueError(
                f"table spec {self.name!r}: variants without label or thesis: {missing}"
            )
        object.__setattr__(self, "claims", tuple(self.claims))
        for c in self.claims:
            if (
                c.group not in self.eval_sets
                or c.better not in self.variants
                or c.worse not in self.variants
                or c.metric not in DYNAMICS_METRICS
            ):
                raise ValueError(
                    f"table spec {self.name!r}: claim {c.text!r} names a set, "
                    "variant or metric it does not have"
                )
