"""Datasets of the flying ball: trajectories sampled at the control rate (thesis §6.5).

For every physical parameter of a named set, ``n_trajectories`` flights are simulated in the
real :class:`~tennis2d.physics.Physics` (not the closed-form predictor), each from a random
launch and up to the first contact or ``max_steps`` control steps. The launches mix the
tasks' own start distributions (the serves, lobs and returns the agents meet) with launches in
every direction, so the data covers the states the tasks produce.

A dataset is stored as one ``.npz`` (no pickled objects) holding ``states`` (parameters ×
trajectories × steps × 4: x, y, vx, vy), ``lengths``, ``params`` (every
:class:`~tennis2d.physics.PhysicalParams` field) and a JSON ``meta`` string (set, seed, version,
court). Trajectory ``j`` of parameter ``i`` is drawn from ``np.random.default_rng((seed, i, j))``,
so a dataset is the same for the same seed whatever the number of worker processes.
"""

from __future__ import annotations

import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.files import atomic
from tennis2d.params import param_set
from tennis2d.physics import CourtConfig, PhysicalParams, Physics
from tennis2d.tasks import Counter, RallyTask, Serve, Smash

__all__ = [
    "FORMAT_VERSION",
    "TrajectoryDataset",
    "generate",
    "load",
    "transition_flights",
    "transitions",
]

FORMAT_VERSION = 1
STATE_DIM = 4  # x, y, vx, vy
_PARAM_FIELDS = tuple(f.name for f in fields(PhysicalParams))


@dataclass
class TrajectoryDataset:
    """Ball flights for a list of physical parameters."""

    states: np.ndarray  # (P, T, S, 4) float64, zero-padded past each length
    lengths: np.ndarray  # (P, T) int32, states per trajectory
    params: list[PhysicalParams]
    meta: dict[str, Any]

    @property
    def n_params(self) -> int:
        return len(self.params)

    def param_array(self) -> np.ndarray:
        """(P, 2): ball mass and wind of each parameter (the thesis's physical parameter)."""
        return np.array([[p.ball_mass, p.wind] for p in self.params])

    def save(self, path: str | Path) -> Path:
        """Write the ``.npz`` atomically (a temporary file renamed into place)."""
        path = Path(path)
        with atomic(path, "wb") as fh:
            np.savez_compressed(
                fh,
                states=self.states,
                lengths=self.lengths,
                params=np.array([[getattr(p, f) for f in _PARAM_FIELDS] for p in self.params]),
                param_fields=np.array(_PARAM_FIELDS),
                meta=np.array(json.dumps(self.meta, sort_keys=True)),
            )
        return path


def load(path: str | Path) -> TrajectoryDataset:
    """Read a dataset written by :meth:`TrajectoryDataset.save`, checking it thoroughly.

    Raises ``ValueError`` for a file that is not such a dataset, is truncated or corrupt, or
    whose format version, fields or shapes do not match.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise
    except Exception as e:  # zipfile/zlib/format errors all mean the same to the caller
        raise ValueError(f"{path}: not a readable tennis2d dataset ({e})") from None
    need = {"states", "lengths", "params", "param_fields", "meta"}
    if set(arrays) != need:
        raise ValueError(f"{path}: dataset arrays {sorted(arrays)} do not match {sorted(need)}")
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError:
        raise ValueError(f"{path}: dataset metadata is not valid JSON") from None
    if meta.get("version") != FORMAT_VERSION:
        raise ValueError(f"{path}: dataset format {meta.get('version')}, expected {FORMAT_VERSION}")
    if tuple(arrays["param_fields"].tolist()) != _PARAM_FIELDS:
        raise ValueError(f"{path}: parameter fields {arrays['param_fields'].tolist()} differ")
    states, lengths, params = arrays["states"], arrays["lengths"], arrays["params"]
    p, t = lengths.shape if lengths.ndim == 2 else (-1, -1)
    if (
        states.ndim != 4
        or states.shape[:2] != (p, t)
        or states.shape[3] != STATE_DIM
        or params.shape != (p, len(_PARAM_FIELDS))
        or lengths.min(initial=0) < 0
        or lengths.max(initial=0) > states.shape[2]
        or not np.isfinite(states).all()
    ):
        raise ValueError(f"{path}: dataset arrays have inconsistent shapes or values")
    return TrajectoryDataset(
        states=states.astype(np.float64),
        lengths=lengths.astype(np.int32),
        params=[PhysicalParams(**dict(zip(_PARAM_FIELDS, row, strict=True))) for row in params],
        meta=meta,
    )


# -- generation ---------------------------------------------------------------------------


def _launch(court: CourtConfig, rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A random launch: a task's start, a return from the left, or any direction."""
    kind = int(rng.integers(6))
    if kind == 0:
        return Counter(court).launch(rng)
    if kind == 1:
        return Smash(court).launch(rng)
    if kind == 2:
        x, y, vx, vy = Serve(court).launch(rng)
        return x, y, vx + rng.uniform(-50.0, 50.0), vy
    if kind == 3:
        return RallyTask(court).launch(rng)[1]
    if kind == 4:  # a return hit from the left half towards the right
        speed, angle = rng.uniform(300.0, 900.0), math.radians(rng.uniform(0.0, 70.0))
        x, y = rng.uniform(100.0, 360.0), rng.uniform(60.0, 250.0)
        return x, y, speed * math.cos(angle), speed * math.sin(angle)
    speed, angle = rng.uniform(100.0, 900.0), rng.uniform(0.0, 2 * math.pi)
    x, y = rng.uniform(50.0, court.width - 50.0), rng.uniform(120.0, 450.0)
    return x, y, speed * math.cos(angle), speed * math.sin(angle)


def _flight(
    params: PhysicalParams,
    court: CourtConfig,
    rng: np.random.Generator,
    max_steps: int,
    min_steps: int,
) -> np.ndarray:
    """One free flight in the simulator, up to (not including) the first contact's step."""
    while True:
        world = Physics(court, params)
        world.place_racket(0, court.left_range[0], -court.angle_limit)  # out of the way
        world.place_ball(*_launch(court, rng))
        b = world.ball_state()
        out = [(b.x, b.y, b.vx, b.vy)]
        for _ in range(max_steps - 1):
            if world.step():
                break
            b = world.ball_state()
            if not (0.0 < b.x < court.width):
                break
            out.append((b.x, b.y, b.vx, b.vy))
        if len(out) >= min_steps:
            return np.array(out)


def _param_flights(
    job: tuple[int, PhysicalParams, CourtConfig, int, int, int, int],
) -> tuple[int, np.ndarray, np.ndarray]:
    index, params, court, n_traj, max_steps, min_steps, seed = job
    states = np.zeros((n_traj, max_steps, STATE_DIM))
    lengths = np.zeros(n_traj, np.int32)
    for j in range(n_traj):
        flight = _flight(
            params, court, np.random.default_rng((seed, index, j)), max_steps, min_steps
        )
        states[j, : len(flight)] = flight
        lengths[j] = len(flight)
    return index, states, lengths


def generate(
    set_name: str,
    n_trajectories: int = 100,
    seed: int = 0,
    max_steps: int = 45,
    min_steps: int = 6,
    workers: int = 1,
    court: CourtConfig | None = None,
    progress: bool = False,
) -> TrajectoryDataset:
    """Simulate ``n_trajectories`` flights for every parameter of the named set."""
    if n_trajectories < 1 or max_steps < min_steps or min_steps < 3:
        raise ValueError("need n_trajectories >= 1 and max_steps >= min_steps >= 3")
    court = court or CourtConfig()
    params = list(param_set(set_name))
    jobs = [(i, p, court, n_trajectories, max_steps, min_steps, seed) for i, p in enumerate(params)]
    states = np.zeros((len(params), n_trajectories, max_steps, STATE_DIM))
    lengths = np.zeros((len(params), n_trajectories), np.int32)
    from tqdm.auto import tqdm

    with tqdm(
        total=len(jobs), desc=f"dataset {set_name}", unit="param", disable=not progress
    ) as bar:
        if workers > 1:
            with ProcessPoolExecutor(workers) as pool:
                results = pool.map(_param_flights, jobs)
                for i, s, n in results:
                    states[i], lengths[i] = s, n
                    bar.update()
        else:
            for job in jobs:
                i, s, n = _param_flights(job)
                states[i], lengths[i] = s, n
                bar.update()
    meta = {
        "version": FORMAT_VERSION,
        "set": set_name,
        "seed": seed,
        "n_trajectories": n_trajectories,
        "max_steps": max_steps,
        "min_steps": min_steps,
        "court": asdict(court),
    }
    meta = json.loads(json.dumps(meta))  # as it will read back (tuples become lists)
    return TrajectoryDataset(states, lengths, params, meta)


def transitions(
    dataset: TrajectoryDataset, history: int = 2
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Model inputs and targets from every trajectory.

    Returns ``inputs`` (n, history·4: the current state first, then the previous ones),
    ``deltas`` (n, 4: s(t+1) − s(t)) and ``labels`` (n: the index of the parameter).
    """
    if history < 1:
        raise ValueError(f"history must be >= 1, got {history}")
    xs, ds, ls = [], [], []
    for i in range(dataset.n_params):
        for j in range(dataset.states.shape[1]):
            traj = dataset.states[i, j, : dataset.lengths[i, j]]
            if len(traj) <= history:
                continue
            t = np.arange(history - 1, len(traj) - 1)
            xs.append(np.concatenate([traj[t - k] for k in range(history)], axis=1))
            ds.append(traj[t + 1] - traj[t])
            ls.append(np.full(len(t), i))
    return np.concatenate(xs), np.concatenate(ds), np.concatenate(ls)


def transition_flights(dataset: TrajectoryDataset, history: int = 2) -> np.ndarray:
    """The flight (trajectory index within its parameter) of each of :func:`transitions`'
    transitions, in its order: what splits them by flight, so that no flight is on both
    sides of a held-out score."""
    if history < 1:
        raise ValueError(f"history must be >= 1, got {history}")
    counts = np.maximum(dataset.lengths.astype(np.int64) - history, 0)  # (P, T)
    flights = np.broadcast_to(np.arange(counts.shape[1]), counts.shape)
    return np.repeat(flights.ravel(), counts.ravel())
