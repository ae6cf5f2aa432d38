"""Shared test set-up of the lab's tests: no window, one torch thread, fewer resamples."""

import os

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
# One torch thread, as in the runner's workers: the test networks are small, and on a 2-core
# machine that is also running something else, two threads per process fight for the cores
# (beside a sweep, the DDPG-on-Pendulum test ran past its 600-s timeout with two threads).
os.environ.setdefault("OMP_NUM_THREADS", "1")


def pytest_configure(config):
    import torch

    torch.set_num_threads(1)


@pytest.fixture
def few_resamples(monkeypatch):
    """Reports read with 200 bootstrap resamples, not the 2,000 they commit: a test of how a
    report reads its statistics checks verdicts on rows far apart, which 200 settle, and
    rliable's probability of improvement costs a few ms a resample (SciPy's Mann-Whitney U)."""
    from tennis2d_lab.experiments import statistics

    monkeypatch.setattr(statistics, "REPS", 200)
