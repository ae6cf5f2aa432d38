"""A digest of what a seed produces: episodes of every environment stack and short training runs.

Run it before and after a change that must not change behaviour; the two JSON files must be
equal (on one machine: training differs in the last float bits between CPUs)::

    .venv/bin/python scripts/fingerprint.py > before.json   # ... change ...
    .venv/bin/python scripts/fingerprint.py > after.json && cmp before.json after.json

Timing fields (seconds) are left out; everything else a run writes is in the digest.
"""

from __future__ import annotations

import csv
import hashlib
import json
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from tennis2d.files import load_checkpoint
from tennis2d_lab.experiments import loading, rl
from tennis2d_lab.experiments.config import PRETRAINED
from tennis2d_lab.experiments.runner import Run

torch.set_num_threads(1)

ENV_STACKS = {
    "serve-fe": {"task": "serve", "relabel": "final"},
    "counter-sfe": {"task": "counter", "style": "sfe", "frame_stack": 2},
    "smash-she-true": {"task": "smash", "style": "she", "augment": {"predictor": "true"}},
    "counter-dyn": {"task": "counter", "dynamics": "extrapolation", "distance_scale": 100.0},
    "rally-true": {"task": "rally", "augment": {"predictor": "true", "k": 2}},
}
RUNS = {
    "serve-ddpg-relabel": {"task": "serve", "relabel": "future:2", "select_by": "SR"},
    "counter-sac": {"task": "counter", "algo": "sac", "dynamics": "extrapolation"},
    "smash-td3-true": {"task": "smash", "algo": "td3", "augment": {"predictor": "true"}},
    "counter-dm-finetune": {"task": "counter", "augment": {"predictor": "dm", "finetune": True}},
    "rally-ddpg": {"task": "rally", "max_cycles": 200},
    # the shipped rally's path: one swing per return, one SAC learner for both sides, DynARL
    "rally-swing-self-play-sac": {
        "task": "rally",
        "style": "swing",
        "self_play": True,
        "algo": "sac",
        "augment": {"predictor": "true"},
        "max_cycles": 400,
    },
}
SHORT = {"episodes": 8, "eval_every": 4, "eval_episodes": 3, "final_eval_episodes": 4,
         "checkpoint_every": 4, "agent": {"random_steps": 60, "batch_size": 16}}  # fmt: skip
TIMING = {"train_seconds", "train_cpu_seconds", "seconds", "wall_seconds", "cpu_seconds",
          "earlier_compute"}  # fmt: skip


def _digest(h: hashlib._Hash, value: object) -> None:
    if isinstance(value, dict):
        for k in sorted(value):
            h.update(str(k).encode())
            _digest(h, value[k])
    elif isinstance(value, list | tuple):
        for v in value:
            _digest(h, v)
    elif isinstance(value, np.ndarray):
        h.update(np.ascontiguousarray(value).tobytes())
    else:
        h.update(repr(value).encode())


def episodes(cfg: dict, n: int = 3) -> str:
    env = rl.make_env(rl.resolve(cfg))
    rng = np.random.default_rng(7)
    h = hashlib.sha256()
    rally = hasattr(env, "possible_agents")
    for ep in range(n):
        obs, _ = env.reset(seed=ep)
        _digest(h, obs)
        for _ in range(400):
            if rally:
                act = {a: rng.uniform(-1, 1, 2) for a in env.agents}
                obs, rew, term, trunc, info = env.step(act)
                _digest(h, [obs, rew, term, trunc])
                if not env.agents:
                    break
            else:
                obs, rew, term, trunc, info = env.step(rng.uniform(-1, 1, 2))
                keep = {k: v for k, v in info.items() if k != "params"}
                _digest(h, [obs, rew, term, trunc, keep, info["params"].as_dict()])
                if term or trunc:
                    break
    return h.hexdigest()


def training(cfg: dict) -> dict[str, str]:
    out: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(tmp) / "run"
        result = rl.execute(Run("fp", {**SHORT, **cfg}), run_dir)
        result["train"] = {k: v for k, v in result["train"].items() if k not in TIMING}
        result.pop("earlier_compute")
        h = hashlib.sha256()
        _digest(h, result)
        out["result"] = h.hexdigest()
        for name in ("episodes.csv", "evals.csv"):
            with open(run_dir / name) as f:
                rows = [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(f)]
            h = hashlib.sha256()
            _digest(h, rows)
            out[name] = h.hexdigest()
        blob = torch.load(run_dir / "best.pt", weights_only=True)
        h = hashlib.sha256()
        _digest(h, _tensors(blob))
        out["best.pt"] = h.hexdigest()
    return out


def calibration(episodes: int = 64, evaluation_episodes: int = 20) -> dict[str, str]:
    """The shipped Serve agent's path after training: a GP goal calibrator fitted on
    ``episodes`` of its play, then the calibrated policy evaluated."""
    run = PRETRAINED / "agents" / "serve"
    cfg = loading.read_run_config(run)
    cfg = replace(
        cfg, goal_calibration={**cfg.goal_calibration, "episodes": episodes},
        evaluation=replace(cfg.evaluation, final_episodes=evaluation_episodes),
    )  # fmt: skip
    (agent,) = loading.agents_of(load_checkpoint(run / "best.pt")).values()
    with tempfile.TemporaryDirectory() as tmp:
        figures = rl.calibration_phase(cfg, run, out_dir=Path(tmp))
        plain, _ = loading.load_run(run, cfg=replace(cfg, goal_calibration=None))
        calibrated = loading.with_phase(cfg, Path(tmp), plain, agent.obs_dim, agent.act_dim)
        assert calibrated is not plain, "the calibrator was not fitted"
        metrics = rl.final_evaluation(cfg, calibrated, None)
        blob = torch.load(Path(tmp) / "calibration.pt", weights_only=True)
    blob["figures"] = {k: v for k, v in blob["figures"].items() if k not in TIMING}
    out = {}
    for name, value in (("figures", {k: v for k, v in figures.items() if k not in TIMING}),
                        ("evaluation", metrics), ("calibration.pt", _tensors(blob))):  # fmt: skip
        h = hashlib.sha256()
        _digest(h, value)
        out[name] = h.hexdigest()
    return out


def _tensors(value: object) -> object:
    """The saved state's values; an agent's ``config`` (the JSON of its whole config
    dataclass, defaults included) is left out, so that removing an unused option does not
    change the digest of what was learnt."""
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().numpy()
    if isinstance(value, dict):
        return {k: _tensors(v) for k, v in value.items() if k != "config"}
    if isinstance(value, list | tuple):
        return [_tensors(v) for v in value]
    return value


def main() -> None:
    report = {
        "episodes": {name: episodes(cfg) for name, cfg in ENV_STACKS.items()},
        "training": {name: training(cfg) for name, cfg in RUNS.items()},
        "calibration": calibration(),
    }
    json.dump(report, sys.stdout, indent=2, sort_keys=True)
    print()


if __name__ == "__main__":
    main()
