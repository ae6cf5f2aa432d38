"""Table 6.1 and Figs. 6.5-6.6: running the dynamics-model grid and writing its report.

Data: ``data/train.npz`` (the training set, seed ``s``) and ``data/eval-{set}.npz`` for the
training, interpolation and extrapolation sets (seed ``s + 1``: the same parameters, other
flights — the thesis's "Training Dataset is only for evaluation"). Each run trains one
(variant, seed) model, evaluates it on the three sets and probes its z twice:

- *does z separate the parameters?* (the thesis's Figs. 6.5-6.6, read by a rule): in each set,
  a 5-nearest-neighbour classifier fitted on the z of the even flights names the parameter of
  each transition of the odd ones; its accuracy (chance: one over the set's parameters) is
  what a t-SNE picture shows by eye — whether z's neighbours share a parameter — as a number;
- *does z estimate them?* (beyond the thesis, §6.7.2): a linear regression from z to (mass,
  wind) fitted on the training set's z, scored by R² on every set — does z *measure* the
  parameters or only cluster them?
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.files import atomic_path, write_json_atomic, write_text_atomic
from tennis2d_lab.dynamics import datasets
from tennis2d_lab.experiments.claims import VERDICT_RULE, claims_table, read_claim
from tennis2d_lab.experiments.planning import plan_dynamics_runs
from tennis2d_lab.experiments.reports import STATISTICS_CACHE, compute_line, failures_section
from tennis2d_lab.experiments.runner import Run, run_all
from tennis2d_lab.experiments.specs import TABLE_6_1

__all__ = [
    "claim_records",
    "make_data",
    "reproduce_table_6_1",
    "result_is_current",
    "separation_score",
    "write_report",
]

SEPARATION_NEIGHBOURS = 5  # the k of the separation score's k-NN classifier


def make_data(
    data_dir: Path, trajectories: int, seed: int = 0, workers: int = 2, progress: bool = True
) -> None:
    """Generate the four dataset files that are missing (identical for the same seed)."""
    data_dir.mkdir(parents=True, exist_ok=True)
    jobs = [("train", "training", seed)] + [(f"eval-{s}", s, seed + 1) for s in TABLE_6_1.eval_sets]
    for name, set_name, s in jobs:
        path = data_dir / f"{name}.npz"
        if path.exists():
            ds = datasets.load(path)
            if ds.meta["seed"] == s and ds.meta["n_trajectories"] == trajectories:
                continue
        datasets.generate(set_name, trajectories, seed=s, workers=workers, progress=progress).save(
            path
        )


def _latents(model: Any, ds: datasets.TrajectoryDataset) -> tuple[np.ndarray, np.ndarray]:
    import torch

    x, _, labels = datasets.transitions(ds, model.config.history)
    with torch.no_grad():
        return model.latent(torch.from_numpy(x)).numpy(), labels


def _probe(
    sets: dict[str, datasets.TrajectoryDataset], latents: dict[str, tuple[np.ndarray, np.ndarray]]
) -> dict[str, dict[str, float]]:
    """How linearly z encodes (mass, wind): R² per set of a regression fitted on the training
    set's z."""
    from sklearn.linear_model import LinearRegression
    from sklearn.metrics import r2_score

    z, labels = latents["training"]
    reg = LinearRegression().fit(z, sets["training"].param_array()[labels])
    out = {}
    for name, ds in sets.items():
        z, labels = latents[name]
        truth, pred = ds.param_array()[labels], reg.predict(z)
        out[name] = {
            "mass_r2": float(r2_score(truth[:, 0], pred[:, 0])),
            "wind_r2": float(r2_score(truth[:, 1], pred[:, 1])),
        }
    return out


def separation_score(
    z: np.ndarray, labels: np.ndarray, flights: np.ndarray, k: int = SEPARATION_NEIGHBOURS
) -> float:
    """How well z separates the parameters: the accuracy of a k-NN classifier naming each
    transition's parameter (``labels``) from its z, fitted on the even ``flights`` and scored
    on the odd ones — whole flights held out, so a transition's own flight never votes."""
    from sklearn.neighbors import KNeighborsClassifier

    if not (len(z) == len(labels) == len(flights)):
        raise ValueError(f"z, labels and flights differ in length: {len(z)}, {len(labels)}, "
                         f"{len(flights)}")  # fmt: skip
    fit = flights % 2 == 0
    if fit.all() or not fit.any():
        raise ValueError("the separation score needs both even and odd flights")
    knn = KNeighborsClassifier(k).fit(z[fit], labels[fit])
    return float(knn.score(z[~fit], labels[~fit]))


def _separation(
    sets: dict[str, datasets.TrajectoryDataset],
    latents: dict[str, tuple[np.ndarray, np.ndarray]],
    history: int,
) -> dict[str, dict[str, float]]:
    """z's separation score per set; ``chance`` is one over the set's parameters."""
    out = {}
    for name, ds in sets.items():
        z, labels = latents[name]
        flights = datasets.transition_flights(ds, history)
        out[name] = {"accuracy": separation_score(z, labels, flights),
                     "chance": 1.0 / ds.n_params}  # fmt: skip
    return out


def execute(run: Run, run_dir: Path) -> dict[str, Any]:
    """Train, evaluate and probe one model (a runner's ``execute``)."""
    from tennis2d_lab.dynamics.model_training import (
        ModelTrainingConfig,
        evaluate_model,
        train_model,
    )

    data_dir = run_dir.parent.parent / "data"
    model, history = train_model(
        ModelTrainingConfig.from_dict(run.config), datasets.load(data_dir / "train.npz"), run_dir
    )
    # each evaluation set is loaded, and its z computed, once for every measure below
    sets = {s: datasets.load(data_dir / f"eval-{s}.npz") for s in TABLE_6_1.eval_sets}
    latents = {name: _latents(model, ds) for name, ds in sets.items()}
    return {
        "metrics": {name: evaluate_model(model, ds) for name, ds in sets.items()},
        "separation": _separation(sets, latents, model.config.history),
        "probe": _probe(sets, latents),
        "final_loss": history[-1],
    }


def result_is_current(result: dict) -> bool:
    """Whether a finished run has every measure :func:`execute` takes now: a run finished
    before z's separation score existed is run again by the next sweep to measure it."""
    return "separation" in result


def _fmt(values: list[float], digits: int = 2) -> str:
    """Mean (std, ddof 1) over seeds; the mean alone for one seed."""
    if len(values) == 1:
        return f"{float(values[0]):.{digits}f}"
    return f"{np.mean(values):.{digits}f} ({np.std(values, ddof=1):.{digits}f})"


def _tsne_figure(out_dir: Path, variant: str, seed: int, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sklearn.manifold import TSNE

    from tennis2d_lab.dynamics.model_training import load_model

    model = load_model(out_dir / "runs" / f"{variant}-seed{seed}" / "model.pt")
    # One embedding per set, shown twice: coloured by the wind and by the ball mass, the two
    # halves of a physical parameter (a single colour per parameter hides which one z keeps).
    fig, axes = plt.subplots(2, 2, figsize=(11, 9.5))
    rng = np.random.default_rng(0)
    for col, set_name in enumerate(("training", "extrapolation")):
        ds = datasets.load(out_dir / "data" / f"eval-{set_name}.npz")
        z, labels = _latents(model, ds)
        keep = np.concatenate(
            [rng.choice(np.flatnonzero(labels == i), 40, replace=False) for i in range(ds.n_params)]
        )
        emb = TSNE(2, perplexity=30, init="pca", random_state=0).fit_transform(z[keep])
        params = ds.param_array()[labels[keep]]
        for row, (what, values, cmap) in enumerate(
            (("wind", params[:, 1], "coolwarm"), ("ball mass", params[:, 0], "viridis"))
        ):
            ax = axes[row, col]
            points = ax.scatter(emb[:, 0], emb[:, 1], c=values, cmap=cmap, s=6)
            fig.colorbar(points, ax=ax, label=what)
            ax.set_title(f"{set_name} set ({ds.n_params} parameters), colour = {what}")
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(f"t-SNE of z: {TABLE_6_1.labels[variant]} (seed {seed})")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)


def _rmse_table(per_variant: dict[str, list[dict]], sets: list[str]) -> list[str]:
    """Table 6.1: one-step RMSE of each model, ours beside the thesis's."""
    spec = TABLE_6_1
    lines = [
        "| model | " + " | ".join(f"{s} pos | {s} vel" for s in sets) + " |",
        "|---|" + "---|---|" * len(sets),
    ]
    for v in spec.variants:
        rs = per_variant[v]
        if rs:
            cells = [
                f"{_fmt([r['metrics'][s]['position_rmse'] for r in rs], 3)} | "
                f"{_fmt([r['metrics'][s]['velocity_rmse'] for r in rs], 2)}"
                for s in sets
            ]
            lines.append(f"| {spec.labels[v]} (ours, n={len(rs)}) | " + " | ".join(cells) + " |")
        t = spec.thesis[v]
        lines.append(
            f"| {spec.labels[v]} (thesis) | "
            + " | ".join(
                f"{t[s][0]:.2f} ({t[s][1]:.2f}) | {t[s][2]:.2f} ({t[s][3]:.2f})" for s in sets
            )
            + " |"
        )
    return lines


def _rollout_table(per_variant: dict[str, list[dict]], sets: list[str]) -> list[str]:
    """Position RMSE of k-step rollouts, k = 1..4 (what DynARL feeds its agents)."""
    lines = [
        "| model | set | " + " | ".join(f"k={k}" for k in range(1, 5)) + " |",
        "|---|---|" + "---|" * 4,
    ]
    for v in TABLE_6_1.variants:
        for s in sets:
            rs = per_variant[v]
            if rs:
                ks = [
                    np.mean([r["metrics"][s]["rollout"][k]["position_rmse"] for r in rs])
                    for k in range(4)
                ]
                label = TABLE_6_1.labels[v]
                lines.append(f"| {label} | {s} | " + " | ".join(f"{x:.3f}" for x in ks) + " |")
    return lines


def _separation_table(per_variant: dict[str, list[dict]], sets: list[str]) -> list[str]:
    """z's separation score per set: held-out k-NN accuracy of the parameter from z."""
    lines = ["| model | " + " | ".join(sets) + " |", "|---|" + "---|" * len(sets)]
    chance = {}
    for v in TABLE_6_1.variants:
        rs = [r for r in per_variant[v] if "separation" in r]
        if rs:
            for s in sets:
                chance[s] = rs[0]["separation"][s]["chance"]
            cells = [_fmt([r["separation"][s]["accuracy"] for r in rs], 3) for s in sets]
            lines.append(f"| {TABLE_6_1.labels[v]} (n={len(rs)}) | " + " | ".join(cells) + " |")
    if not chance:
        return ["No finished run has a separation score yet (runs finished before it was "
                "added have none; the next sweep runs them again to measure it)."]  # fmt: skip
    lines.append("| chance | " + " | ".join(f"{chance[s]:.3f}" for s in sets) + " |")
    return lines


def _probe_table(per_variant: dict[str, list[dict]], sets: list[str]) -> list[str]:
    """R² of a linear regression from z to (mass, wind), per evaluation set."""
    lines = [
        "| model | " + " | ".join(f"{s} mass | {s} wind" for s in sets) + " |",
        "|---|" + "---|---|" * len(sets),
    ]
    for v in TABLE_6_1.variants:
        rs = per_variant[v]
        if rs:
            cells = [
                f"{_fmt([r['probe'][s]['mass_r2'] for r in rs])} | "
                f"{_fmt([r['probe'][s]['wind_r2'] for r in rs])}"
                for s in sets
            ]
            lines.append(f"| {TABLE_6_1.labels[v]} | " + " | ".join(cells) + " |")
    return lines


def _claim_value(result: dict, metric: str, set_name: str) -> float | None:
    """A run's value of a claim's metric on a set; None where the run predates the metric
    (a result without a separation score)."""
    if metric == "separation":
        score = result.get("separation", {}).get(set_name)
        return None if score is None else float(score["accuracy"])
    return float(result["metrics"][set_name][metric])


def claim_records(per_variant: dict[str, list[dict]], cache: Any = None) -> list[dict[str, Any]]:
    """The thesis's Table 6.1 claims read on the finished runs, per seed (claims.read_claim):
    one-step RMSE (lower is better) and z's separation score (the thesis has no figure for it:
    Figs. 6.5-6.6 are pictures)."""
    spec, records = TABLE_6_1, []
    column = {"position_rmse": 0, "velocity_rmse": 2}  # in the thesis's (pos, std, vel, std)
    for c in spec.claims:
        thesis = [
            float(spec.thesis[v][c.group][column[c.metric]]) if c.metric in column else None
            for v in (c.better, c.worse)
        ]
        x, y = (
            [value for r in sorted(per_variant[v], key=lambda r: r["config"]["seed"])
             if (value := _claim_value(r, c.metric, c.group)) is not None]
            for v in (c.better, c.worse)
        )  # fmt: skip
        record = read_claim(c, thesis, x, y, cache)
        records.append({"table": spec.name, **record, "evaluation": None})
    return records


def _tsne_figures(out_dir: Path, per_variant: dict[str, list[dict]]) -> list[str]:
    """Draw the t-SNE figure of each model's first seed (when its model file is here)."""
    figures = []
    for v in ("l2cdm", "dm", "bilinear-cdm"):
        if per_variant[v]:
            seed = min(r["config"]["seed"] for r in per_variant[v])
            name = f"tsne-{v}.png"
            # Models are not committed: a fresh clone keeps the committed figure as it is.
            if (out_dir / "runs" / f"{v}-seed{seed}" / "model.pt").exists():
                _tsne_figure(out_dir, v, seed, out_dir / name)
            if (out_dir / name).exists():
                figures.append(f"![t-SNE of z, {TABLE_6_1.labels[v]}]({name})")
    return figures


def _latent_sections(
    out_dir: Path, per_variant: dict[str, list[dict]], sets: list[str]
) -> list[str]:
    """The report's sections on z: its separation score, the linear probe, the t-SNE figures."""
    return [
        "## Does z separate the parameters? (thesis Figs. 6.5, 6.6, by rule)",
        "",
        f"In each set, a {SEPARATION_NEIGHBOURS}-nearest-neighbour classifier fitted on the z "
        "of the even flights names the parameter of each transition of the odd ones (whole "
        "flights held out); accuracy mean (std) over seeds, and chance (one over the set's "
        "parameters). It is what the t-SNE pictures below show by eye — do z's neighbours "
        "share a parameter? — as a number; the claims below read it.",
        "",
        *_separation_table(per_variant, sets),
        "",
        "## Does z estimate the parameters? (beyond the thesis, §6.7.2)",
        "",
        "A linear regression from z to (mass, wind) fitted on the training set's z; R² mean "
        "(std) over seeds. R² near 1 off the training grid means z *measures* the "
        "parameters; near 0 or negative, it only separates the ones it was trained on.",
        "",
        *_probe_table(per_variant, sets),
        "",
        "## t-SNE of z (thesis Figs. 6.5, 6.6)",
        "",
        *_tsne_figures(out_dir, per_variant),
        "",
    ]


def write_report(
    out_dir: Path,
    profile_name: str,
    profile: dict[str, Any],
    results: dict[str, dict],
    failures: dict[str, str],
    command: str,
) -> Path:
    """Markdown Table 6.1 (ours beside the thesis's), rollout errors, the probe, t-SNE figures."""
    from tennis2d_lab.experiments.statistics import StatisticsCache

    spec, sets = TABLE_6_1, TABLE_6_1.eval_sets
    per_variant: dict[str, list[dict]] = {
        v: [r for r in results.values() if r["config"]["variant"] == v] for v in spec.variants
    }
    cache = StatisticsCache.load(out_dir / STATISTICS_CACHE)
    claims = claim_records(per_variant, cache)
    lines = [
        f"# {spec.title}",
        "",
        f"Profile `{profile_name}`: {profile['seeds']} seeds × "
        f"{profile['epochs']} epochs, {profile['trajectories']} flights per parameter. "
        f"Command: `{command}`.",
        "",
        compute_line(results),
        "",
        "Mean (std) over seeds of the one-step RMSE, position in px and velocity in px/s; "
        "the thesis's Table 6.1 in the second row of each model.",
        "",
        *_rmse_table(per_variant, sets),
        "",
        "The true-dynamics predictor is the floor: 0 px and 0 px/s (it equals the "
        "simulator's free flight bit for bit; `lab/tests/test_dynamics.py`).",
        "",
        "## Rollouts (what DynARL feeds its agents)",
        "",
        "Position RMSE (px) of k-step autoregressive rollouts, mean over seeds.",
        "",
        *_rollout_table(per_variant, sets),
        "",
        *_latent_sections(out_dir, per_variant, sets),
        "## The thesis's claims",
        "",
        VERDICT_RULE + " Here the row with the lower one-step RMSE scores higher, and the "
        "one with the higher separation score.",
        "",
        *claims_table(claims, {spec.name: spec.labels}),
        *failures_section(failures),
    ]
    path = out_dir / "report.md"
    write_text_atomic(path, "\n".join(lines) + "\n")
    runs = sorted(results.values(), key=lambda r: r["id"])
    write_json_atomic(
        out_dir / "results.json",
        {"profile": profile_name, **profile, "runs": runs, "claims": claims},
    )
    cache.save()
    return path


def reproduce_table_6_1(
    out_dir: str | Path,
    profile_name: str = "quick",
    workers: int = 2,
    seed: int = 0,
    progress: bool = True,
    command: str = "",
    report_only: bool = False,
) -> Path:
    """Run what is missing of the table's grid, then write the report.

    With ``report_only``, run nothing: report on the runs finished so far (a partial report of
    a sweep still in progress, or stopped part-way).
    """
    spec = TABLE_6_1
    if profile_name not in spec.profiles:
        raise ValueError(f"unknown profile {profile_name!r}; known: {sorted(spec.profiles)}")
    profile = spec.profiles[profile_name]
    out_dir = Path(out_dir)
    if report_only:
        from tennis2d_lab.experiments.runner import load_result

        results, failures = {}, {}
        for run in plan_dynamics_runs(profile):
            done = load_result(out_dir, run)
            if done is not None and done.get("config") == run.config:
                results[run.id] = done
            else:
                failures[run.id] = "not finished yet"
        if not results:
            raise ValueError(f"no finished runs of profile {profile_name!r} in {out_dir}")
        return write_report(out_dir, profile_name, profile, results, failures, command)
    make_data(out_dir / "data", profile["trajectories"], seed, workers, progress)
    results, failures = run_all(
        plan_dynamics_runs(profile), execute, out_dir, workers, progress, current=result_is_current
    )
    return write_report(out_dir, profile_name, profile, results, failures, command)
