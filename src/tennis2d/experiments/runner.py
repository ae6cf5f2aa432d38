"""A resumable runner of independent runs in local worker processes.

A run is ``Run(id, config)``; ``execute(run, run_dir) -> dict`` does it and returns its result.
Each finished run leaves ``run_dir/result.json`` (written atomically), so a runner started again
— after a crash, a kill or on another day — skips what is done. A failed run is retried once,
then reported in the returned failures. Workers are separate processes (one torch thread each)
that die with the runner, and a run holds a lock on its directory while it runs, so two runners
started on the same output never train the same run twice at once.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import json
import os
import signal
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

__all__ = ["Run", "run_all"]


@dataclass(frozen=True)
class Run:
    id: str
    config: dict[str, Any] = field(default_factory=dict)


def _result_path(out_dir: Path, run: Run) -> Path:
    return out_dir / "runs" / run.id / "result.json"


def _write_json(path: Path, obj: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")
    tmp.replace(path)


def _worker_init() -> None:
    # Die with the runner (Linux): a killed runner must not leave workers training on.
    with contextlib.suppress(OSError, AttributeError):  # not Linux: no such safeguard
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover
        pass


def _do(execute: Callable[[Run, Path], dict], run: Run, out_dir: Path) -> dict:
    run_dir = out_dir / "runs" / run.id
    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / ".lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RuntimeError(f"run {run.id} is being run by another process") from None
        result = execute(run, run_dir)
        result = {"id": run.id, "config": run.config, **result}
        _write_json(_result_path(out_dir, run), result)
    return result


def load_result(out_dir: str | Path, run: Run) -> dict | None:
    path = _result_path(Path(out_dir), run)
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:
        return None  # a torn file from an old crash: run it again


def run_all(
    runs: Sequence[Run],
    execute: Callable[[Run, Path], dict],
    out_dir: str | Path,
    workers: int = 2,
    progress: bool = True,
    retries: int = 1,
) -> tuple[dict[str, dict], dict[str, str]]:
    """Run what is not finished yet; return ``(results by id, failures by id)``."""
    out_dir = Path(out_dir)
    ids = [r.id for r in runs]
    if len(set(ids)) != len(ids):
        raise ValueError("run ids must be unique")
    results: dict[str, dict] = {}
    todo = []
    for run in runs:
        done = load_result(out_dir, run)
        if done is not None and done.get("config") == run.config:
            results[run.id] = done
        else:
            todo.append(run)
    failures: dict[str, str] = {}
    from tqdm.auto import tqdm

    bar = tqdm(total=len(runs), initial=len(results), desc="runs", unit="run", disable=not progress)
    attempts = dict.fromkeys((r.id for r in todo), 0)
    if workers <= 1:
        for run in todo:
            while True:
                try:
                    results[run.id] = _do(execute, run, out_dir)
                    break
                except Exception:
                    attempts[run.id] += 1
                    if attempts[run.id] > retries:
                        failures[run.id] = traceback.format_exc()
                        break
            bar.update()
    else:
        with ProcessPoolExecutor(
            workers, mp_context=get_context("spawn"), initializer=_worker_init
        ) as pool:
            pending = {pool.submit(_do, execute, run, out_dir): run for run in todo}
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    run = pending.pop(fut)
                    try:
                        results[run.id] = fut.result()
                        bar.update()
                    except Exception as e:
                        attempts[run.id] += 1
                        if attempts[run.id] > retries:
                            failures[run.id] = "".join(traceback.format_exception(e))
                            bar.update()
                        else:
                            pending[pool.submit(_do, execute, run, out_dir)] = run
    bar.close()
    return results, failures
