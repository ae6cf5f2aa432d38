"""Episodes to GIF or MP4 files."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tennis2d.episodes import parallel_policy, parallel_view, play
from tennis2d.files import atomic_path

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
    shapes = {(np.shape(f), np.asarray(f).dtype) for f in frames}
    if len(shapes) != 1 or any(len(s) != 3 or s[2] != 3 or d != np.uint8 for s, d in shapes):
        raise ValueError(
            f"frames must share one (H, W, 3) uint8 shape, got {sorted(map(str, shapes))}"
        )
    with atomic_path(path) as tmp:
        if suffix == ".gif":
            indexed = _shared_palette(frames)
            if indexed is None:  # photographic frames: each gets its own quantised palette
                imageio.mimsave(tmp, frames, duration=1000.0 / fps, loop=0)
            else:
                first, *rest = indexed
                first.save(tmp, format="GIF", save_all=True, append_images=rest,
                           duration=1000.0 / fps, loop=0)  # fmt: skip
        else:
            with imageio.get_writer(tmp, fps=fps, codec="libx264", macro_block_size=1) as writer:
                for frame in frames:
                    writer.append_data(frame)
    return path


def _shared_palette(frames: list[np.ndarray]) -> list[Any] | None:
    """The frames as palette images sharing one palette of every colour they use, or None if
    they use more than a GIF's 256.

    Our renderer draws a handful of flat colours (a rally's 700 frames use 10), so this is
    lossless, and about six times faster than quantising each frame on its own (median cut
    per frame took 44 of a rally GIF's 52 s)."""
    from PIL import Image

    def image(frame: np.ndarray) -> Any:  # made twice rather than kept: frames are 1.4 MB each
        return Image.fromarray(np.ascontiguousarray(frame))

    colours: set[tuple[int, int, int]] = set()
    for frame in frames:
        counts = image(frame).getcolors(256)  # None past 256 distinct colours
        if counts is None:
            return None
        colours.update(rgb for _, rgb in counts)
        if len(colours) > 256:
            return None
    palette = Image.new("P", (1, 1))
    palette.putpalette([v for rgb in sorted(colours) for v in rgb])  # no padding: fewer bits
    return [image(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]


def _swing_layer(env: Any) -> Any:
    """The layer of ``env``'s wrapper stack that plays one swing per step (it calls its
    ``on_control_step`` after every control step), or None."""
    layer = env
    while layer is not None:
        if "on_control_step" in vars(layer):
            return layer
        layer = getattr(layer, "env", None)
    return None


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
    view, act = parallel_view(env), parallel_policy(policy, env)
    frames, summary = [], []

    def draw(*_: Any) -> None:
        frames.append(env.render()[::scale, ::scale])

    on_step: Any = draw
    # One step of a swing env (the rally's, a task's) is many control steps: draw each.
    swings = _swing_layer(env)
    turn_based = swings is not None
    if turn_based:
        swings.on_control_step, on_step = draw, None
    try:
        for i in range(episodes):
            episode = play(view, act, seed + i, on_step=on_step, reset_policy=policy, on_reset=draw)
            frames.extend([frames[-1]] * hold_frames)  # pause on the outcome
            outcome = episode.info.get("outcome", "")
            summary.append(
                {"seed": seed + i, "return": sum(episode.returns.values()), "outcome": outcome}
            )
    finally:
        if turn_based:
            swings.on_control_step = None  # the env no longer draws into these frames
    write_video(frames, path, fps=env.metadata.get("render_fps", 15))
    return {"path": str(path), "frames": len(frames), "episodes": summary}
