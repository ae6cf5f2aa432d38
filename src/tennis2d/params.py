"""Physical-parameter sets (thesis §6.5) and the schedules that shift them (§7.2.1).

A *physical parameter* in the thesis is the pair (ball mass, wind force). The named sets place
those pairs around the nominal ball (``PhysicalParams()``: 0.057 kg, no wind):

=============== ===== ======================================================================
set             size  contents
=============== ===== ======================================================================
nominal          1    the nominal mass, no wind (chapters 4-5 train and test here)
training        25    masses ×{0.7, 0.85, 1, 1.15, 1.3} × winds {-4, -2, 0, 2, 4}
interpolation    4    masses ×{0.925, 1.075} × winds {-1, +1}: inside the training grid
extrapolation   16    masses ×{0.5, 0.6, 1.5, 1.7} × winds {-8, -6, 6, 8}: outside it
=============== ===== ======================================================================

Winds are forces in kg·px/s² (a wind of 4 pushes the nominal ball at 70 px/s², 7 % of g).

A *schedule* decides the parameters in force: :class:`Fixed`, :class:`EpisodeDraw` (a new draw
from a set or from ranges at every reset) and :class:`WindGusts` (a new wind every N control
steps inside an episode, the rally's out-of-distribution setting). Schedules draw from the
environment's own ``np_random``, so seeding ``reset`` seeds them too.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tennis2d.physics import PhysicalParams

__all__ = [
    "NAMED_SETS",
    "EpisodeDraw",
    "Fixed",
    "Schedule",
    "WindGusts",
    "make_schedule",
    "param_set",
]

NOMINAL = PhysicalParams()
_M = NOMINAL.ball_mass


def _grid(mass_factors: Sequence[float], winds: Sequence[float]) -> tuple[PhysicalParams, ...]:
    return tuple(
        NOMINAL.replace(ball_mass=round(_M * f, 6), wind=float(w))
        for f, w in itertools.product(mass_factors, winds)
    )


NAMED_SETS: dict[str, tuple[PhysicalParams, ...]] = {
    "nominal": (NOMINAL,),
    "training": _grid((0.7, 0.85, 1.0, 1.15, 1.3), (-4.0, -2.0, 0.0, 2.0, 4.0)),
    "interpolation": _grid((0.925, 1.075), (-1.0, 1.0)),
    "extrapolation": _grid((0.5, 0.6, 1.5, 1.7), (-8.0, -6.0, 6.0, 8.0)),
}


def param_set(name: str) -> tuple[PhysicalParams, ...]:
    """The named parameter set ``name`` (see the module docstring)."""
    try:
        return NAMED_SETS[name]
    except KeyError:
        raise ValueError(f"unknown parameter set {name!r}; known: {sorted(NAMED_SETS)}") from None


class Schedule:
    """Decides the physical parameters: at reset and after each control step."""

    within_episodes = False  # True when after_step may change parameters (environments ask)

    def reset(self, rng: np.random.Generator) -> PhysicalParams:
        raise NotImplementedError

    def after_step(
        self, step: int, current: PhysicalParams, rng: np.random.Generator
    ) -> PhysicalParams | None:
        """New parameters to apply after control step ``step`` (1-based), or None to keep."""
        return None


@dataclass(frozen=True)
class Fixed(Schedule):
    """The same parameters in every episode."""

    params: PhysicalParams = NOMINAL

    def reset(self, rng: np.random.Generator) -> PhysicalParams:
        return self.params


def _check_ranges(ranges: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    out = {}
    for name, bounds in ranges.items():
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise ValueError(
                f"range for {name!r} must be a pair (low, high), got {bounds!r}"
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise ValueError(f"range for {name!r} must be finite with low <= high, got {bounds}")
        NOMINAL.replace(**{name: lo})  # validates the name and the endpoints
        NOMINAL.replace(**{name: hi})
        out[name] = (lo, hi)
    return out


class EpisodeDraw(Schedule):
    """A new draw at every reset: uniformly from a set of parameters, or from ranges.

    ``EpisodeDraw("extrapolation")`` draws one of the 16 extrapolation parameters per episode;
    ``EpisodeDraw(ranges={"ball_mass": (0.03, 0.1), "wind": (-8, 8)})`` draws each named field
    uniformly from its range, the others staying at ``base``.
    """

    def __init__(
        self,
        params: str | Sequence[PhysicalParams] | None = None,
        ranges: dict[str, tuple[float, float]] | None = None,
        base: PhysicalParams = NOMINAL,
    ) -> None:
        if (params is None) == (ranges is None):
            raise ValueError("EpisodeDraw needs exactly one of a parameter set or ranges")
        self.name = params if isinstance(params, str) else None
        self.choices = (
            param_set(params)
            if isinstance(params, str)
            else (tuple(params) if params is not None else None)
        )
        if self.choices is not None and not self.choices:
            raise ValueError("EpisodeDraw needs a non-empty parameter set")
        self.ranges = _check_ranges(ranges) if ranges is not None else None
        self.base = base

    def reset(self, rng: np.random.Generator) -> PhysicalParams:
        if self.choices is not None:
            return self.choices[int(rng.integers(len(self.choices)))]
        assert self.ranges is not None
        return self.base.replace(
            **{k: float(rng.uniform(lo, hi)) for k, (lo, hi) in self.ranges.items()}
        )


class WindGusts(Schedule):
    """The wind re-drawn every ``every`` control steps inside an episode; the mass kept.

    The winds are drawn uniformly from ``winds`` (a set name, whose distinct winds are used,
    a sequence of values, or a ``(low, high)`` range given as ``wind_range``). The first wind
    is drawn at reset; ``base`` gives every other parameter.
    """

    within_episodes = True

    def __init__(
        self,
        winds: str | Sequence[float] | None = "extrapolation",
        every: int = 100,
        base: PhysicalParams = NOMINAL,
        wind_range: tuple[float, float] | None = None,
    ) -> None:
        if int(every) != every or every < 1:
            raise ValueError(f"every must be a positive integer, got {every!r}")
        self.every = int(every)
        self.base = base
        if wind_range is not None:
            self.wind_range = _check_ranges({"wind": wind_range})["wind"]
            self.winds = None
        else:
            if isinstance(winds, str):
                values = sorted({p.wind for p in param_set(winds)})
            else:
                values = [float(w) for w in (winds or ())]
            if not values:
                raise ValueError("WindGusts needs at least one wind")
            for w in values:
                base.replace(wind=w)
            self.winds, self.wind_range = tuple(values), None

    def _draw(self, rng: np.random.Generator) -> PhysicalParams:
        if self.winds is not None:
            return self.base.replace(wind=self.winds[int(rng.integers(len(self.winds)))])
        lo, hi = self.wind_range
        return self.base.replace(wind=float(rng.uniform(lo, hi)))

    def reset(self, rng: np.random.Generator) -> PhysicalParams:
        return self._draw(rng)

    def after_step(
        self, step: int, current: PhysicalParams, rng: np.random.Generator
    ) -> PhysicalParams | None:
        return self._draw(rng) if step % self.every == 0 else None


def make_schedule(spec: Any) -> Schedule:
    """Turn the ``dynamics=`` option of the environments into a :class:`Schedule`.

    Accepted: ``None`` (nominal), a :class:`Schedule`, a :class:`PhysicalParams`, a mapping of
    parameter fields (fixed), a set name (``"nominal"`` fixed, other names drawn per episode),
    or ``"gusts"`` / ``"gusts:<set>"`` (wind re-drawn every 100 steps from the set's winds).
    """
    if spec is None:
        return Fixed()
    if isinstance(spec, Schedule):
        return spec
    if isinstance(spec, PhysicalParams):
        return Fixed(spec)
    if isinstance(spec, dict):
        return Fixed(PhysicalParams.from_dict(spec))
    if isinstance(spec, str):
        if spec == "nominal":
            return Fixed()
        if spec == "gusts" or spec.startswith("gusts:"):
            return WindGusts(spec.partition(":")[2] or "extrapolation")
        if spec in NAMED_SETS:
            return EpisodeDraw(spec)
        raise ValueError(
            f"unknown dynamics {spec!r}; use one of {sorted(NAMED_SETS)}, 'gusts[:SET]', a dict "
            "of parameters, a PhysicalParams or a Schedule"
        )
    raise ValueError(f"dynamics must be a name, dict, PhysicalParams or Schedule, got {spec!r}")
