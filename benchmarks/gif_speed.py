"""Speed of writing an episode's GIF: one shared palette against a palette per frame.

The frames of random-action rallies (reset seeds 0, 1, ...; ``--frames`` rendered frames in
all, 800 × 600) are written twice in this process, alternating ``--repeats`` times and keeping
the fastest of each:

1. ``tennis2d.video.write_video``: the frames use a handful of flat colours, so they are
   indexed into one palette of exactly those colours (lossless);
2. the baseline, what ``write_video`` did before: ``imageio.mimsave``, which quantises every
   frame to its own palette by median cut.

It prints both times, the speed-up, both file sizes and whether (1) reads back pixel for pixel.

    .venv/bin/python benchmarks/gif_speed.py [--frames 300] [--repeats 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
from PIL import Image

from tennis2d.rally_v0 import parallel_env
from tennis2d.video import write_video


def rally_frames(n: int) -> list[np.ndarray]:
    """``n`` rendered frames of random-action rallies."""
    env = parallel_env(render_mode="rgb_array")
    rng, frames, seed = np.random.default_rng(0), [], 0
    while len(frames) < n:
        env.reset(seed=seed)
        frames.append(env.render())
        while env.agents and len(frames) < n:
            actions = {a: rng.uniform(-1, 1, env.action_space(a).shape) for a in env.agents}
            env.step(actions)
            frames.append(env.render())
        seed += 1
    env.close()
    return frames


def timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    frames = rally_frames(args.frames)
    with tempfile.TemporaryDirectory() as tmp:
        ours, base = Path(tmp) / "shared.gif", Path(tmp) / "per-frame.gif"
        t_ours, t_base = [], []
        for _ in range(args.repeats):
            t_ours.append(timed(lambda: write_video(frames, ours, fps=15)))
            t_base.append(timed(lambda: imageio.mimsave(base, frames, duration=1000 / 15, loop=0)))
        # A GIF keeps one frame of each run of identical frames (their durations add up).
        kept = [f for i, f in enumerate(frames) if i == 0 or not np.array_equal(f, frames[i - 1])]
        with Image.open(ours) as gif:
            exact = gif.n_frames == len(kept)
            for k in range(gif.n_frames if exact else 0):
                gif.seek(k)
                exact &= np.array_equal(np.asarray(gif.convert("RGB")), kept[k])
        colours = len(np.unique(np.concatenate(frames).reshape(-1, 3), axis=0))
        print(
            f"{len(frames)} frames of {frames[0].shape[1]}×{frames[0].shape[0]}, {colours} colours"
        )
        print(f"shared palette (write_video): {min(t_ours):.2f} s, {ours.stat().st_size:,} bytes, "
              f"lossless: {exact}")  # fmt: skip
        print(f"palette per frame (imageio):  {min(t_base):.2f} s, {base.stat().st_size:,} bytes")
        print(f"speed-up: {min(t_base) / min(t_ours):.1f}×")


if __name__ == "__main__":
    main()
