"""Speed of the environments: control steps/s and the overhead around PyMunk.

For each task, the same episodes (seeds 0, 1, ...) run twice in this process:

1. through the environment's ``step`` (unwrapped: the control step itself), with a fixed
   sequence of random actions;
2. as the bare ``space.step`` calls those control steps make: the same resets and actions
   (the racket servos set untimed before each control step, so the rackets swing as in (1)),
   and only the ``substeps`` calls of ``space.step`` per control step timed.

The ratio of (1) to (2) is what the Python around PyMunk costs relative to the physics itself.
3. (1) again with ``Physics.direct_step = False``: each substep through ``pymunk.Space.step``
   rather than Chipmunk's ``cpSpaceStep`` called directly; the ratio is what the direct call
   saves.
Timings alternate the two measurements ``--repeats`` times and keep the fastest of each, so a
noisy machine affects both alike. Then ``gymnasium.make_vec`` throughput with 1, 2 and 8
environments, sync and async.

    .venv/bin/python benchmarks/env_speed.py [--steps 20000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import tennis2d
from tennis2d.physics import Physics
from tennis2d.rally_v0 import parallel_env


def _episodes(env, n_steps: int, rng: np.random.Generator) -> list[tuple[int, np.ndarray]]:
    """Seeds and action sequences of random-action episodes totalling ``n_steps`` steps."""
    plan, total, seed = [], 0, 0
    while total < n_steps:
        env.reset(seed=seed)
        actions, done = [], False
        while not done:
            a = rng.uniform(-1, 1, size=(2,)).astype(np.float32)
            actions.append(a)
            done = _step(env, a)
        plan.append((seed, np.array(actions)))
        total += len(actions)
        seed += 1
    return plan


def _step(env, a) -> bool:
    if isinstance(env, tennis2d.envs.RallyEnv):
        _, _, term, trunc, _ = env.step({"player_0": a, "player_1": -a})
        return not env.agents
    _, _, term, trunc, _ = env.step(a)
    return term or trunc


def time_env(env, plan) -> float:
    elapsed = 0.0
    for seed, actions in plan:
        env.reset(seed=seed)
        t0 = time.perf_counter()
        for a in actions:
            _step(env, a)
        elapsed += time.perf_counter() - t0
    return elapsed


def time_bare(env, plan) -> float:
    physics = env.physics
    space_step, dt, sub = physics.space.step, physics.court.dt, physics.court.substeps
    n_rackets = len(physics.rackets)
    clock = time.perf_counter
    overhead = min(-clock() + clock() for _ in range(1000))  # cost of reading the clock
    elapsed = 0.0
    for seed, actions in plan:
        env.reset(seed=seed)
        for a in actions:
            physics.set_action(0, float(a[0]), float(a[1]))
            if n_rackets == 2:
                physics.set_action(1, -float(a[0]), -float(a[1]))
            t0 = clock()
            for _ in range(sub):
                space_step(dt)
            elapsed += clock() - t0 - overhead
    return elapsed


def time_env_wrapped_step(env, plan) -> float:
    Physics.direct_step = False  # worlds built at the resets below step through Space.step
    try:
        return time_env(env, plan)
    finally:
        Physics.direct_step = True


def control_step_ratio(name: str, env, n_steps: int, repeats: int) -> None:
    plan = _episodes(env, n_steps, np.random.default_rng(0))
    steps = sum(len(a) for _, a in plan)
    best_env, best_bare, best_wrapped = float("inf"), float("inf"), float("inf")
    for _ in range(repeats):
        best_env = min(best_env, time_env(env, plan))
        best_bare = min(best_bare, time_bare(env, plan))
        best_wrapped = min(best_wrapped, time_env_wrapped_step(env, plan))
    print(
        f"{name:8s} {steps / best_env:9.0f} control steps/s  "
        f"({1e6 * best_env / steps:6.1f} us/step, "
        f"bare space.step {1e6 * best_bare / steps:5.1f} us)"
    )
    print(f"{name} ratio (control step / bare space.step): {best_env / best_bare:.2f}")
    print(f"{name} ratio (control step via Space.step / direct): {best_wrapped / best_env:.2f}")


def vec_throughput(n_envs: int, mode: str, n_steps: int) -> float:
    envs = gym.make_vec("Tennis2D/Counter-v1", num_envs=n_envs, vectorization_mode=mode)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(n_steps, n_envs, 2)).astype(np.float32)
    for a in actions[:50]:
        envs.step(a)
    t0 = time.perf_counter()
    for a in actions:
        envs.step(a)
    elapsed = time.perf_counter() - t0
    envs.close()
    return n_steps * n_envs / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="control steps per task")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--vec-steps", type=int, default=2000)
    args = parser.parse_args()
    for task in ("serve", "counter", "smash"):
        control_step_ratio(task, tennis2d.envs.Tennis2DEnv(task), args.steps, args.repeats)
    control_step_ratio("rally", parallel_env(), args.steps, args.repeats)
    print("\nmake_vec throughput, Tennis2D/Counter-v1 (env steps/s, all envs together):")
    for mode in ("sync", "async"):
        for n in (1, 2, 8):
            print(f"  {mode:5s} x{n}: {vec_throughput(n, mode, args.vec_steps):8.0f}")


if __name__ == "__main__":
    main()
