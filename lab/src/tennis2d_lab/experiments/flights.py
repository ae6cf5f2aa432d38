"""The ball's flights during a final evaluation: the statistics behind the trajectory and hit
figures (thesis Figs. 4.7-4.10, 5.3-5.4, 7.7-7.10)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["FlightLog", "flight_summary"]


class FlightLog(gym.Wrapper):
    """Records the ball at every control step and the first hit of each episode. Put it right
    around the task env (``make_env(..., inner=FlightLog)``)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.episodes: list[dict[str, Any]] = []

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        x, y = self.env.unwrapped.physics.ball_values()[:2]
        self.episodes.append({"xy": [(x, y)], "hit": None, "success": False})
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        x, y, vx, vy, _ = self.env.unwrapped.physics.ball_values()
        ep = self.episodes[-1]
        ep["xy"].append((x, y))
        if info["hit"] and ep["hit"] is None:
            speed, angle = math.hypot(vx, vy), math.degrees(math.atan2(vy, vx))
            ep["hit"] = (speed, angle, abs(x - info["target_x"]))
        ep["success"] = ep["success"] or bool(info["success"])
        return obs, reward, terminated, truncated, info


def flight_summary(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-step mean/std of the ball's x and y over episodes and one (speed, angle, distance,
    success) point per hit."""
    longest = max(len(e["xy"]) for e in episodes)
    stats: dict[str, list] = {"n": [], "x_mean": [], "x_std": [], "y_mean": [], "y_std": []}
    for t in range(longest):
        pts = np.array([e["xy"][t] for e in episodes if len(e["xy"]) > t])
        stats["n"].append(len(pts))
        for i, c in enumerate("xy"):
            stats[f"{c}_mean"].append(round(float(pts[:, i].mean()), 2))
            stats[f"{c}_std"].append(round(float(pts[:, i].std()), 2))
    hits = [[round(v, 2) for v in e["hit"]] + [int(e["success"])] for e in episodes if e["hit"]]
    return {
        "trajectory": stats,
        "hits": {"columns": ["speed", "angle", "distance", "success"], "rows": hits},
    }
