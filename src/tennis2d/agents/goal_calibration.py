"""Goal calibration (beyond the thesis): the goal to *show* a trained goal-conditioned policy so
that it achieves the goal *wanted*, fitted on the policy's own episodes.

A policy shown the goal ``g`` at an episode's start achieves some ``g'`` near it; how far off,
and in which direction, depends on the start (in Serve, on the toss). That error is largely a
function of the first observation: fitted on a trained Serve policy's serves it explains about
two thirds of the landing error's variance. So its inverse can be learnt from plain play, by
hindsight: every episode that showed ``g`` and achieved ``g'`` says "to achieve ``g'`` from this
start, show ``g``". :class:`GoalCalibrator` is that inverse, an MLP from the first observation
with its goal entries set to the achieved goal to the goal that was shown; least squares, the
inputs and output standardised with the fitting data's moments, held-out error reported.
:class:`CalibratedPolicy` plays the policy with the calibrated goal: at an episode's first
observation it reads the wanted goal from the goal entries, asks the calibrator which goal to
show, and shows that one in every observation of the episode (every stacked frame's entry).

It knows nothing of the task: the goal's observation entries and the episodes' first
observations, achieved and shown goals are all it is given. It needs ``reset()`` at every
episode's start (:func:`tennis2d.episodes.play` calls it), and it changes only what the policy
is shown, never what the environment pays for.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

__all__ = ["MIN_EPISODES", "CalibratedPolicy", "GoalCalibrationConfig", "GoalCalibrator"]

MIN_EPISODES = 32  # achieved-goal episodes below which no calibrator is fitted


@dataclass(frozen=True)
class GoalCalibrationConfig:
    """The calibration phase's settings (run config key ``goal_calibration``)."""

    episodes: int = 1000  # episodes the best policy plays to fit it (counted in the result)
    hidden: tuple[int, ...] = (256, 256)
    fit_steps: int = 3000  # Adam steps, batches of 256, learning rate 1e-3
    held_out: float = 0.1  # share of the episodes kept out of the fit to report its error
    # MLPs fitted alike from other initial weights and batches; the shown goal is their mean
    ensemble: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "hidden", tuple(int(h) for h in self.hidden))
        if int(self.episodes) < MIN_EPISODES:
            raise ValueError(f"goal_calibration episodes must be >= {MIN_EPISODES}")
        if int(self.fit_steps) < 1 or not self.hidden or min(self.hidden) < 1:
            raise ValueError("goal_calibration fit_steps and hidden sizes must be >= 1")
        if int(self.ensemble) < 1:
            raise ValueError(f"goal_calibration ensemble must be >= 1, got {self.ensemble}")
        if not 0.0 <= float(self.held_out) < 0.5:
            raise ValueError(f"goal_calibration held_out must be in [0, 0.5), got {self.held_out}")


class GoalCalibrator(nn.Module):
    """The inverse of a policy's achieved goal: (first observation, wanted goal) → goal to show.

    ``goal_indices``: the observation entries holding the goal (one per stacked frame);
    ``seed``: its initial weights (the fit's batches come from the generator it is given).
    With ``config.ensemble`` K > 1, members 1..K-1 start from seeds ``seed + k`` and draw
    their batches from generators seeded ``generator.initial_seed() + k``; the held-out split
    is shared, and the shown goal is the members' mean."""

    def __init__(
        self,
        obs_dim: int,
        goal_indices: Sequence[int],
        config: GoalCalibrationConfig,
        seed: int = 0,
    ) -> None:
        super().__init__()
        if not goal_indices or min(goal_indices) < 0 or max(goal_indices) >= obs_dim:
            raise ValueError(
                f"goal indices {list(goal_indices)} outside an observation of {obs_dim}"
            )
        self.obs_dim, self.config = obs_dim, config
        self.register_buffer("goal_index", torch.as_tensor(list(goal_indices), dtype=torch.long))
        self.net = self._mlp(obs_dim, config.hidden, seed)
        # (member 0 is ``net``, as a one-member calibrator's files have it)
        self.members = nn.ModuleList(
            self._mlp(obs_dim, config.hidden, seed + k) for k in range(1, int(config.ensemble))
        )
        # standardisation of the inputs and of the shown goal; the shown goals' range (a goal
        # is never shown outside the goals the policy was shown in the fitting episodes)
        for name, shape in (("obs_mean", obs_dim), ("obs_std", obs_dim), ("moments", 2),
                            ("shown_range", 2)):  # fmt: skip
            self.register_buffer(name, torch.zeros(shape))

    @staticmethod
    def _mlp(obs_dim: int, hidden: tuple[int, ...], seed: int) -> nn.Sequential:
        layers: list[nn.Module] = []
        width = obs_dim
        with torch.random.fork_rng(devices=[]):  # its initial weights, not the caller's stream
            torch.manual_seed(seed)
            for h in hidden:
                layers += [nn.Linear(width, h), nn.ReLU()]
                width = h
            return nn.Sequential(*layers, nn.Linear(width, 1))

    def _nets(self) -> list[nn.Module]:
        return [self.net, *self.members]

    def _inputs(self, first_obs: np.ndarray, goal: np.ndarray) -> torch.Tensor:
        x = torch.as_tensor(np.asarray(first_obs, np.float32)).reshape(-1, self.obs_dim).clone()
        x[:, self.goal_index] = torch.as_tensor(np.asarray(goal, np.float32)).reshape(-1, 1)
        return (x - self.obs_mean) / self.obs_std

    def fit(
        self,
        first_obs: np.ndarray,
        achieved: np.ndarray,
        shown: np.ndarray,
        generator: torch.Generator,
    ) -> dict[str, float]:
        """Fit on episodes' first observations, their achieved and shown goals (observation
        units); returns the held-out median error of the shown goal and of the plain policy
        (how far the achieved goal fell from the shown one) on the same episodes."""
        first_obs = np.asarray(first_obs, np.float32).reshape(-1, self.obs_dim)
        achieved, shown = np.asarray(achieved, np.float64), np.asarray(shown, np.float64)
        n = len(first_obs)
        if n < MIN_EPISODES or achieved.shape != (n,) or shown.shape != (n,):
            raise ValueError(
                f"need >= {MIN_EPISODES} episodes with one achieved and one shown goal each, "
                f"got {n} observations, {achieved.shape} achieved, {shown.shape} shown"
            )
        if not (np.isfinite(first_obs).all() and np.isfinite(achieved).all()
                and np.isfinite(shown).all()):  # fmt: skip
            raise ValueError("goal calibration data must be finite")
        order = torch.randperm(n, generator=generator).numpy()
        n_out = round(self.config.held_out * n)
        fit_rows, out_rows = order[n_out:], order[:n_out]
        x_all = torch.as_tensor(first_obs).clone()
        x_all[:, self.goal_index] = torch.as_tensor(achieved, dtype=torch.float32).reshape(-1, 1)
        with torch.no_grad():
            self.obs_mean.copy_(x_all[fit_rows].mean(0))
            self.obs_std.copy_(x_all[fit_rows].std(0).clamp_min(1e-6))
            y_fit = torch.as_tensor(shown[fit_rows], dtype=torch.float32)
            self.moments.copy_(torch.stack([y_fit.mean(), y_fit.std().clamp_min(1e-6)]))
            self.shown_range.copy_(torch.stack([y_fit.min(), y_fit.max()]))
        x = self._inputs(first_obs[fit_rows], achieved[fit_rows])
        y = (y_fit - self.moments[0]) / self.moments[1]
        for k, net in enumerate(self._nets()):
            batches = (
                generator if k == 0
                else torch.Generator().manual_seed(generator.initial_seed() + k)
            )  # fmt: skip
            optimiser = torch.optim.Adam(net.parameters(), 1e-3)
            for _ in range(int(self.config.fit_steps)):
                rows = torch.randint(0, len(x), (min(256, len(x)),), generator=batches)
                loss = ((net(x[rows]).squeeze(1) - y[rows]) ** 2).mean()
                optimiser.zero_grad(set_to_none=True)
                loss.backward()
                optimiser.step()
        figures = {"fitted_episodes": float(len(fit_rows))}
        if n_out:
            predicted = self.shown_goal(first_obs[out_rows], achieved[out_rows])
            figures["held_out_median_error"] = float(np.median(np.abs(predicted - shown[out_rows])))
            figures["policy_median_error"] = float(
                np.median(np.abs(achieved[out_rows] - shown[out_rows]))
            )
        return figures

    def shown_goal(self, first_obs: np.ndarray, wanted: np.ndarray | float) -> np.ndarray:
        """The goal to show for ``wanted`` from ``first_obs`` (batched or one), within the
        range of goals shown while fitting."""
        with torch.no_grad():
            x = self._inputs(first_obs, np.atleast_1d(wanted))
            z = torch.stack([net(x).squeeze(1) for net in self._nets()]).mean(0)
            goal = (z * self.moments[1] + self.moments[0]).clamp(*self.shown_range)
        return goal.numpy().astype(np.float64)


class CalibratedPolicy:
    """``policy`` shown the calibrated goal (see the module); ``reset()`` at each episode."""

    def __init__(
        self, policy: Callable[[np.ndarray], np.ndarray], calibrator: GoalCalibrator
    ) -> None:
        self.policy, self.calibrator = policy, calibrator
        self._index = calibrator.goal_index.numpy()
        self._shown: float | None = None

    def reset(self) -> None:
        self._shown = None
        if hasattr(self.policy, "reset"):
            self.policy.reset()

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.array(obs, np.float32)
        if self._shown is None:  # the episode's first observation: its goal is the wanted one
            wanted = float(obs[self._index[-1]])
            self._shown = float(self.calibrator.shown_goal(obs, wanted)[0])
        obs[self._index] = self._shown
        return self.policy(obs)
