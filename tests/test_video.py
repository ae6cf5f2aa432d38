"""GIF and MP4 writing (tennis2d.video)."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from tennis2d.video import write_video

FLAT = np.array([[20, 90, 40], [250, 250, 250], [200, 60, 30]], np.uint8)


def _read_gif(path):
    with Image.open(path) as gif:
        palette_size = len(gif.getpalette()) // 3  # the global colour table (read at frame 0)
        frames = []
        for k in range(gif.n_frames):
            gif.seek(k)
            frames.append(np.asarray(gif.convert("RGB")))
        return frames, palette_size


def test_a_gif_of_flat_colours_is_written_losslessly_with_one_small_palette(tmp_path):
    rng = np.random.default_rng(0)
    frames = [FLAT[rng.integers(0, 3, (24, 32))] for _ in range(5)]
    back, palette_size = _read_gif(write_video(frames, tmp_path / "flat.gif"))
    assert len(back) == 5
    assert all(np.array_equal(a, b) for a, b in zip(back, frames, strict=True))
    assert palette_size <= 4  # the colours used (a GIF table rounds up to a power of two)


def test_a_gif_of_more_than_256_colours_is_quantised_frame_by_frame(tmp_path):
    rng = np.random.default_rng(1)
    frames = [rng.integers(0, 256, (24, 32, 3), dtype=np.uint8) for _ in range(3)]
    back, _ = _read_gif(write_video(frames, tmp_path / "noise.gif"))
    assert len(back) == 3 and back[0].shape == (24, 32, 3)
    # Lossy, but close: quantising to 256 colours keeps each channel near its value.
    assert np.abs(back[0].astype(int) - frames[0]).mean() < 40


def test_frames_of_few_colours_each_but_more_than_256_in_all_are_quantised_too(tmp_path):
    # 200 colours in each frame, none shared: each fits a palette, the pair does not.
    codes = np.arange(400).reshape(2, 10, 20)
    frames = [
        np.stack([c % 256, c // 256 * 100, c % 7 * 30], axis=-1).astype(np.uint8) for c in codes
    ]
    assert all(len(np.unique(f.reshape(-1, 3), axis=0)) == 200 for f in frames)
    back, _ = _read_gif(write_video(frames, tmp_path / "two.gif"))
    assert len(back) == 2 and np.abs(back[1].astype(int) - frames[1]).mean() < 40


def test_bad_frames_get_a_clear_error_and_write_nothing(tmp_path):
    good = np.zeros((4, 4, 3), np.uint8)
    for frames in ([], [good, np.zeros((4, 5, 3), np.uint8)], [good.astype(np.float32)],
                   [np.zeros((4, 4), np.uint8)]):  # fmt: skip
        with pytest.raises(ValueError, match="frames"):
            write_video(frames, tmp_path / "bad.gif")
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        write_video([good], tmp_path / "bad.png")
    assert not list(tmp_path.iterdir())
