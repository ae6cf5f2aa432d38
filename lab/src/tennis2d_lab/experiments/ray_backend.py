"""The runner's Ray backend: each run a one-CPU task on a Ray cluster, or a local instance.

``address`` names a cluster; ``None`` starts a Ray instance for this machine alone. The driver
writes each ``result.json`` it gets back, so finished runs land in the driver's ``out_dir`` even
without a shared file system; the workers' checkpoints and logs go to the same path on their own
machines (use a shared directory, or ``rsync`` them back, to keep those too).
"""

from __future__ import annotations

import importlib.util
import os
import sys
import traceback
import warnings
from pathlib import Path
from typing import Any

from tennis2d.files import write_json_atomic

__all__ = ["RAY_LOOPBACK_ENV", "RAY_NICENESS_ENV", "run_on_ray", "start_local_ray"]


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


def _ray_task(runner: Any, execute: Any, run: Any, out_dir: str, replace: bool) -> dict:
    runner.worker_init()
    return runner.run_one(execute, run, Path(out_dir), replace)


def run_on_ray(
    runner: Any,
    todo: list[Any],
    replacing: set[str],
    execute: Any,
    out_dir: Path,
    workers: int,
    address: str | None,
    retries: int,
    results: dict[str, dict],
    failures: dict[str, str],
    bar: Any,
) -> None:
    """Run ``todo`` on Ray (the runner's ``run_all`` with ``backend="ray"``), filling
    ``results`` and ``failures`` by run id and moving ``bar`` as each run ends. ``runner``: the
    runner module, whose ``run_one`` each task calls (after its ``worker_init``) and whose
    ``result_path`` the driver writes each result to; it is passed, not imported, so this
    backend depends on nothing of the runner's."""
    if not todo:
        return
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
        remote = ray.remote(num_cpus=1, max_retries=retries, retry_exceptions=True)(_ray_task)
        out = str(out_dir.resolve())
        refs = {remote.remote(runner, execute, run, out, run.id in replacing): run for run in todo}
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1)
            run = refs.pop(ready[0])
            try:
                result = ray.get(ready[0])
                write_json_atomic(runner.result_path(out_dir, run), result)
                results[run.id] = result
            except Exception as e:
                failures[run.id] = "".join(traceback.format_exception(e))
            bar.update()
    finally:
        if started:
            ray.shutdown()
