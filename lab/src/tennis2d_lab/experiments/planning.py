"""A table spec and a profile turned into its runs: the RL tables' grid (:func:`plan_runs`) and
Table 6.1's models (:func:`plan_dynamics_runs`). Each run is a :class:`Run`, its id and its
config; nothing here runs anything."""

from __future__ import annotations

from typing import Any

from tennis2d_lab.experiments import rl
from tennis2d_lab.experiments.runner import Run
from tennis2d_lab.experiments.specs import TABLE_6_1
from tennis2d_lab.experiments.table_spec import RLTable, merge_settings

__all__ = ["plan_dynamics_runs", "plan_runs"]


def plan_runs(spec: RLTable, profile: dict[str, Any], profile_name: str | None = None) -> list[Run]:
    """Seed-major, so a sweep stopped part-way has every cell at the same seeds. A row with
    ``profiles`` (a list of profile names) is planned under those profiles only (a row that
    studies a longer budget or a larger memory says nothing at the quick profile's size)."""
    runs = []
    if any("-" in g for g in spec.groups):
        raise ValueError(f"{spec.name}: group names may not contain '-' (they start run ids)")
    # A profile's seeds are ``first_seed`` (default 0) and the next ``seeds - 1``: a study
    # that chooses settings trains on tuning seeds (100 and up) that no report shows.
    settings = {k: v for k, v in profile.items() if k not in ("seeds", "first_seed")}
    first = int(profile.get("first_seed", 0))
    for seed in range(first, first + profile["seeds"]):
        for group, g in spec.groups.items():
            for row, r in spec.rows.items():
                # A row may set a profile key (e.g. a larger evaluation): the row wins. It may
                # also train ``episodes_factor`` times the profile's episodes (a rally played
                # one swing per return makes an episode many times cheaper, an expert's
                # labels many times dearer).
                r = dict(r)
                if "top_of" in r:
                    continue  # a selection of another row's runs: nothing of its own to train
                only = r.pop("profiles", None)
                if only is not None and profile_name is not None and profile_name not in only:
                    continue  # (no profile_name: every row, e.g. to check the spec)
                factor = r.pop("episodes_factor", 1)
                # A row may train fewer seeds than the profile (the first ``max_seeds``).
                limit = r.pop("max_seeds", None)
                if limit is not None and seed >= first + int(limit):
                    continue
                config = merge_settings(
                    {"env_version": rl.ENV_VERSION}, spec.fixed, g, settings, r, {"seed": seed}
                )
                if factor != 1:
                    if not isinstance(factor, int | float) or not factor > 0:
                        raise ValueError(f"{spec.name} row {row}: episodes_factor {factor!r}")
                    config["episodes"] = max(1, round(config["episodes"] * factor))
                if spec.evaluation_dynamics is not None:
                    config["evaluations"] = dict(spec.evaluation_dynamics)
                rl.resolve(config)  # a bad spec fails here, before anything runs
                runs.append(Run(f"{group}-{row}-seed{seed}", config))
    return runs


def plan_dynamics_runs(profile: dict[str, Any]) -> list[Run]:
    """Table 6.1's runs: every model variant × the profile's seeds, seed by seed (a sweep
    stopped part-way has every variant at the same seeds)."""
    return [
        Run(
            f"{variant}-seed{seed}", {"variant": variant, "seed": seed, "epochs": profile["epochs"]}
        )
        for seed in range(profile["seeds"])
        for variant in TABLE_6_1.variants
    ]
