"""The benchmark installs alone: a fresh virtual environment with ``pip install`` of the
repository's root (not the lab) runs Gymnasium's and PettingZoo's API checks without torch, and
its command line evaluates a reference policy and says what to install for a lab command."""

import subprocess
import sys
import textwrap
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CHECK = textwrap.dedent(
    """
    import importlib.util, sys
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    from pettingzoo.test import parallel_api_test
    import tennis2d
    from tennis2d import rally_v0

    for env_id in tennis2d.GYM_IDS.values():
        env = gym.make(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        obs, info = env.reset(seed=0)
        assert env.observation_space.contains(obs), env_id
    parallel_api_test(rally_v0.parallel_env(), num_cycles=200)
    assert importlib.util.find_spec("torch") is None, "torch is installed"
    assert importlib.util.find_spec("tennis2d_lab") is None, "the lab is installed"
    assert "torch" not in sys.modules
    print("benchmark-only install: API checks passed")
    """
)


@pytest.mark.timeout(900)
def test_the_benchmark_installs_alone_and_passes_the_api_tests_without_torch(tmp_path):
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = env_dir / "bin" / "python"
    install = subprocess.run(
        [python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", str(ROOT)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert install.returncode == 0, install.stderr[-3000:]
    names = subprocess.run(
        [python, "-m", "pip", "list", "--format=freeze"], capture_output=True, text=True
    ).stdout.lower()
    installed = {line.split("==")[0] for line in names.splitlines()}
    assert {"tennis2d", "pymunk", "pygame", "gymnasium", "pettingzoo", "numpy"} <= installed
    assert not installed & {"torch", "tennis2d-lab", "rliable", "pandas", "matplotlib"}

    env = {"SDL_VIDEODRIVER": "dummy", "PYGAME_HIDE_SUPPORT_PROMPT": "1", "PATH": "/usr/bin"}
    check = subprocess.run(
        [python, "-c", CHECK], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert check.returncode == 0, check.stderr[-3000:]
    assert "API checks passed" in check.stdout

    cli = env_dir / "bin" / "tennis2d"
    evaluated = subprocess.run(
        [cli, "evaluate", "serve", "--episodes", "3", "--json"],
        capture_output=True, text=True, env=env, cwd=tmp_path,
    )  # fmt: skip
    assert evaluated.returncode == 0, evaluated.stderr[-3000:]
    assert '"episodes": 3' in evaluated.stdout
    lab = subprocess.run(
        [cli, "train", "serve", "--out", "x"], capture_output=True, text=True, env=env,
        cwd=tmp_path,
    )  # fmt: skip
    assert lab.returncode == 2 and "command of the lab" in lab.stderr


def test_the_benchmarks_modules_import_nothing_of_the_lab_or_torch():
    # The same, in this (full) environment: importing every benchmark module pulls in neither.
    code = (
        "import sys, pkgutil, importlib, tennis2d\n"
        "for m in pkgutil.walk_packages(tennis2d.__path__, 'tennis2d.'):\n"
        "    importlib.import_module(m.name)\n"
        "bad = sorted(n for n in sys.modules if n.split('.')[0] in ('torch', 'tennis2d_lab'))\n"
        "assert not bad, bad\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
