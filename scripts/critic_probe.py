"""Does a trained critic tell nearby actions apart as the game does? (An analysis, not a test.)

For a finished single-task run's last checkpoint (its actor and critic as training left them),
plays episodes (seeds 0..N-1, the training dynamics) with the deterministic policy and, at the
steps before the ball is hit, perturbs that one step's action by ``δ`` along each action
dimension and plays the rest of the episode with the policy again. The episode depends on its
seed alone, so the replay reaches the same state and each perturbation's true return ``G(δ)``
is measured exactly; the critic's ``Q(s, a + δ)`` is read beside it. Printed, over the
perturbations whose true return moves (``|ΔG| > --moves``), pooled and in bands of ``|ΔG|``
(``--bands``):

- ``slope``: the least-squares slope of ``ΔQ`` on ``ΔG`` (1: the critic sees the whole effect of
  the action on the return; 0: it is blind to it);
- ``correlation`` of ``ΔQ`` and ``ΔG``, and ``sign_agreement``: the fraction whose ``ΔQ`` has
  the sign of ``ΔG`` (0.5 is chance);

and, per state: ``correlation_within_states`` (averaged over the states), ``better_available``
(the fraction of states where some perturbation truly improves the return),
``critic_finds_it`` (where it does, how often the critic's preferred perturbation is one that
improves) beside ``chance_of_finding_it`` (the fraction that improve: a random pick's rate).

SAC's critic values its sampled policy with an entropy bonus, the probe's returns the mean
policy: compare differences across ``δ`` at one state, not the levels.

    .venv/bin/python scripts/critic_probe.py results/calibration/runs/<run> [--episodes 40]
"""

from __future__ import annotations

import argparse
import itertools
import json
from typing import Any

import numpy as np
import torch

from tennis2d.experiments.rl import agents_of, read_run_config
from tennis2d.experiments.stack import make_env
from tennis2d.files import load_checkpoint

DELTAS = (-0.6, -0.3, -0.1, 0.1, 0.3, 0.6)


def critic_value(agent: Any, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """The value the agent's actor is trained on: the twin critics' minimum where there are two."""
    return critic_values(agent, obs, actions)["min"]


def critic_values(agent: Any, obs: np.ndarray, actions: np.ndarray) -> dict[str, np.ndarray]:
    """``{"min": the value the actor is trained on}``, and each twin's own (``q1``, ``q2``)
    where the critic is a pair."""
    x = torch.as_tensor(np.repeat(obs[None], len(actions), axis=0), dtype=torch.float32)
    a = torch.as_tensor(actions, dtype=torch.float32)
    critic = agent.critic
    with torch.no_grad():
        if hasattr(critic, "q1") and hasattr(critic, "q2"):  # a pair: its minimum from them
            q1, q2 = critic.q1(x, a).numpy(), critic.q2(x, a).numpy()
            return {"min": np.minimum(q1, q2), "q1": q1, "q2": q2}
        if hasattr(critic, "min"):
            return {"min": critic.min(x, a).numpy()}
        return {"min": critic(x, a).numpy()}


def twin_figures(dg: np.ndarray, dq1: np.ndarray, dq2: np.ndarray) -> dict[str, Any]:
    """Whether the twins' blindness is shared or each its own. ``q1_q2_correlation`` near 1:
    both critics make the same error (averaging more critics would not remove it); near 0:
    each critic's differences are its own noise, which an average of N critics shrinks ~√N.
    ``mean_of_twins``: how the pair's average follows the true differences."""
    if len(dg) < 2 or np.std(dq1) == 0 or np.std(dq2) == 0:
        return {"perturbations": len(dg)}
    return {
        "q1_q2_correlation": round(float(np.corrcoef(dq1, dq2)[0, 1]), 3),
        "q1": agreement(dg, dq1),
        "q2": agreement(dg, dq2),
        "mean_of_twins": agreement(dg, (dq1 + dq2) / 2),
    }


def play(env: Any, agent: Any, seed: int, prefix: list[np.ndarray], action: np.ndarray | None):
    """Replays ``prefix``, takes ``action`` (if given), then the policy to the end.
    Returns the observations and actions taken, the return and the first hit's step."""
    obs, _ = env.reset(seed=seed)
    observations, actions, total, hit_step, done, t = [], [], 0.0, None, False, 0
    while not done:
        if t < len(prefix):
            a = prefix[t]
        elif t == len(prefix) and action is not None:
            a = action
        else:
            a = agent.act(obs, explore=False)
        observations.append(obs)
        actions.append(np.asarray(a, np.float32))
        obs, reward, terminated, truncated, info = env.step(a)
        total += float(reward)
        if hit_step is None and info["hits"] > 0:
            hit_step = t
        done = terminated or truncated
        t += 1
    return observations, actions, total, hit_step


def probe(
    env: Any,
    agent: Any,
    episodes: int,
    stride: int = 3,
    moves: float = 1e-3,
    bands: tuple[float, ...] = (0.01, 0.1),
) -> dict[str, Any]:
    """The probe's figures for ``agent`` (an agent with ``act`` and ``critic``) on ``env``."""
    dq_all, dg_all, correlations = [], [], []
    twins: dict[str, list[float]] = {"q1": [], "q2": []}
    better, found, states, improving = 0, 0, 0, []
    for seed in range(episodes):
        observations, actions, episode_return, hit_step = play(env, agent, seed, [], None)
        if hit_step is None:
            continue
        for t in range(0, hit_step + 1, stride):
            base = actions[t]
            candidates = [base]
            for dim in range(agent.act_dim):
                for delta in DELTAS:
                    a = base.copy()
                    a[dim] = np.clip(a[dim] + delta, -1.0, 1.0)
                    candidates.append(a)
            returns = np.array([play(env, agent, seed, actions[:t], a)[2] for a in candidates])
            if returns[0] != episode_return:  # the replay must reach the same state
                raise RuntimeError(f"seed {seed}: the replayed episode differs from the first")
            values = critic_values(agent, observations[t], np.stack(candidates))
            q = values["min"]
            dg, dq = returns[1:] - returns[0], q[1:] - q[0]
            moved = np.abs(dg) > moves
            if not moved.any():
                continue
            states += 1
            dg_all.extend(dg[moved])
            dq_all.extend(dq[moved])
            for name in twins.keys() & values.keys():
                twins[name].extend((values[name][1:] - values[name][0])[moved])
            # A state whose moved returns or values are all equal has no correlation.
            if moved.sum() >= 3 and np.std(dq[moved]) > 0 and np.std(dg[moved]) > 0:
                correlations.append(float(np.corrcoef(dq[moved], dg[moved])[0, 1]))
            if dg.max() > moves:
                better += 1
                improving.append(float(np.mean(dg > moves)))
                found += int(dg[int(np.argmax(dq))] > moves)
    dg_arr, dq_arr = np.array(dg_all), np.array(dq_all)
    size = np.abs(dg_arr)
    edges = [moves, *sorted(bands), np.inf]
    by_band = {
        f"|dG| in ({lo:g}, {hi:g}]": agreement(dg_arr[band], dq_arr[band])
        for lo, hi in itertools.pairwise(edges)
        for band in [(size > lo) & (size <= hi)]
    }
    return {
        "episodes": episodes,
        "states": states,
        "correlation_within_states": round(float(np.mean(correlations)), 3)
        if correlations
        else None,
        "better_available": round(better / max(states, 1), 3),
        "critic_finds_it": round(found / max(better, 1), 3),
        # What a critic picking a perturbation at random would find: the improving fraction.
        "chance_of_finding_it": round(float(np.mean(improving)), 3) if improving else None,
        "all": agreement(dg_arr, dq_arr),
        **by_band,
        **(
            {"twins": twin_figures(dg_arr, np.array(twins["q1"]), np.array(twins["q2"]))}
            if len(twins["q1"]) == len(dg_arr) > 0
            else {}
        ),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a finished single-task run directory with checkpoint.pt")
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--stride", type=int, default=3, help="probe every STRIDE-th step")
    parser.add_argument("--moves", type=float, default=1e-3, help="|ΔG| counted as a change")
    parser.add_argument(
        "--bands", type=float, nargs="+", default=[0.01, 0.1], help="edges of the |ΔG| bands"
    )
    args = parser.parse_args()
    cfg = read_run_config(args.run)
    if cfg.rally:
        parser.error(f"{args.run} is a rally run; this reads single-task runs")
    blob = load_checkpoint(f"{args.run}/checkpoint.pt")
    (agent,) = agents_of(blob, training_state=True).values()
    env = make_env(cfg, "train")
    figures = probe(env, agent, args.episodes, args.stride, args.moves, tuple(args.bands))
    header = {"run": args.run, "algo": agent.algo}
    c = agent.config
    critic = {"hidden": list(c.critic_hidden or c.hidden), "layer_norm": c.critic_layer_norm,
              "dense": c.critic_dense}  # fmt: skip
    if c.critic_bins:
        critic |= {"bins": c.critic_bins, "value_range": list(c.critic_value_range)}
    header["critic"] = critic
    print(json.dumps({**header, **figures}, indent=2))


def agreement(dg: np.ndarray, dq: np.ndarray) -> dict[str, float]:
    """How the critic's differences follow the true ones, pooled over perturbations."""
    if len(dg) < 2:
        return {"perturbations": len(dg)}
    return {
        "perturbations": len(dg),
        "mean_abs_dG": round(float(np.abs(dg).mean()), 4),
        "mean_abs_dQ": round(float(np.abs(dq).mean()), 4),
        "slope": round(float(dg @ dq / (dg @ dg)), 3),
        "correlation": round(float(np.corrcoef(dq, dg)[0, 1]), 3),
        "sign_agreement": round(float(np.mean(np.sign(dq) == np.sign(dg))), 3),
    }


if __name__ == "__main__":
    main()
