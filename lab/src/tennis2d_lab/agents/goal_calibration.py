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

Two calibrators fit the same inverse. :class:`GoalCalibrator` (``model: "mlp"``, the config's
default, so that files saved before the GP still match) is the MLP above.
:class:`GaussianProcessCalibrator` (``model: "gp"``) is a Gaussian process on the same inputs,
stripped of the entries that do not vary and of exact copies (a reset's
stacked frames), of the *correction* ``shown − achieved``: a Matérn-5/2 kernel with one length
scale per input and a white-noise term, fitted by the marginal likelihood (scikit-learn's
optimiser), its prior the policy's own aim (no correction) where it has seen no episode. A few
hundred episodes of a low-dimensional start are where a GP is at its best: on a 700-episode
Serve policy's plain play (290 episodes fitted, 676 held out) the MLP's held-out error of the
shown goal was 0.028 (median; 0.100 at the 90th percentile), five MLPs' 0.027 (0.096), the
GP's 0.022 (0.070) (``lab/scripts/calibrator_probe.py``).

It knows nothing of the task: the goal's observation entries and the episodes' first
observations, achieved and shown goals are all it is given. It needs ``reset()`` at every
episode's start (:func:`tennis2d.episodes.play` calls it), and it changes only what the policy
is shown, never what the environment pays for.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

__all__ = [
    "MIN_EPISODES",
    "CalibratedPolicy",
    "GaussianProcessCalibrator",
    "GoalCalibrationConfig",
    "GoalCalibrator",
    "make_calibrator",
    "varying_columns",
]

MIN_EPISODES = 32  # achieved-goal episodes below which no calibrator is fitted
MODELS = ("mlp", "gp")
# A GP's fit is cubic in its episodes: beyond this many it fits a random subset of them (the
# whole calibration phase on 1,000 Serve episodes, play and fit, takes 23-50 s on one core;
# results/goal-calibration/gp/*/result.json, calibration.seconds).
GP_MAX_EPISODES = 2000


@dataclass(frozen=True)
class GoalCalibrationConfig:
    """The calibration phase's settings (run config key ``goal_calibration``)."""

    episodes: int = 1000  # episodes the best policy plays to fit it (counted in the result)
    hidden: tuple[int, ...] = (256, 256)
    fit_steps: int = 3000  # Adam steps, batches of 256, learning rate 1e-3
    held_out: float = 0.1  # share of the episodes kept out of the fit to report its error
    # MLPs fitted alike from other initial weights and batches; the shown goal is their mean
    ensemble: int = 1
    model: str = "mlp"  # or "gp": a Gaussian process (hidden, fit_steps, ensemble unused)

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
        if self.model not in MODELS:
            raise ValueError(f"unknown goal_calibration model {self.model!r}; known: {MODELS}")
        if self.model == "gp" and int(self.ensemble) != 1:
            raise ValueError(
                "a gp calibrator is one model: its fit is deterministic, so an "
                "ensemble of them would be copies (ensemble must be 1; ensembles are of MLPs, "
                "model 'mlp')"
            )


def varying_columns(x: np.ndarray) -> list[int]:
    """The columns of ``x`` (rows: episodes) that vary, each once: a reset repeats its
    observation in every stacked frame, so most of a first observation's entries are copies."""
    varies = np.asarray(x).std(0) > 1e-6
    return [
        j
        for j in range(x.shape[1])
        if varies[j] and not any(np.array_equal(x[:, j], x[:, i]) for i in range(j) if varies[i])
    ]


def _checked(
    first_obs: np.ndarray, achieved: np.ndarray, shown: np.ndarray, obs_dim: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fitting data as arrays, or ValueError: enough episodes, one goal each, all finite."""
    first_obs = np.asarray(first_obs, np.float32).reshape(-1, obs_dim)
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
    return first_obs, achieved, shown


def _check_goal_indices(goal_indices: Sequence[int], obs_dim: int) -> None:
    if not goal_indices or min(goal_indices) < 0 or max(goal_indices) >= obs_dim:
        raise ValueError(f"goal indices {list(goal_indices)} outside an observation of {obs_dim}")


def _split(n: int, held_out: float, generator: torch.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Fitting and held-out rows: a random ``held_out`` share kept out."""
    order = torch.randperm(n, generator=generator).numpy()
    n_out = round(held_out * n)
    return order[n_out:], order[:n_out]


def _held_out_figures(
    calibrator: GoalCalibrator | GaussianProcessCalibrator,
    first_obs: np.ndarray,
    achieved: np.ndarray,
    shown: np.ndarray,
    fitted: int,
) -> dict[str, float]:
    figures = {"fitted_episodes": float(fitted)}
    if len(first_obs):
        predicted = calibrator.shown_goal(first_obs, achieved)
        figures["held_out_median_error"] = float(np.median(np.abs(predicted - shown)))
        figures["policy_median_error"] = float(np.median(np.abs(achieved - shown)))
    return figures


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
        _check_goal_indices(goal_indices, obs_dim)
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
        first_obs, achieved, shown = _checked(first_obs, achieved, shown, self.obs_dim)
        fit_rows, out_rows = _split(len(first_obs), self.config.held_out, generator)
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
        return _held_out_figures(
            self, first_obs[out_rows], achieved[out_rows], shown[out_rows], len(fit_rows)
        )

    def shown_goal(self, first_obs: np.ndarray, wanted: np.ndarray | float) -> np.ndarray:
        """The goal to show for ``wanted`` from ``first_obs`` (batched or one), within the
        range of goals shown while fitting."""
        with torch.no_grad():
            x = self._inputs(first_obs, np.atleast_1d(wanted))
            z = torch.stack([net(x).squeeze(1) for net in self._nets()]).mean(0)
            goal = (z * self.moments[1] + self.moments[0]).clamp(*self.shown_range)
        return goal.numpy().astype(np.float64)


class GaussianProcessCalibrator:
    """The same inverse as :class:`GoalCalibrator`, a Gaussian process of the correction
    ``shown − achieved`` (see the module). Its fit is deterministic given the data, ``seed``
    (the optimiser's restarts) and the generator (the held-out split, and the subset fitted
    beyond :data:`GP_MAX_EPISODES`). Its state is tensors (``state_dict``), so its file loads
    with ``weights_only``; the prediction is its own, scikit-learn is needed only to fit."""

    _KEYS = ("goal_index", "columns", "input_mean", "input_std", "inputs", "alpha",
             "length_scale", "amplitude", "noise", "correction_moments", "shown_range")  # fmt: skip

    def __init__(
        self,
        obs_dim: int,
        goal_indices: Sequence[int],
        config: GoalCalibrationConfig,
        seed: int = 0,
    ) -> None:
        _check_goal_indices(goal_indices, obs_dim)
        self.obs_dim, self.config, self.seed = obs_dim, config, int(seed)
        self.goal_index = torch.as_tensor(list(goal_indices), dtype=torch.long)
        self._state: dict[str, torch.Tensor] | None = None

    def _inputs(self, first_obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        x = np.array(first_obs, np.float64).reshape(-1, self.obs_dim)
        x[:, self.goal_index.numpy()] = np.asarray(goal, np.float64).reshape(-1, 1)
        return x

    def fit(
        self,
        first_obs: np.ndarray,
        achieved: np.ndarray,
        shown: np.ndarray,
        generator: torch.Generator,
    ) -> dict[str, float]:
        """As :meth:`GoalCalibrator.fit`."""
        import warnings

        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

        first_obs, achieved, shown = _checked(first_obs, achieved, shown, self.obs_dim)
        fit_rows, out_rows = _split(len(first_obs), self.config.held_out, generator)
        if len(fit_rows) > GP_MAX_EPISODES:
            keep = torch.randperm(len(fit_rows), generator=generator)[:GP_MAX_EPISODES]
            fit_rows = fit_rows[keep.numpy()]
        fit_rows = np.sort(fit_rows)  # the fitted episodes in their order of play
        x = self._inputs(first_obs[fit_rows], achieved[fit_rows])
        columns = varying_columns(x)
        if not columns:
            raise ValueError(
                "no entry of the first observations or achieved goals varies: a GP "
                "has nothing to fit a correction on"
            )
        x = x[:, columns]
        mean, std = x.mean(0), x.std(0)
        z = (x - mean) / std
        correction = shown[fit_rows] - achieved[fit_rows]
        moments = np.array([correction.mean(), max(correction.std(), 1e-9)])
        y = (correction - moments[0]) / moments[1]
        kernel = (ConstantKernel(1.0, (1e-3, 1e3))
                  * Matern(np.ones(len(columns)), (1e-2, 1e3), nu=2.5)
                  + WhiteKernel(0.1, (1e-6, 1e1)))  # fmt: skip
        gp = GaussianProcessRegressor(kernel, n_restarts_optimizer=2, random_state=self.seed)
        with warnings.catch_warnings():  # a bound reached is a fit, not a failure
            warnings.simplefilter("ignore", ConvergenceWarning)
            gp.fit(z, y)
        self._state = self._fitted_state(gp, columns, mean, std, z, moments, shown[fit_rows])
        return _held_out_figures(
            self, first_obs[out_rows], achieved[out_rows], shown[out_rows], len(fit_rows)
        )

    def _fitted_state(
        self, gp: Any, columns: list[int], mean: np.ndarray, std: np.ndarray, z: np.ndarray,
        moments: np.ndarray, shown: np.ndarray,
    ) -> dict[str, torch.Tensor]:  # fmt: skip
        """What the fitted GP predicts with: its inputs, weights and kernel, as tensors."""
        fitted = gp.kernel_.get_params()
        return {
            "goal_index": self.goal_index.clone(),
            "columns": torch.as_tensor(columns, dtype=torch.long),
            "input_mean": torch.as_tensor(mean),
            "input_std": torch.as_tensor(std),
            "inputs": torch.as_tensor(z),
            "alpha": torch.as_tensor(np.asarray(gp.alpha_, np.float64).reshape(-1)),
            "length_scale": torch.as_tensor(
                np.atleast_1d(fitted["k1__k2__length_scale"]).astype(np.float64)
            ),
            "amplitude": torch.tensor(float(fitted["k1__k1__constant_value"]), dtype=torch.float64),
            "noise": torch.tensor(float(fitted["k2__noise_level"]), dtype=torch.float64),
            "correction_moments": torch.as_tensor(moments),
            "shown_range": torch.tensor([shown.min(), shown.max()], dtype=torch.float64),
        }

    def shown_goal(self, first_obs: np.ndarray, wanted: np.ndarray | float) -> np.ndarray:
        """The goal to show for ``wanted`` from ``first_obs`` (batched or one), within the
        range of goals shown while fitting: the wanted goal plus the GP's mean correction."""
        if self._state is None:
            raise RuntimeError("the calibrator has not been fitted (fit) or loaded")
        s = {k: v.numpy() for k, v in self._state.items()}
        wanted = np.atleast_1d(np.asarray(wanted, np.float64))
        x = self._inputs(first_obs, wanted)[:, s["columns"]]
        z = (x - s["input_mean"]) / s["input_std"]
        # Matérn 5/2 between the new inputs and the fitted ones, scaled per input
        diff = (z[:, None, :] - s["inputs"][None, :, :]) / s["length_scale"]
        r = np.sqrt(5.0) * np.sqrt((diff**2).sum(-1))
        k = s["amplitude"] * (1.0 + r + r**2 / 3.0) * np.exp(-r)
        correction = (k @ s["alpha"]) * s["correction_moments"][1] + s["correction_moments"][0]
        wanted = np.broadcast_to(wanted, correction.shape)
        return np.clip(wanted + correction, *s["shown_range"]).astype(np.float64)

    def state_dict(self) -> dict[str, torch.Tensor]:
        if self._state is None:
            raise RuntimeError("the calibrator has not been fitted (fit) or loaded")
        return dict(self._state)

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        """A saved state, checked: RuntimeError where its keys or shapes are not a GP
        calibrator's of this observation and goal."""
        missing = set(self._KEYS) - set(state)
        if missing or set(state) - set(self._KEYS):
            raise RuntimeError(f"not a gp calibrator's state (keys {sorted(state)})")
        s = {k: torch.as_tensor(state[k]) for k in self._KEYS}
        d, n = len(s["columns"]), len(s["alpha"])
        columns = s["columns"].tolist()
        columns_ok = d >= 1 and all(0 <= j < self.obs_dim for j in columns)
        shapes_ok = (s["inputs"].shape == (n, d) and all(s[k].shape == (d,) for k in
                     ("input_mean", "input_std", "length_scale"))
                     and s["amplitude"].shape == s["noise"].shape == ()
                     and s["correction_moments"].shape == (2,)
                     and s["shown_range"].shape == (2,))  # fmt: skip
        if not (columns_ok and shapes_ok and torch.equal(s["goal_index"], self.goal_index)):
            raise RuntimeError("the gp calibrator's state does not fit this observation and goal")
        floats = [s[k] for k in self._KEYS if k not in ("goal_index", "columns")]
        if not all(torch.isfinite(t).all() for t in floats):
            raise RuntimeError("the gp calibrator's state is not finite")
        if not all(bool((s[k] > 0).all()) for k in ("input_std", "length_scale", "amplitude")):
            raise RuntimeError("the gp calibrator's scales must be positive")
        self._state = {k: v.to(torch.float64) if v.is_floating_point() else v
                       for k, v in s.items()}  # fmt: skip


def make_calibrator(
    obs_dim: int, goal_indices: Sequence[int], config: GoalCalibrationConfig, seed: int = 0
) -> GoalCalibrator | GaussianProcessCalibrator:
    """The calibrator ``config.model`` names, unfitted."""
    cls = GaussianProcessCalibrator if config.model == "gp" else GoalCalibrator
    return cls(obs_dim, goal_indices, config, seed)


class CalibratedPolicy:
    """``policy`` shown the calibrated goal (see the module); ``reset()`` at each episode."""

    def __init__(
        self,
        policy: Callable[[np.ndarray], np.ndarray],
        calibrator: GoalCalibrator | GaussianProcessCalibrator,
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
