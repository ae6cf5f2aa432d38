"""Bit-identity: a seed gives the same episodes and the same training run, every time.

``scripts/fingerprint.py`` digests seeded episodes of every environment stack and short training
runs. Episodes (physics, rules, wrappers, observation units: no torch) must match the digests
committed in ``tests/golden/`` (made before the redesign of issue 11, which changed no number);
training is compared between two runs on this machine, since torch's results differ in the last
bits between CPUs.
"""

import json
from pathlib import Path

import pytest

from lab_scripts import load_script

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def fingerprint():
    return load_script("fingerprint")


def test_episodes_of_every_stack_match_the_committed_digests(fingerprint):
    golden = json.loads((Path(__file__).parent / "golden/fingerprint-episodes.json").read_text())[
        "episodes"
    ]
    got = {name: fingerprint.episodes(cfg) for name, cfg in fingerprint.ENV_STACKS.items()}
    assert got == golden


@pytest.mark.parametrize("name", ["serve-ddpg-relabel", "counter-sac", "rally-ddpg"])
def test_a_short_run_is_bit_identical_when_repeated(fingerprint, name):
    cfg = fingerprint.RUNS[name]
    first, second = fingerprint.training(cfg), fingerprint.training(cfg)
    assert first == second
    assert set(first) == {"result", "episodes.csv", "evals.csv", "best.pt"}
