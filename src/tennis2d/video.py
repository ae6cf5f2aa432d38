"""Episodes to GIF or MP4 files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["record_episode", "write_video"]


def write_video(frames: list[np.ndarray], path: str | Path, fps: int = 15) -> Path:
    """Write RGB frames (H, W, 3) to ``path``; the suffix picks the format (.gif or .mp4)."""
    import imageio.v2 as imageio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"video path must end in .gif or .mp4, got {str(path)!r}")
    if not frames:
        raise ValueError("no frames to write")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{suffix}")  # written whole, then renamed
    if suffix == ".gif":
        imageio.mimsave(tmp, frames, duration=1000.0 / fps, loop=0)
    else:
        with imageio.get_writer(tmp, fps=fps, codec="libx264", macro_block_size=1) as writer:
            for frame in frames:
                writer.append_data(frame)
    tmp.replace(path)
    return path


def record_episode(
    env: Any,
    policy: Any,
    path: str | Path,
    seed: int = 0,
    episodes: int = 1,
    scale: int = 1,
    hold_frames: int = 8,
) -> dict[str, Any]:
    """Play ``episodes`` episodes of ``policy`` in ``env`` (made with ``render_mode="rgb_array"``)
    and write them to ``path``; ``scale`` = 2 halves the picture. Returns a summary per episode.
    """
    if getattr(env, "render_mode", None) != "rgb_array":
        raise ValueError("record_episode needs an env made with render_mode='rgb_array'")
    multi = hasattr(env, "possible_agents")
    frames, summary = [], []
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        if hasattr(policy, "reset"):
            policy.reset()
        frames.append(env.render()[::scale, ::scale])
        total, done = 0.0, False
        while not done:
            if multi:
                obs, rewards, terms, truncs, infos = env.step(policy(obs))
                total += sum(rewards.values())
                info = next(iter(infos.values()))
                done = not env.agents
            else:
                obs, reward, terminated, truncated, info = env.step(policy(obs))
                total += float(reward)
                done = terminated or truncated
            frames.append(env.render()[::scale, ::scale])
        frames.extend([frames[-1]] * hold_frames)  # pause on the outcome
        summary.append({"seed": seed + i, "return": total, "outcome": info.get("outcome", "")})
    write_video(frames, path, fps=env.metadata.get("render_fps", 15))
    return {"path": str(path), "frames": len(frames), "episodes": summary}
