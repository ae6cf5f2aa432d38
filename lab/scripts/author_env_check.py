"""The ``thesis`` preset's environment against the thesis author's own, episode by episode.

The author's ``tennis2d.py`` (github:maytusp/tennis2d_RL, on a checkout the user provides) runs
in a child process under pymunk 6.2.1 (``--pymunk``: a ``pip install --target`` directory),
unchanged: it plays ``--episodes`` episodes per task, the author's way (three zero-action
decisions, then uniform random actions in [0, 1]², the author's action space), and records each
episode's start, actions, observations, rewards and end. This script then replays every episode
in :class:`tennis2d.envs.thesis.ThesisEnv` from the same start with the same actions, and
reports how far the two drift apart (observations in the author's units), whether they end on
the same decision with the same reward, and both systems' HR / NPR / SR over the episodes.

``rally`` does the same with the author's ``tennis2d_multi.py`` (both players random).
Random rackets rarely keep a rally going, so ``rally-long`` drives both with a ball-tracking
rule (move under the ball, swing when it is near and low; Gaussian noise on top) and changes
the wind as the author's nonstationary rally does (``rally-winds``, a new draw after every
100th counted decision, counted across rallies); the replay changes the preset's wind at the
same decisions.

    .venv/bin/python lab/scripts/author_env_check.py --checkout ~/tennis2d_RL \\
        --pymunk /tmp/pymunk6 --episodes 300 --out results/author-reference/env-check.json

It commits nothing of the author's code: the child imports it from the checkout.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from tennis2d.envs.thesis import ThesisEnv
from tennis2d.files import write_json_atomic
from tennis2d.machine import cpu_model
from tennis2d.metrics import proportion_interval

# The child: the author's environment as main_rl.py builds it (max_timestep 150, num_skip 4,
# continuous control, no rendering, short_eps), played with recorded random actions.
_CHILD = r"""
import json, sys
import numpy as np
checkout, task, episodes, seed, out = sys.argv[1:6]
sys.path.insert(0, checkout)
import tennis2d as author
np.random.seed(int(seed))
actions_rng = np.random.default_rng(int(seed) + 1)
env = author.create_tennis2D_env(False, 150, 4, True, False, True, task=task, reward_func="rbf")
episodes_out = []
for k in range(int(episodes)):
    env.reset()
    body = env.ball_body
    start = {"racket_x": float(env.player_body.position[0]),
             "ball": [float(body.position[0]), float(body.position[1])],
             "velocity": [float(body.velocity[0]), float(body.velocity[1])],
             "mass": float(body.mass),
             "target_x": float(env.target_body.position[0])}
    before = dict(env.total_hits)
    obs, actions, rewards, done, n = [env.get_env_state().tolist()], [], [], False, 0
    while not done:
        a = np.full((1, 2), 0.5) if n < 3 else actions_rng.uniform(0.0, 1.0, (1, 2))
        state, reward, done = env.step(a)
        actions.append(a[0].tolist()); rewards.append(float(reward)); obs.append(state.tolist())
        n += 1
    after = env.total_hits
    episodes_out.append({"start": start, "actions": actions, "rewards": rewards, "obs": obs,
                         "hit": after["player"] > before["player"],
                         "net_pass": after["right"] + after["target"]
                         > before["right"] + before["target"],
                         "success": after["target"] > before["target"]})
json.dump(episodes_out, open(out, "w"))
"""

# The same for the rally (tennis2d_multi.py as main_multi_agent.py builds it: 1,500 decisions).
# "rally-long": a ball-tracking rule with noise, and the nonstationary rally's wind switches.
_CHILD_RALLY = r"""
import json, sys
import numpy as np, torch
checkout, task, episodes, seed, out = sys.argv[1:6]
sys.path.insert(0, checkout)
import tennis2d_multi as author
np.random.seed(int(seed))
actions_rng = np.random.default_rng(int(seed) + 1)
WINDS = [-2.5, -1.5, 0.0, 1.5, 2.5]

def tracking(state):
    ball_x, ball_y = 1000 * state[12], 1000 * state[13]
    out = []
    for i, side in ((0, 1.0), (1, -1.0)):
        racket_x = 1000 * state[6 * i]
        force = np.clip((ball_x + 30 * side - racket_x) / 40, -1, 1)
        swing = side if abs(ball_x - racket_x) < 60 and ball_y < 240 else -side
        a = np.array([force, swing]) + 0.2 * actions_rng.normal(size=2)
        out.append(np.clip((a + 1) / 2, 0, 1))
    return np.array(out)

env = author.create_tennis2D_env(2, True, 1500, 4, True, False, True)
episodes_out, counted = [], 0
for k in range(int(episodes)):
    env.reset()
    body = env.ball_body
    start = {"served": env.who_play - 1,
             "ball": [float(body.position[0]), float(body.position[1])],
             "velocity": [float(body.velocity[0]), float(body.velocity[1])],
             "mass": float(body.mass)}
    state = env.get_env_state()
    obs, actions, rewards, winds, done, n = [state.tolist()], [], [], [], False, 0
    while not done:
        if n < 3:
            a = np.full((2, 2), 0.5)
        elif task == "rally-long":
            a = tracking(state)
        else:
            a = actions_rng.uniform(0.0, 1.0, (2, 2))
        winds.append(float(env.wind_magnitude))
        state, reward, done = env.step([torch.tensor(a[i:i + 1]) for i in range(2)])
        actions.append(a.tolist()); rewards.append([reward["player1"], reward["player2"]])
        obs.append(state.tolist())
        n += 1
        if task == "rally-long" and n > 3:  # main_multi_agent.py's switch, its count
            if counted % 100 == 99:
                env.wind_magnitude = WINDS[np.random.choice(len(WINDS))]
            counted += 1
    episodes_out.append({"start": start, "actions": actions, "rewards": rewards, "obs": obs,
                         "winds": winds, "hits": float(sum(env.cum_rewards.values()))})
json.dump(episodes_out, open(out, "w"))
"""


def author_episodes(checkout: Path, pymunk: Path, task: str, episodes: int, seed: int) -> list:
    """The author's environment's episodes (``task`` "rally": its two-player one)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "episodes.json"
        env = dict(os.environ, SDL_VIDEODRIVER="dummy", OMP_NUM_THREADS="1",
                   PYTHONPATH=os.pathsep.join([str(pymunk), str(checkout)]))  # fmt: skip
        done = subprocess.run(
            [sys.executable, "-c", _CHILD_RALLY if task.startswith("rally") else _CHILD,
             str(checkout), task,
             str(episodes), str(seed), str(out)],
            env=env, capture_output=True, text=True, cwd=tmp,
        )  # fmt: skip
        if done.returncode != 0:
            raise SystemExit(f"the author's environment failed:\n{done.stderr[-3000:]}")
        return json.loads(out.read_text())


def replay(task: str, episode: dict) -> dict:
    """The author's episode played again in the preset: its start, its actions."""
    env = ThesisEnv(task)
    s = episode["start"]
    impulse = [v * s["mass"] for v in s["velocity"]]
    start = {"racket_x": s["racket_x"], "ball": s["ball"], "impulse": impulse,
             "target_x": s["target_x"]}  # fmt: skip
    obs, _ = env.reset(options={"start": start})
    ours, rewards, terminated = [obs.astype(np.float64)], [], False
    for a in episode["actions"]:
        if terminated:
            break
        force, torque_ccw = 2 * a[0] - 1, 2 * a[1] - 1  # the author's [0, 1] (force, torque)
        obs, reward, terminated, _, info = env.step(np.array([-torque_ccw, force]))
        ours.append(obs.astype(np.float64))
        rewards.append(reward)
    theirs = np.array(episode["obs"][: len(ours)], np.float64)
    # The preset clips its observation to float32; the author's are float64.
    drift = np.abs(np.array(ours) - theirs).max(axis=0)
    return {
        "same_length": len(rewards) == len(episode["rewards"]) and terminated,
        "same_reward": abs(sum(rewards) - sum(episode["rewards"])) < 1e-4,
        "drift_px": float(1000.0 * max(drift[[0, 1, 6, 7, 11, 12]])),  # positions, in px
        "hit": info["hits"] > 0,
        "net_pass": bool(info["ever_net_pass"]),
        "success": bool(info["success"]),
    }


def replay_rally(episode: dict) -> dict:
    """The author's rally played again in the preset's: its start, both players' actions."""
    from tennis2d.envs.thesis_rally import ThesisRallyEnv
    from tennis2d.thesis_world import ThesisParams

    env = ThesisRallyEnv()
    s = episode["start"]
    impulse = [v * s["mass"] for v in s["velocity"]]
    obs, _ = env.reset(options={"start": {"served": s["served"], "ball": s["ball"],
                                          "impulse": impulse}})  # fmt: skip
    ours, rewards = [obs["player_0"].astype(np.float64)], []
    for a, wind in zip(episode["actions"], episode["winds"], strict=True):
        if not env.agents:
            break
        if wind != env.world.params.wind:  # the author's switch, at the same decision
            env.world.change_air(ThesisParams(ball_mass=s["mass"], wind=wind, drag=0.0))
        moves = {agent: np.array([-(2 * a[i][1] - 1), 2 * a[i][0] - 1])
                 for i, agent in enumerate(env.possible_agents)}  # fmt: skip
        obs, reward, _, _, info = env.step(moves)
        ours.append(obs["player_0"].astype(np.float64))
        rewards.append([reward["player_0"], reward["player_1"]])
    theirs = np.array(episode["obs"][: len(ours)], np.float64)
    drift = np.abs(np.array(ours) - theirs).max(axis=0)
    same = len(rewards) == len(episode["rewards"]) and not env.agents
    return {"same_length": same, "same_reward": rewards == episode["rewards"][: len(rewards)],
            "drift_px": float(1000.0 * max(drift[[0, 1, 6, 7, 12, 13]])),
            "hits": info["player_0"]["hits"]}  # fmt: skip


def _rates(rows: list[dict]) -> dict:
    n = len(rows)
    out = {}
    for key, name in (("hit", "HR"), ("net_pass", "NPR"), ("success", "SR")):
        k = sum(bool(r[key]) for r in rows)
        out[name] = 100.0 * k / n
        out[f"{name}_interval"] = proportion_interval(k, n)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checkout", type=Path, required=True, help="the author's repository")
    parser.add_argument("--pymunk", type=Path, required=True, help="a directory with pymunk 6.2.1")
    tasks = ["serve", "counter", "smash", "rally", "rally-long"]
    parser.add_argument("--tasks", nargs="+", default=tasks, choices=tasks)
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("results/author-reference/env-check.json"))
    ns = parser.parse_args(argv)
    report: dict = {"episodes_per_task": ns.episodes, "seed": ns.seed, "cpu": cpu_model(),
                    "policy": "3 zero decisions, then uniform random in [0, 1]^2"}  # fmt: skip
    for task in ns.tasks:
        theirs = author_episodes(ns.checkout.resolve(), ns.pymunk.resolve(), task, ns.episodes,
                                 ns.seed)  # fmt: skip
        rally = task.startswith("rally")
        ours = [replay_rally(e) if rally else replay(task, e) for e in theirs]
        drift = sorted(r["drift_px"] for r in ours)
        report[task] = {
            "same_end": sum(r["same_length"] and r["same_reward"] for r in ours),
            "same_length": sum(r["same_length"] for r in ours),
            "drift_px_median": drift[len(drift) // 2],
            "drift_px_max": drift[-1],
            "drift_over_1px": sum(d > 1.0 for d in drift),
        }
        r = report[task]
        if task == "rally-long":
            lengths = [len(e["actions"]) for e in theirs]
            r["policy"] = ("3 zero decisions, then a ball-tracking rule with N(0, 0.2) noise; "
                           "the wind switched as the nonstationary rally's")  # fmt: skip
            r["wind_changes"] = sum(sum(w0 != w1 for w0, w1 in itertools.pairwise(e["winds"]))
                                    for e in theirs)  # fmt: skip
            r["decisions_mean"], r["decisions_max"] = float(np.mean(lengths)), max(lengths)
        if rally:
            r["author"] = {"average_hits": float(np.mean([e["hits"] for e in theirs]))}
            r["preset"] = {"average_hits": float(np.mean([e["hits"] for e in ours]))}
            figures = (f"average hits {r['author']['average_hits']:.2f} (author), "
                       f"{r['preset']['average_hits']:.2f} (preset)")  # fmt: skip
        else:
            r["author"], r["preset"] = _rates(theirs), _rates(ours)
            figures = "author HR/NPR/SR " + "/".join(f"{r['author'][k]:.1f}" for k in
                                                     ("HR", "NPR", "SR")) + ", preset " + "/".join(
                f"{r['preset'][k]:.1f}" for k in ("HR", "NPR", "SR"))  # fmt: skip
        print(f"{task}: {r['same_end']}/{ns.episodes} episodes end alike; drift median "
              f"{r['drift_px_median']:.2g} px, max {r['drift_px_max']:.3g} px; {figures}",
              flush=True)  # fmt: skip
    write_json_atomic(ns.out, report)
    return 0 if all(math.isfinite(report[t]["drift_px_max"]) for t in ns.tasks) else 1


if __name__ == "__main__":
    sys.exit(main())
