"""Speed of the thesis preset's environment, against the author's own and against bare PyMunk.

The same random-action decisions are played, in this run:

1. by :class:`tennis2d.envs.thesis.ThesisEnv` (``step``: 4 substeps, their contacts, drag and
   wind, the tally; no short-episode play-out, so every decision is one), and for the rally by
   :class:`tennis2d.envs.thesis_rally.ThesisRallyEnv` (both players act);
2. as the bare ``space.step`` calls such decisions make (the same worlds, no force set);
3. with ``--checkout``/``--pymunk``: by the author's ``tennis2d.py`` or ``tennis2d_multi.py``
   (github:maytusp/tennis2d_RL) under pymunk 6.2.1, in a child process, timed there the same
   way (the rally's child needs torch: the author's rally takes its actions as tensors).

It prints µs per decision and the ratios (1) / (2) and (3) / (1). Timings keep the fastest of
``--repeats`` alternating rounds, so a busy machine slows each alike.

    .venv/bin/python benchmarks/thesis_env_speed.py [--decisions 5000] [--repeats 3] \\
        [--checkout ~/tennis2d_RL --pymunk /tmp/pymunk6]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

from tennis2d.envs.thesis import ThesisEnv
from tennis2d.envs.thesis_rally import ThesisRallyEnv
from tennis2d.thesis_world import SUBSTEP

_AUTHOR = r"""
import sys, time
import numpy as np
checkout, task, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path.insert(0, checkout)
import tennis2d as author
env = author.create_tennis2D_env(False, 10**9, 4, True, False, False, task=task)
rng = np.random.default_rng(0)
np.random.seed(0)
done, spent = True, 0.0
for _ in range(n):
    if done:
        env.reset()
    a = rng.uniform(0, 1, (1, 2))
    t = time.perf_counter()
    _, _, done = env.step(a)
    spent += time.perf_counter() - t
print(1e6 * spent / n)
"""

_AUTHOR_RALLY = r"""
import sys, time
import numpy as np, torch
checkout, task, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path.insert(0, checkout)
import tennis2d_multi as author
env = author.create_tennis2D_env(2, True, 10**9, 4, True, False, True)
rng = np.random.default_rng(0)
np.random.seed(0)
done, spent = True, 0.0
for _ in range(n):
    if done:
        env.reset()
    a = [torch.tensor(rng.uniform(0, 1, (1, 2))) for _ in range(2)]
    t = time.perf_counter()
    _, _, done = env.step(a)
    spent += time.perf_counter() - t
print(1e6 * spent / n)
"""


def bare_us(env: ThesisEnv | ThesisRallyEnv, n: int) -> float:
    """µs per decision of only the ``space.step`` calls: a fresh world every 150 decisions (an
    episode's at most), no force set."""
    spent, space = 0.0, None
    for i in range(n):
        if i % 150 == 0:
            env.reset(seed=i)
            space = env.world.bodies.space
        t = time.perf_counter()
        for _ in range(4):
            space.step(SUBSTEP)
        spent += time.perf_counter() - t
    return 1e6 * spent / n


def preset_us(task: str, n: int) -> tuple[float, float]:
    """µs per decision of the preset's ``step``, and of the bare ``space.step`` calls it makes."""
    env = ThesisEnv(task, short_episodes=False)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    stepped = 0.0
    for _ in range(n):
        if env.tally.ended:
            env.reset(seed=int(rng.integers(1 << 30)))
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        t = time.perf_counter()
        env.step(a)
        stepped += time.perf_counter() - t
    return 1e6 * stepped / n, bare_us(env, n)


def rally_us(n: int) -> tuple[float, float]:
    """The same two timings for the preset's rally, both players acting every decision."""
    env = ThesisRallyEnv()
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    stepped = 0.0
    for _ in range(n):
        if not env.agents:
            env.reset(seed=int(rng.integers(1 << 30)))
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        t = time.perf_counter()
        env.step(actions)
        stepped += time.perf_counter() - t
    return 1e6 * stepped / n, bare_us(env, n)


def author_us(checkout: str, pymunk: str, task: str, n: int) -> float:
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", PYTHONPATH=os.pathsep.join([pymunk, checkout]))
    child = _AUTHOR_RALLY if task == "rally" else _AUTHOR
    out = subprocess.run([sys.executable, "-c", child, checkout, task, str(n)], env=env,
                         capture_output=True, text=True, check=True)  # fmt: skip
    return float(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--decisions", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--checkout", help="the author's repository (optional)")
    parser.add_argument("--pymunk", help="a --target directory holding pymunk 6.2.1")
    ns = parser.parse_args(argv)
    head = "| task | preset µs / decision | bare space.step µs | preset / bare |"
    if ns.checkout:
        head += " author's µs / decision | author / preset |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for task in ("serve", "counter", "smash", "rally"):
        best_p = best_b = best_a = float("inf")
        for _ in range(ns.repeats):
            p, b = rally_us(ns.decisions) if task == "rally" else preset_us(task, ns.decisions)
            best_p, best_b = min(best_p, p), min(best_b, b)
            if ns.checkout:
                best_a = min(best_a, author_us(ns.checkout, ns.pymunk, task, ns.decisions))
        row = f"| {task} | {best_p:.1f} | {best_b:.1f} | {best_p / best_b:.2f} |"
        if ns.checkout:
            row += f" {best_a:.1f} | {best_a / best_p:.2f} |"
        print(row, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
