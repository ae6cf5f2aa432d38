"""A resumable runner of independent runs, in local worker processes or on a Ray cluster.

A run is ``Run(id, config)``; ``execute(run, run_dir) -> dict`` does it and returns its result.
Each finished run leaves ``run_dir/result.json`` (written atomically), so a runner started again
— after a crash, a kill or on another day — skips what is done. A failed run is retried once,
then reported in the returned failures. Workers are separate processes (one torch thread each)
that die with the runner, and a run holds a lock on its directory while it runs, so two runners
started on the same output never train the same run twice: one finds the run held (a failure,
which the local backend does not retry; if the other runner has finished it by the end of the
sweep, its result is read back) or finished since it planned (its result read back).
Given ``work``, the bar of runs also counts the work done inside them (for an RL table, each
run's checkpointed training episodes) with the sweep's rate and an ETA, so an hours-long run
shows it is moving.

``backend="ray"`` sends each run to a Ray cluster (:mod:`tennis2d_lab.experiments.ray_backend`).
The bar's work count and ETA are :mod:`tennis2d_lab.experiments.work_watch`'s.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import json
import os
import platform
import signal
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from tennis2d.files import write_json_atomic
from tennis2d.machine import cpu_model
from tennis2d_lab.experiments.work_watch import WorkWatch

__all__ = [
    "Run", "RunHeldError", "cpu_model", "finished_result", "load_result", "result_path", "run_all",
    "run_dir", "run_one", "worker_init",
]  # fmt: skip


@dataclass(frozen=True)
class Run:
    id: str
    config: dict[str, Any] = field(default_factory=dict)


def run_dir(out_dir: str | Path, run: Run) -> Path:
    """The directory ``run`` trains in (checkpoints, logs) and leaves its ``result.json`` in."""
    return Path(out_dir) / "runs" / run.id


def result_path(out_dir: Path, run: Run) -> Path:
    return run_dir(out_dir, run) / "result.json"


def _one_thread() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover
        pass


def worker_init() -> None:
    # Die with the runner (Linux): a killed runner must not leave workers training on.
    with contextlib.suppress(OSError, AttributeError):  # not Linux: no such safeguard
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    _one_thread()


class RunHeldError(RuntimeError):
    """Another runner holds this run's lock: it is training it now (the local backend does not
    retry; Ray retries any exception)."""


def run_one(
    execute: Callable[[Run, Path], dict], run: Run, out_dir: Path, replace: bool = False
) -> dict:
    """Run ``run`` under its directory's lock. ``replace``: its finished result was rejected
    when the sweep was planned; otherwise a result that has appeared since (another runner on
    the same output finished the run first) is read back, not trained a second time."""
    directory = run_dir(out_dir, run)
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / ".lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunHeldError(f"run {run.id} is being run by another process") from None
        _set_aside_if_stale(directory, run)
        done = None if replace else finished_result(out_dir, run)
        if done is not None:
            return done
        wall, cpu = time.perf_counter(), time.process_time()
        result = execute(run, directory)
        earlier = result.pop("earlier_compute", None)
        compute = _compute_record(time.perf_counter() - wall, time.process_time() - cpu, earlier)
        result = {"id": run.id, "config": run.config, **result, "compute": compute}
        write_json_atomic(result_path(out_dir, run), result)
    return result


def _compute_record(wall: float, cpu: float, earlier: dict | None) -> dict[str, Any]:
    """A run's compute: this process's seconds plus ``earlier`` — what the processes before it
    spent, when ``execute`` resumed the run from a checkpoint and says so (its training seconds
    up to that checkpoint; work done after it and lost is not counted)."""
    before = {k: float((earlier or {}).get(k, 0.0)) for k in ("wall_seconds", "cpu_seconds")}
    # to the millisecond: a process that only evaluates a small run can take under 50 ms
    record: dict[str, Any] = {
        "wall_seconds": round(wall + before["wall_seconds"], 3),
        "cpu_seconds": round(cpu + before["cpu_seconds"], 3),
        # the same seed trains another agent on another CPU: keep which one it was
        "cpu_model": cpu_model(),
        "machine": platform.machine(),
    }
    if before["wall_seconds"] or before["cpu_seconds"]:
        record["this_process"] = {"wall_seconds": round(wall, 3), "cpu_seconds": round(cpu, 3)}
    return record


def _set_aside_if_stale(run_dir: Path, run: Run) -> None:
    """A run directory left by another config of the same run id (the spec changed) is moved
    to ``<id>.stale-N`` — kept, not deleted — so the run starts afresh instead of meeting a
    checkpoint of other settings."""
    marker = run_dir / "runner-config.json"
    previous = None
    if marker.exists():
        previous = json.loads(marker.read_text())
    elif (run_dir / "result.json").exists():
        with contextlib.suppress(json.JSONDecodeError):
            previous = json.loads((run_dir / "result.json").read_text()).get("config")
    if previous is not None and previous != run.config:
        n = 1
        while (stale := run_dir.with_name(f"{run.id}.stale-{n}")).exists():
            n += 1
        stale.mkdir()
        for entry in list(run_dir.iterdir()):
            if entry.name != ".lock":
                entry.rename(stale / entry.name)
    write_json_atomic(marker, run.config)


def load_result(out_dir: str | Path, run: Run) -> dict | None:
    path = result_path(Path(out_dir), run)
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:
        return None  # a torn file from an old crash: run it again


def finished_result(out_dir: str | Path, run: Run) -> dict | None:
    """``run``'s result, if it finished with this config (another config's result is stale)."""
    done = load_result(out_dir, run)
    return done if done is not None and done.get("config") == run.config else None


def _run_serial(todo: list[Run], replacing: set[str], execute: Callable, out_dir: Path,
                retries: int, results: dict[str, dict], failures: dict[str, str],
                bar: Any) -> None:  # fmt: skip
    _one_thread()  # as in a worker: a second BLAS thread only fights other runs for cores
    for run in todo:
        for attempt in range(1 + retries):
            try:
                results[run.id] = run_one(execute, run, out_dir, run.id in replacing)
                break
            except Exception as e:
                if attempt == retries or isinstance(e, RunHeldError):
                    failures[run.id] = traceback.format_exc()
                    break
        bar.update()


def _run_pool(todo: list[Run], replacing: set[str], execute: Callable, out_dir: Path,
              workers: int, retries: int, results: dict[str, dict], failures: dict[str, str],
              bar: Any) -> None:  # fmt: skip
    attempts = dict.fromkeys((r.id for r in todo), 0)
    context = get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context, initializer=worker_init) as pool:

        def submit(run: Run) -> Future:
            return pool.submit(run_one, execute, run, out_dir, run.id in replacing)

        pending = {submit(run): run for run in todo}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                run = pending.pop(fut)
                try:
                    results[run.id] = fut.result()
                    bar.update()
                except Exception as e:
                    attempts[run.id] += 1
                    if attempts[run.id] > retries or isinstance(e, RunHeldError):
                        failures[run.id] = "".join(traceback.format_exception(e))
                        bar.update()
                    else:
                        pending[submit(run)] = run


def _plan(
    runs: Sequence[Run], out_dir: Path, current: Callable[[dict], bool] | None
) -> tuple[dict[str, dict], list[Run], set[str]]:
    """``(finished results by id, runs to run, ids whose finished result is replaced)``."""
    ids = [r.id for r in runs]
    if len(set(ids)) != len(ids):
        raise ValueError("run ids must be unique")
    results: dict[str, dict] = {}
    todo, replacing = [], set()
    for run in runs:
        done = finished_result(out_dir, run)
        if done is not None:
            if current is None or current(done):
                results[run.id] = done
                continue
            replacing.add(run.id)
        todo.append(run)
    return results, todo, replacing


def run_all(
    runs: Sequence[Run],
    execute: Callable[[Run, Path], dict],
    out_dir: str | Path,
    workers: int = 2,
    progress: bool = True,
    retries: int = 1,
    backend: str = "local",
    address: str | None = None,
    current: Callable[[dict], bool] | None = None,
    work: Callable[[Run, Path], tuple[int, int | None]] | None = None,
    work_unit: str = "steps",
) -> tuple[dict[str, dict], dict[str, str]]:
    """Run what is not finished yet; return ``(results by id, failures by id)``.

    ``backend``: ``local`` (``workers`` processes on this machine) or ``ray`` (see the module
    docstring; ``workers`` is the CPU count of a local Ray instance). ``current``: a finished
    run whose result it rejects (measured before the result had what the caller reads) is
    run again, its result replaced. ``work(run, directory) -> (done, total)``: how far a run
    is, in ``work_unit`` (e.g. its checkpointed agent steps, and those projected to its end;
    total None: nothing to project from yet); with ``progress``, the bar shows it over all
    runs, with a rate and an ETA.
    """
    from tqdm.auto import tqdm

    if backend not in ("local", "ray"):
        raise ValueError(f"unknown backend {backend!r}; known: local, ray")
    out_dir = Path(out_dir)
    results, todo, replacing = _plan(runs, out_dir, current)
    failures: dict[str, str] = {}
    if progress:  # what a resumed sweep skips and what it still trains, before the bar
        print(f"{out_dir}: {len(runs)} runs planned, {len(results)} finished (skipped), "
              f"{len(todo)} to run", flush=True)  # fmt: skip
    watched = progress and work is not None and bool(todo)
    # Watched, the work's own rate and ETA stand in for tqdm's per run: a run of hours, or a
    # run another runner holds (counted at once), would make those mean nothing.
    layout = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]" if watched else None
    bar = tqdm(total=len(runs), initial=len(results), desc="runs", unit="run", disable=not progress,
               bar_format=layout)  # fmt: skip
    watch = (WorkWatch(runs, out_dir, work, results, bar, work_unit) if watched
             else contextlib.nullcontext())  # fmt: skip
    with watch:
        if backend == "ray":
            from tennis2d_lab.experiments.ray_backend import run_on_ray

            run_on_ray(sys.modules[__name__], todo, replacing, execute, out_dir, workers,
                       address, retries, results, failures, bar)  # fmt: skip
        elif workers <= 1:
            _run_serial(todo, replacing, execute, out_dir, retries, results, failures, bar)
        else:
            _run_pool(todo, replacing, execute, out_dir, workers, retries, results, failures,
                      bar)  # fmt: skip
    for run in todo:  # held by another runner when reached, and finished by it since
        if run.id in failures and (done := finished_result(out_dir, run)) is not None:
            results[run.id] = done
            del failures[run.id]
    bar.close()
    return results, failures
