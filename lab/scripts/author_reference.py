"""Run the thesis author's published code (github:maytusp/tennis2d_RL) as the reference.

The thesis's tables came from that code. This script trains and evaluates single-agent runs of
it, one process per phase, on a checkout the user provides, and writes one
``<out>/runs/<task>-<reward>-seed<k>/result.json`` per run: the best validation return (the
number the author's protocol ranks runs by) and the author's own 1,000-episode HR / NPR / SR / AR.
It commits none of the author's code: it reads ``main_rl.py`` from the checkout and applies these
changes in memory before running it, each recorded in every result:

- ``SEEDS`` (main_rl.py line 84, ``range(30)``) becomes the one seed asked for, so one process
  trains one run (the author trains the 30 one after another in one process);
- Python's ``random`` is seeded with the run's seed (the code seeds numpy and torch in
  ``process`` but not ``random``, which draws every replay batch, agent.py line 39), so a run
  here is reproducible on one machine; every other RNG is as the author left it;
- ``NUM_EPISODES`` (line 68) changes only when ``--episodes`` asks (a smoke test; such a run is
  marked ``"protocol": false`` and a report must leave it out).

Under pymunk 6.2.1 (the release current when the code was published) the code runs unchanged
otherwise. Install it apart from the project's pymunk 7, e.g.
``python3.11 -m pip install --target /tmp/pymunk6 pymunk==6.2.1``, and pass ``--pymunk``.

    .venv/bin/python lab/scripts/author_reference.py --checkout ~/tennis2d_RL \\
        --pymunk /tmp/pymunk6 --tasks serve counter smash --reward rbf --seeds 0-9 \\
        --out results/author-reference

Runs already finished are skipped; a run killed part-way restarts from its beginning (the
author's code keeps no checkpoint). Runs go task by task within a seed, so a partial sweep
covers every task.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TASKS = ("serve", "counter", "smash")
REWARDS = ("rbf", "linear", "poly")  # main_rl.py's --reward_func names

# The bootstrap each phase runs in a fresh interpreter: the author's main_rl.py, read from the
# checkout, with the recorded substitutions, executed as __main__ (its module body is the run).
_BOOTSTRAP = r"""
import random, re, sys
checkout, seed, episodes = sys.argv[1], int(sys.argv[2]), sys.argv[3]
sys.argv = [checkout + "/main_rl.py"] + sys.argv[4:]
sys.path.insert(0, checkout)
random.seed(seed)
source = open(checkout + "/main_rl.py").read()
source, n = re.subn(r"(?m)^SEEDS = .*$", "SEEDS = [%d]" % seed, source)
assert n == 1, "main_rl.py: expected one 'SEEDS = ...' line, found %d" % n
if episodes != "protocol":
    source, n = re.subn(r"(?m)^NUM_EPISODES = .*$", "NUM_EPISODES = %d" % int(episodes), source)
    assert n == 1, "main_rl.py: expected one 'NUM_EPISODES = ...' line, found %d" % n
exec(compile(source, checkout + "/main_rl.py", "exec"), {"__name__": "__main__"})
"""


def parse_seeds(text: str) -> list[int]:
    """'0-9' → 0…9; '0,3,5' → [0, 3, 5]; '4' → [4]."""
    seeds: list[int] = []
    for part in text.split(","):
        if "-" in part:
            low, high = (int(v) for v in part.split("-", 1))
            if high < low:
                raise argparse.ArgumentTypeError(f"seed range {part!r} runs backwards")
            seeds.extend(range(low, high + 1))
        else:
            seeds.append(int(part))
    if not seeds or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"seeds {text!r}: give non-negative integers")
    return seeds


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def checkout_commit(checkout: Path) -> str:
    """The checkout's git commit, or the sha256 of its main_rl.py and tennis2d.py if not a repo."""
    probe = subprocess.run(
        ["git", "-C", str(checkout), "rev-parse", "HEAD"], capture_output=True, text=True
    )
    if probe.returncode == 0:
        return probe.stdout.strip()
    import hashlib

    digest = hashlib.sha256()
    for name in ("main_rl.py", "tennis2d.py", "agent.py", "ounoise.py"):
        digest.update((checkout / name).read_bytes())
    return "sha256:" + digest.hexdigest()


def pymunk_version(python: str, env: dict[str, str]) -> str:
    probe = subprocess.run(
        [python, "-c", "import pymunk; print(pymunk.version)"],
        capture_output=True,
        text=True,
        env=env,
    )
    if probe.returncode != 0:
        raise SystemExit(f"error: pymunk does not import for the author's code:\n{probe.stderr}")
    return probe.stdout.strip()


def write_json_atomically(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as handle:
        json.dump(data, handle, indent=2, sort_keys=True)
        handle.write("\n")
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def run_phase(python, checkout, seed, episodes, args, workdir, env, log):
    command = [python, "-c", _BOOTSTRAP, str(checkout), str(seed), episodes, *args]
    started = time.monotonic()
    cpu_before = os.times()
    with open(log, "a") as handle:
        handle.write(f"$ main_rl.py {' '.join(args)}  (seed {seed})\n")
        handle.flush()
        code = subprocess.run(
            command, cwd=workdir, env=env, stdout=handle, stderr=handle
        ).returncode
    cpu_after = os.times()
    cpu = (cpu_after.children_user - cpu_before.children_user) + (
        cpu_after.children_system - cpu_before.children_system
    )
    if code != 0:
        failed = f"the author's main_rl.py {' '.join(args)} failed (rc {code}); see {log}"
        raise RuntimeError(failed)
    return time.monotonic() - started, cpu


def load_array(path: Path) -> np.ndarray:
    if not path.exists():
        raise RuntimeError(f"the author's code did not write {path.name}")
    return np.load(path, allow_pickle=False)


def run_one(task, reward, seed, ns, python, env, meta) -> dict:
    run_id = f"{task}-{reward}-seed{seed}"
    work = ns.work / run_id
    if work.exists():
        shutil.rmtree(work)  # a killed run restarts from its beginning
    work.mkdir(parents=True)
    log = work / "log.txt"
    common = ["--task", task, "--reward_func", reward]
    train_wall, train_cpu = run_phase(
        python, ns.checkout, seed, ns.episodes, ["--train", *common], work, env, log
    )
    eval_wall, eval_cpu = run_phase(python, ns.checkout, seed, ns.episodes, common, work, env, log)
    prefix = work / "results_ddpg_exp4" / f"DDPG_task_{task}_{reward}_"
    curve = load_array(Path(f"{prefix}0_eval_returns_mean.npy"))
    figures = {
        name: float(load_array(Path(f"{prefix}orig_model_{name}.npy"))[0])
        for name in ("hr", "npr", "sr", "ar")
    }
    best = int(np.argmax(curve))
    result = {
        "run": run_id,
        "task": task,
        "reward": reward,
        "seed": seed,
        "protocol": ns.episodes == "protocol",
        "training_episodes": 1000 if ns.episodes == "protocol" else int(ns.episodes),
        "best_validation_return": float(curve[best]),
        "best_validation_episode": (best + 1) * 10,  # validation after every 10th episode
        "validation_returns": [round(float(v), 6) for v in curve],
        "evaluation_episodes": 1000,
        "HR": 100 * figures["hr"],
        "NPR": 100 * figures["npr"],
        "SR": 100 * figures["sr"],
        "AR": figures["ar"],
        "train_wall_s": round(train_wall, 1),
        "train_cpu_s": round(train_cpu, 1),
        "eval_cpu_s": round(eval_cpu, 1),
        **meta,
    }
    write_json_atomically(ns.out / "runs" / run_id / "result.json", result)
    shutil.rmtree(work)
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkout", type=Path, required=True, help="the author's repository")
    parser.add_argument("--pymunk", type=Path, help="a --target directory holding pymunk 6.2.1")
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS))
    parser.add_argument("--reward", choices=REWARDS, default="rbf")
    parser.add_argument("--seeds", type=parse_seeds, default=parse_seeds("0-9"))
    parser.add_argument("--out", type=Path, default=Path("results/author-reference"))
    parser.add_argument("--work", type=Path, default=Path("runs/author-reference-work"))
    parser.add_argument(
        "--episodes", default="protocol", help="training episodes (default: the code's 1,000)"
    )
    parser.add_argument("--python", default=sys.executable, help="the interpreter to run it with")
    ns = parser.parse_args(argv)
    ns.checkout = ns.checkout.resolve()
    ns.work = ns.work.resolve()
    ns.out = ns.out.resolve()
    if not (ns.checkout / "main_rl.py").is_file():
        parser.error(f"{ns.checkout} holds no main_rl.py: pass the author's repository")
    if ns.episodes != "protocol" and not ns.episodes.isdigit():
        parser.error("--episodes takes a positive integer")

    env = dict(os.environ, SDL_VIDEODRIVER="dummy", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(ns.pymunk.resolve()) if ns.pymunk else "", env.get("PYTHONPATH", "")) if p
    )
    changes = ["SEEDS = [seed] (main_rl.py:84)", "random.seed(seed) before the run"]
    if ns.episodes != "protocol":
        changes.append(f"NUM_EPISODES = {ns.episodes} (main_rl.py:68)")
    meta = {
        "author_commit": checkout_commit(ns.checkout),
        "changes": changes,
        "pymunk": pymunk_version(ns.python, env),
        "cpu": cpu_model(),
        "python": platform.python_version(),
        "torch_threads": 1,
    }
    plan = [(t, s) for s in ns.seeds for t in ns.tasks]
    todo = [
        (t, s)
        for t, s in plan
        if not (ns.out / "runs" / f"{t}-{ns.reward}-seed{s}" / "result.json").exists()
    ]
    print(f"{len(plan) - len(todo)} of {len(plan)} runs finished; {len(todo)} to run", flush=True)
    started = time.monotonic()
    for done, (task, seed) in enumerate(todo):
        result = run_one(task, ns.reward, seed, ns, ns.python, env, meta)
        elapsed = time.monotonic() - started
        eta = elapsed / (done + 1) * (len(todo) - done - 1)
        print(
            f"[{done + 1}/{len(todo)}] {result['run']}: SR {result['SR']:.1f} HR {result['HR']:.1f}"
            f" NPR {result['NPR']:.1f} best validation {result['best_validation_return']:.3f}"
            f" ({result['train_cpu_s']:.0f} CPU-s; ETA {eta / 60:.0f} min)",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
