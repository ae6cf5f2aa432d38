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

``backend="ray"`` sends each run to a Ray cluster as a one-CPU task (``address`` of the cluster;
``None`` starts a local Ray instance). The driver writes each ``result.json`` it gets back, so
finished runs land in the driver's ``out_dir`` even without a shared file system; the workers'
checkpoints and logs go to the same path on their own machines (use a shared directory, or
``rsync`` them back, to keep those too).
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
import threading
import time
import traceback
import warnings
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from tennis2d.files import write_json_atomic

__all__ = ["Run", "cpu_model", "finished_result", "run_all", "run_dir", "start_local_ray"]


@dataclass(frozen=True)
class Run:
    id: str
    config: dict[str, Any] = field(default_factory=dict)


def run_dir(out_dir: str | Path, run: Run) -> Path:
    """The directory ``run`` trains in (checkpoints, logs) and leaves its ``result.json`` in."""
    return Path(out_dir) / "runs" / run.id


def _result_path(out_dir: Path, run: Run) -> Path:
    return run_dir(out_dir, run) / "result.json"


def _one_thread() -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover
        pass


def _worker_init() -> None:
    # Die with the runner (Linux): a killed runner must not leave workers training on.
    with contextlib.suppress(OSError, AttributeError):  # not Linux: no such safeguard
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    _one_thread()


class RunHeldError(RuntimeError):
    """Another runner holds this run's lock: it is training it now (the local backend does not
    retry; Ray retries any exception)."""


def _do(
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
        write_json_atomic(_result_path(out_dir, run), result)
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


def cpu_model() -> str:
    """This machine's CPU model, as the kernel names it (``platform.processor()`` elsewhere)."""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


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
    path = _result_path(Path(out_dir), run)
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


# Ray binds a local instance to the loopback address only where it does not support clusters
# (macOS, Windows); this switch, Ray's own, asks for that here too. It is read when ray is
# first imported.
RAY_LOOPBACK_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
# Ray starts its workers at niceness 15, so on a busy machine a run gets a sliver of a core: a
# 2-CPU-second run took 51 s of wall time beside two busy processes. The local backend's workers
# are not niced; a local Ray instance's now run at the caller's priority too. Read when a raylet
# starts.
RAY_NICENESS_ENV = "RAY_worker_niceness"


def start_local_ray(workers: int) -> None:
    """Start a Ray instance for this machine alone: its servers listen on 127.0.0.1, not on the
    machine's network interface, and its workers run at the caller's priority, as the local
    backend's do. (Once this process has imported Ray without the switch, Ray keeps its own
    choice, and a warning says so.)"""
    os.environ.setdefault(RAY_NICENESS_ENV, "0")
    if "ray" not in sys.modules:
        os.environ.setdefault(RAY_LOOPBACK_ENV, "0")
    elif os.environ.get(RAY_LOOPBACK_ENV) != "0":
        warnings.warn(
            "ray was imported before tennis2d started it: the local Ray instance may listen on "
            f"the network interface (set {RAY_LOOPBACK_ENV}=0 before importing ray)",
            stacklevel=2,
        )
    import ray

    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)


def _ray_do(execute: Callable[[Run, Path], dict], run: Run, out_dir: str, replace: bool) -> dict:
    _worker_init()
    return _do(execute, run, Path(out_dir), replace)


def _run_ray(
    todo: list[Run],
    replacing: set[str],
    execute: Callable[[Run, Path], dict],
    out_dir: Path,
    workers: int,
    address: str | None,
    retries: int,
    results: dict[str, dict],
    failures: dict[str, str],
    bar: Any,
) -> None:
    import importlib.util

    if "ray" not in sys.modules and importlib.util.find_spec("ray") is None:
        raise RuntimeError("the ray backend needs Ray: pip install 'tennis2d[ray]' (or ray>=2.9)")
    started = "ray" not in sys.modules or not sys.modules["ray"].is_initialized()
    if started:
        if address:
            import ray

            ray.init(address=address, log_to_driver=False)
        else:
            start_local_ray(workers)
    import ray

    try:
        # max_retries covers a worker that died (killed, lost node); retry_exceptions a run
        # that raised. Either way a run is tried 1 + retries times.
        remote = ray.remote(num_cpus=1, max_retries=retries, retry_exceptions=True)(_ray_do)
        out = str(out_dir.resolve())
        refs = {remote.remote(execute, run, out, run.id in replacing): run for run in todo}
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1)
            run = refs.pop(ready[0])
            try:
                result = ray.get(ready[0])
                write_json_atomic(_result_path(out_dir, run), result)
                results[run.id] = result
            except Exception as e:
                failures[run.id] = "".join(traceback.format_exception(e))
            bar.update()
    finally:
        if started:
            ray.shutdown()


def _run_serial(todo: list[Run], replacing: set[str], execute: Callable, out_dir: Path,
                retries: int, results: dict[str, dict], failures: dict[str, str],
                bar: Any) -> None:  # fmt: skip
    _one_thread()  # as in a worker: a second BLAS thread only fights other runs for cores
    for run in todo:
        for attempt in range(1 + retries):
            try:
                results[run.id] = _do(execute, run, out_dir, run.id in replacing)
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
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_worker_init) as pool:

        def submit(run: Run) -> Future:
            return pool.submit(_do, execute, run, out_dir, run.id in replacing)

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


class _WorkWatch:
    """The work done over a sweep's runs (e.g. agent steps), in its bar's postfix with the
    recent rate and an ETA at that rate: the bar of runs moves only when a run ends, and a
    rally run takes hours. ``work(run, directory) -> (done, total)`` is read for each unfinished
    run every ``every`` seconds, in a thread, and once more when it has finished (its final
    count). ``total`` may be a projection, or None where a run has nothing to project from
    yet (not started): such a run takes the mean total of the runs of its kind (its config
    but the seed) that have one, and is left out of the ETA, said so, where none has.

    The rate is the work of the last ``window`` seconds (since the start before then): a
    sweep paused for a benchmark would otherwise read slow for the rest of its hours."""

    def __init__(self, runs: Sequence[Run], out_dir: Path, work: Callable[[Run, Path], tuple],
                 results: dict[str, dict], bar: Any, unit: str, every: float = 30.0,
                 window: float = 1800.0) -> None:  # fmt: skip
        self.runs, self.out_dir, self.work, self.results = runs, out_dir, work, results
        self.bar, self.unit, self.every, self.window = bar, unit, every, window
        self.readings: dict[str, tuple[int, int | None]] = {}
        self.final: set[str] = set()  # finished runs read since they finished
        self.unknown = 0  # runs of the last count with no total of their own or their kind's
        self.kinds = {run.id: json.dumps({k: v for k, v in run.config.items() if k != "seed"},
                                         sort_keys=True, default=str) for run in runs}  # fmt: skip
        # (time, done) readings, oldest first; the rate's base is the last one from at least
        # ``window`` ago (the first reading while the sweep is younger)
        self.samples: deque[tuple[float, int]] = deque([(time.monotonic(), self.count()[0])])
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, name="work-watch", daemon=True)

    def _read(self, run: Run) -> tuple[int, int | None]:
        finished = run.id in self.results
        if run.id in self.final:
            return self.readings[run.id]
        try:
            d, t = self.work(run, run_dir(self.out_dir, run))
            d, t = max(0, int(d)), None if t is None else max(0, int(t))
        except Exception:  # a log being rewritten, an odd config: the bar never stops a sweep
            d, t = self.readings.get(run.id, (0, None))
        if finished:
            self.final.add(run.id)
            d = t = max(d, t or 0)  # a finished run has done all of its work
        self.readings[run.id] = (d, t)
        return d, t

    def count(self) -> tuple[int, int]:
        """``(done, total)`` over the runs, now (the total without the runs left unknown)."""
        readings = {run.id: self._read(run) for run in self.runs}
        by_kind: dict[str, list[int]] = {}
        kinds = self.kinds
        for run in self.runs:
            if (t := readings[run.id][1]) is not None:
                by_kind.setdefault(kinds[run.id], []).append(t)
        done = total = self.unknown = 0
        for run in self.runs:
            d, t = readings[run.id]
            if t is None and (same := by_kind.get(kinds[run.id])):
                t = round(sum(same) / len(same))
            if t is None:
                self.unknown += 1
                continue
            done, total = done + min(d, t), total + t
        return done, total

    def text(self) -> str:
        done, total = self.count()
        now = time.monotonic()
        while len(self.samples) > 1 and self.samples[1][0] <= now - self.window:
            self.samples.popleft()
        since, base = self.samples[0]
        self.samples.append((now, done))
        minutes = (now - since) / 60
        rate = (done - base) / minutes if minutes > 0 else 0.0
        line = f"{done:,}/{total:,} {self.unit}"
        if rate > 0:
            eta = (total - done) / rate
            span = f"{minutes * 60:.0f} s" if minutes < 2 else f"{minutes:.0f} min"
            line += (f", {rate:,.1f} {self.unit}/min over {span}, "
                     f"ETA {'≥ ' if self.unknown else ''}{int(eta // 60)}h{int(eta % 60):02d}m "
                     "at this rate")  # fmt: skip
        if self.unknown:
            line += f" (+{self.unknown} run{'s' if self.unknown > 1 else ''} not estimated yet)"
        return line

    def _poll(self) -> None:
        while not self._stop.wait(self.every):
            self.bar.set_postfix_str(self.text())

    def __enter__(self) -> _WorkWatch:
        self.bar.set_postfix_str(self.text())
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.bar.set_postfix_str(self.text())  # the bar's last line: the sweep's final count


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
    failures: dict[str, str] = {}
    if progress:  # what a resumed sweep skips and what it still trains, before the bar
        print(
            f"{out_dir}: {len(runs)} runs planned, {len(results)} finished (skipped), "
            f"{len(todo)} to run",
            flush=True,
        )
    watched = progress and work is not None and bool(todo)
    # Watched, the work's own rate and ETA stand in for tqdm's per run: a run of hours, or a
    # run another runner holds (counted at once), would make those mean nothing.
    layout = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]" if watched else None
    bar = tqdm(total=len(runs), initial=len(results), desc="runs", unit="run", disable=not progress,
               bar_format=layout)  # fmt: skip
    watch = (_WorkWatch(runs, out_dir, work, results, bar, work_unit) if watched
             else contextlib.nullcontext())  # fmt: skip
    with watch:
        if backend == "ray":
            if todo:
                _run_ray(todo, replacing, execute, out_dir, workers, address, retries, results,
                         failures, bar)  # fmt: skip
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
