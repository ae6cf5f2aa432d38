"""A finished (or checkpointed) run read back: its config, its agents, its policy ready to act
(with what its post-training phase fitted), for evaluation, ``watch``, the reports' analyses
and post-hoc phases. Running a run is :mod:`tennis2d_lab.experiments.rl`'s job."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from tennis2d.files import load_checkpoint
from tennis2d_lab.agents import ALGOS, make_agent
from tennis2d_lab.agents.agent_training import joint_policy
from tennis2d_lab.agents.base import saved_config
from tennis2d_lab.experiments.calibration import PHASES
from tennis2d_lab.experiments.config import RunConfig
from tennis2d_lab.experiments.stack import make_predictor

__all__ = ["agents_of", "load_run", "read_run_config", "with_phase"]


def read_run_config(run_dir: str | Path) -> RunConfig:
    """The config of a run directory (its ``run.json``)."""
    path = Path(run_dir) / "run.json"
    if not path.exists():
        raise FileNotFoundError(
            f"no run.json in {run_dir}: is it a tennis2d train --out directory?"
        )
    return RunConfig.from_dict(json.loads(path.read_text()))


def load_run(
    run_dir: str | Path, which: str = "best", device: str = "cpu", cfg: RunConfig | None = None
) -> tuple[Any, Any]:
    """``(policy, predictor)`` of a run directory (``best`` or ``checkpoint``): the trained
    policy, ready to act, and its learnt predictor as it was then (None if it has none).
    ``cfg``: the run's config, if the caller has it (else read from ``run.json``)."""
    run_dir = Path(run_dir)
    path = run_dir / f"{which}.pt"
    if not path.exists():
        raise FileNotFoundError(
            f"no {path.name} in {run_dir}: is it a tennis2d train --out directory?"
        )
    blob = load_checkpoint(path)
    cfg = cfg or read_run_config(run_dir)
    predictor = make_predictor(cfg)
    if predictor is not None and "predictor" in blob.get("extras", {}):
        predictor.load_state_dict(blob["extras"]["predictor"])
    agents = agents_of(blob, device)
    policy = joint_policy(agents)
    if which == "best":  # the policy with its calibrated goal, if the run has one
        (agent, *_) = agents.values()
        policy = with_phase(cfg, run_dir, policy, agent.obs_dim, agent.act_dim)
    return policy, predictor


def with_phase(cfg: RunConfig, phase_dir: Path, policy: Any, obs_dim: int, act_dim: int) -> Any:
    """``policy`` with what the run's post-training phase fitted (its file in ``phase_dir``),
    or as it is where the run has none (or the phase fitted nothing)."""
    for phase in PHASES.values():
        if getattr(cfg, phase.key) is not None:
            return phase.wrap(cfg, phase_dir, policy, obs_dim)
    return policy


def agents_of(
    blob: dict[str, Any], device: str = "cpu", training_state: bool = False
) -> dict[str, Any]:
    """The trained agents of a loaded checkpoint (``best`` or ``checkpoint``), by player, their
    policies restored (for analyses that need the agent, not only its policy). With
    ``training_state`` (a ``checkpoint.pt`` only: ``best.pt`` holds the policies alone) the
    critics, optimisers and buffers are restored too."""
    agents = {}
    # best.pt written before predictors were saved with it is the bare {player: policy} dict.
    policies = blob.get("agents", blob)
    for name, s in policies.items():  # a checkpoint's agent state holds its policy state too
        agent = make_agent(
            s["algo"],
            s["obs_dim"],
            s["act_dim"],
            saved_config(ALGOS[s["algo"]].config_class, json.loads(s["config"])),
            device=device,
        )
        if training_state:
            agent.load_state_dict(s)
        else:
            agent.load_policy_state(s)
        agents[name] = agent
    return agents
