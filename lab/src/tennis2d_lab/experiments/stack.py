"""The one environment factory: the stack a run's agent plays in, and its predictor.

Training, periodic and final evaluation, ``tennis2d evaluate`` / ``record`` / ``watch`` and the
reports all build their environments with :func:`make_env`, from the run's
:class:`~tennis2d_lab.experiments.config.RunConfig`:

* single tasks: :class:`~tennis2d.envs.single.Tennis2DEnv` (its dynamics schedule inside)
  → time limit → planning style → frame stack (→ DynARL augmentation);
* the rally: :class:`~tennis2d.envs.rally.RallyEnv` → frame stack (→ augmentation) (→ one
  swing per return, :class:`~tennis2d.envs.swing.RallySwings`, for style ``swing``).

* the thesis preset: :class:`~tennis2d.envs.thesis.ThesisEnv` → its frame stack (which opens
  each episode with the author's zero decisions).

DynARL's predictor is the true dynamics (bound to each environment's own physics, built here)
or a learnt model (:func:`make_predictor`, once per run: its training and evaluation
environments share it, and a fine-tuned one is checkpointed with the agents).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym

from tennis2d.envs.rally import RallyEnv
from tennis2d.envs.single import MAX_EPISODE_STEPS, Tennis2DEnv
from tennis2d.envs.swing import RallySwings
from tennis2d.envs.thesis import ThesisEnv, ThesisFrameStack
from tennis2d.envs.wrappers import (
    DynamicsAugment,
    FrameStack,
    PlanningStyle,
    RallyDynamicsAugment,
    RallyFrameStack,
)
from tennis2d_lab.experiments.config import RunConfig, model_path

__all__ = ["make_env", "make_predictor", "make_task_env"]


def make_predictor(cfg: RunConfig) -> Any:
    """The run's learnt predictor (one object for its training and evaluation environments),
    or None: no DynARL, or the true dynamics (bound to each environment's own physics)."""
    aug = cfg.augment
    if aug is None or not aug.learnt:
        return None
    from tennis2d_lab.dynamics.model_training import load_model
    from tennis2d_lab.dynamics.online import FinetunedPredictor
    from tennis2d_lab.dynamics.predictors import LearntPredictor

    model = load_model(model_path(aug.predictor))
    if not aug.finetune:
        return LearntPredictor(model)
    options = aug.finetune if isinstance(aug.finetune, dict) else {}
    variant = "dm" if aug.predictor == "dm" else "l2cdm"
    return FinetunedPredictor(
        model, **{"variant": variant, "seed": cfg.seeds.finetuned_predictor, **options}
    )


def make_task_env(cfg: RunConfig, dynamics: Any = "train", render_mode: str | None = None) -> Any:
    """The bare task environment of ``cfg`` (no wrapper); ``dynamics="train"``: the run's."""
    dyn = cfg.dynamics if dynamics == "train" else dynamics
    if cfg.preset == "thesis":
        options = dict(cfg.env_options or {})
        if "target_range" in options:
            options["target_range"] = tuple(options["target_range"])
        return ThesisEnv(cfg.task, reward=cfg.reward, dynamics=dyn, render_mode=render_mode,
                         **options)  # fmt: skip
    if cfg.rally:
        return RallyEnv(
            reward=cfg.reward, dynamics=dyn, render_mode=render_mode, max_cycles=cfg.max_cycles,
            mirror=cfg.mirror, court=cfg.court_config(),
        )  # fmt: skip
    return Tennis2DEnv(
        cfg.task, reward=cfg.reward, dynamics=dyn, render_mode=render_mode,
        distance_scale=cfg.distance_scale, court=cfg.court_config(),
    )  # fmt: skip


def _augment(env: Any, cfg: RunConfig, predictor: Any, learn: bool) -> Any:
    aug = cfg.augment
    if aug is None:
        return env
    if predictor is None:
        from tennis2d_lab.dynamics.predictors import TruePredictor

        base = env.unwrapped
        predictor = TruePredictor(lambda: base.physics.params, base.court)
    wrapper = RallyDynamicsAugment if cfg.rally else DynamicsAugment
    return wrapper(env, predictor, aug.k, learn=learn)


def make_env(
    cfg: RunConfig,
    dynamics: Any = "train",
    render_mode: str | None = None,
    predictor: Any = None,
    learn: bool = False,
    inner: Callable[[Any], Any] | None = None,
) -> Any:
    """The environment stack the agent of ``cfg`` sees (see the module docstring).

    ``dynamics``: ``"train"`` (the run's) or another schedule spec; ``predictor``: the run's
    learnt one (default: a fresh one from the config); ``learn``: let it fine-tune; ``inner``:
    a wrapper put right around the task env (e.g. a recorder of the ball's flight).
    """
    if predictor is None:
        predictor = make_predictor(cfg)
    env = make_task_env(cfg, dynamics, render_mode)
    if inner is not None:
        env = inner(env)
    if cfg.preset == "thesis":  # the author's learner's view: its own stack, its own end
        return ThesisFrameStack(env, cfg.frame_stack)
    if cfg.rally:
        env = _augment(RallyFrameStack(env, cfg.frame_stack), cfg, predictor, learn)
        return RallySwings(env) if cfg.style == "swing" else env
    env = gym.wrappers.TimeLimit(env, MAX_EPISODE_STEPS)
    env = PlanningStyle(env, cfg.style)
    return _augment(FrameStack(env, cfg.frame_stack), cfg, predictor, learn)
