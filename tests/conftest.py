"""Shared test set-up: no window, no sound, and the reduced-versus-full switch for slow checks."""

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
# One torch thread, as in the runner's workers: the test networks are small, and on a 2-core
# machine that is also running something else, two threads per process fight for the cores
# (beside a sweep, the DDPG-on-Pendulum test ran past its 600-s timeout with two threads).
os.environ.setdefault("OMP_NUM_THREADS", "1")

# Slow checks run a reduced count by default (what CI runs); TENNIS2D_FULL=1 runs the full count.
FULL = os.environ.get("TENNIS2D_FULL", "") == "1"


def pytest_configure(config):
    import torch

    torch.set_num_threads(1)


def load_script(name: str) -> ModuleType:
    """A script under ``scripts/`` imported as a module (the scripts are not a package)."""
    path = Path(__file__).parents[1] / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    # Registered before it runs, as an import would: its dataclasses look their module up.
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def few_resamples(monkeypatch):
    """Reports read with 200 bootstrap resamples, not the 2,000 they commit: a test of how a
    report reads its statistics checks verdicts on rows far apart, which 200 settle, and
    rliable's probability of improvement costs a few ms a resample (SciPy's Mann-Whitney U)."""
    from tennis2d.experiments import statistics

    monkeypatch.setattr(statistics, "REPS", 200)
