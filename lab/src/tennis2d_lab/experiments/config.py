"""The run configuration: one typed, validated schema for the CLI, the table specs and the files.

A run is written down as a flat JSON object (a table spec's row, ``tennis2d train``'s flags,
``run.json``, the ``config`` of ``result.json``); :meth:`RunConfig.from_dict` reads one — the
defaults filled in, every value checked, unknown keys refused with the known ones listed — and
:meth:`RunConfig.to_dict` writes it back, exactly as read plus the defaults, so a finished run's
files and checkpoints keep matching their config. In code a run is a :class:`RunConfig`:

==================== ======================================================================
part                 fields
==================== ======================================================================
:class:`RunConfig`   what is trained where: task, algorithm, reward, dynamics, seed, ...
``agent``            overrides of the algorithm's own config dataclass (``DDPGConfig``, ...)
:class:`Augment`     DynARL (chapter 7): the predictor, ``k`` predicted states, fine-tuning
:class:`Evaluation`  the periodic evaluations, the best-model rule and the final evaluations
==================== ======================================================================

JSON keys of the evaluation: ``eval_every``, ``eval_episodes``, ``select_by``,
``final_eval_episodes``, ``evaluations`` (name → dynamics of each final evaluation),
``final_eval_seed`` (the reset seed of the final evaluation's first episode; 0, the default,
the protocol's episodes).

Keys of options that were measured and removed (docs/ARCHIVED.md) are read only at the value
that meant "off" (``ARCHIVED_KEYS``), so a run written before keeps its identity; a config that
used one is refused, naming it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from tennis2d.envs.rally import MAX_CYCLES
from tennis2d.envs.thesis import thesis_params_schedule
from tennis2d.envs.wrappers import STYLES
from tennis2d.physics import CourtConfig
from tennis2d.tasks import TASK_NAMES
from tennis2d.thesis_tasks import THESIS_REWARDS, THESIS_TASKS
from tennis2d.validation import field_docs, field_names, refuse_unknown
from tennis2d_lab.agents import ALGOS
from tennis2d_lab.agents.base import config_from_dict
from tennis2d_lab.agents.goal_calibration import GoalCalibrationConfig
from tennis2d_lab.agents.relabel import parse_strategy
from tennis2d_lab.experiments.seeds import RunSeeds, run_seeds

__all__ = [
    "ARCHIVED_KEYS", "ENV_VERSION", "PRETRAINED", "SELECT_BY", "Augment", "Evaluation", "RunConfig",
]  # fmt: skip

# The environments' rules version (the ``-v1`` of the Gymnasium ids). The table specs put it in
# every run's config, so the runner sets aside runs made under other rules instead of mixing
# them into a report.
ENV_VERSION = 1
SELECT_BY = ("AR", "SR", "average_hits")
PRETRAINED = Path(__file__).resolve().parents[1] / "pretrained"


# What a kind of run changes in its algorithm's defaults, unless its ``agent`` sets the key:
# the thesis's rally soft update (tau 0.001, §4.3.2); a single-step style acts once per
# episode, so it warms up for 40 episodes as 1,000 steps are in full-episode play.
AGENT_DEFAULTS_BY_KIND: dict[str, dict[str, Any]] = {
    "rally": {"tau": 0.001},
    "single_step": {"random_steps": 40},
}
SINGLE_STEP_STYLES = ("sfe", "she")
THESIS_ENV_OPTIONS = ("short_episodes", "target_range", "reward_form")  # ThesisEnv's knobs


def _positive_int(value: Any, key: str) -> None:
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    if not is_number or not math.isfinite(value) or int(value) != value or value < 1:
        raise ValueError(f"run config {key!r} must be a positive integer, got {value!r}")


def model_path(name: str) -> Path:
    """The file of a dynamics model: ``dm`` / ``l2cdm`` (shipped) or a path."""
    path = PRETRAINED / f"{name}.pt" if name in ("dm", "l2cdm") else Path(name)
    if not path.exists():
        raise ValueError(f"no dynamics model {name!r} (looked for {path}); use dm, l2cdm or a file")
    return path


@dataclass(frozen=True)
class Augment:
    """DynARL's augmentation: ``k`` predicted ball states appended to the observation."""

    predictor: str  # "true" (the physics itself), "dm", "l2cdm" or a model file
    k: int = 4
    finetune: bool | dict[str, Any] = False  # True or FinetunedPredictor options

    @classmethod
    def from_dict(cls, values: Any) -> Augment:
        if not isinstance(values, dict) or "predictor" not in values:
            raise ValueError("run config 'augment' must be a dict with a 'predictor'")
        refuse_unknown(values, ("predictor", "k", "finetune"), "augment key(s)")
        aug = cls(**values)
        if aug.predictor == "true" and aug.finetune:
            raise ValueError("the true dynamics cannot be fine-tuned; use a learnt predictor")
        if aug.predictor != "true":
            model_path(aug.predictor)  # a missing model fails now, not mid-sweep
        return aug

    @property
    def learnt(self) -> bool:
        return self.predictor != "true"

    def to_dict(self) -> dict[str, Any]:
        return {"predictor": self.predictor, "k": self.k, "finetune": self.finetune}


@dataclass(frozen=True)
class Evaluation:
    """Periodic evaluations (every ``every`` episodes, ``episodes`` each, from seed 10**6),
    the best-model rule (``select_by``) and the final evaluations of the best model
    (``final_episodes`` from seed 0, under each named dynamics of ``dynamics``)."""

    every: int = 50  # training episodes between periodic evaluations (0: only at the end)
    episodes: int = 50  # episodes per periodic evaluation
    select_by: str | None = None  # AR | SR (ties by AR) | average_hits; None: the task's default
    final_episodes: int = 1000  # episodes the kept model's final evaluations play
    # name -> the dynamics of each final evaluation (None: the training dynamics)
    dynamics: dict[str, Any] = field(default_factory=lambda: {"in": None})
    # The reset seed of the final evaluation's first episode (then +1, +2, ...). 0: the
    # protocol's evaluation episodes, which are reported. A study that chooses settings
    # scores them on a range of its own (e.g. 3·10**6), so the reported episodes stay unseen.
    final_seed: int = 0
    # Each periodic evaluation on episodes of its own (the thesis author's validation draws
    # fresh ones each time, main_rl.py l. 342, 377-396), not the same ``episodes`` every time.
    fresh: bool = False


_JSON_OF_EVALUATION = {
    "eval_every": "every",
    "eval_episodes": "episodes",
    "select_by": "select_by",
    "final_eval_episodes": "final_episodes",
    "evaluations": "dynamics",
    "final_eval_seed": "final_seed",
    "eval_fresh": "fresh",
}
# Evaluation keys added after v1, written only when they differ from these defaults.
_EVALUATION_OMITTED_WHEN_DEFAULT: dict[str, Any] = {"final_eval_seed": 0, "eval_fresh": False}
# Keys of archived options (docs/ARCHIVED.md) with their "off" values.
ARCHIVED_KEYS: dict[str, Any] = {
    "action_repeat": 1, "release_end": False, "decisive_search": None, "confirm_eval_episodes": 0,
}  # fmt: skip


# Keys added after v1, written only when they differ from these defaults, so that the configs
# (and checkpoints) of earlier runs still match.
_OMITTED_WHEN_DEFAULT: dict[str, Any] = {
    "mirror": False, "self_play": False, "goal_calibration": None, "court": None, "preset": None,
    "env_options": None,
}  # fmt: skip
# The rally's styles: every control step (the thesis's), or one swing per return (beyond it,
# tennis2d.envs.swing).
RALLY_STYLES = {"fe": "Full-Episode", "swing": "One swing per return"}
# The single-agent tasks' styles: the thesis's four.
TASK_STYLES = STYLES


@dataclass(frozen=True)
class RunConfig:
    """One RL training run (see the module docstring); build it with :meth:`from_dict`."""

    task: str = "counter"  # serve | counter | smash | rally
    algo: str = "ddpg"  # ddpg | td3 | sac
    env_version: int = ENV_VERSION  # the rules version (the -v1 of the Gymnasium ids)
    reward: str | None = None  # None: rbf for the single tasks, counter_hit for the rally
    distance_scale: float = 400.0  # px: d = |x_target - x_drop| / distance_scale (single tasks)
    style: str = "fe"  # planning style (chapter 5)
    dynamics: Any = None  # training dynamics (a tennis2d.params.make_schedule spec)
    episodes: int = 1000  # training episodes (the thesis: 1,000 single-agent, 2,000 rally)
    seed: int = 0  # the run's seed: every other seed derives from it (``seeds``)
    frame_stack: int = 4  # observations stacked (the thesis: 4)
    max_cycles: int = MAX_CYCLES  # rally only
    checkpoint_every: int = 25  # training episodes between checkpoints (a killed run resumes)
    relabel: str | None = None  # target relabeling: None, "final" or "future:K" (single tasks)
    # The rally only, beyond the thesis: player_1 in its reflected frame; one shared learner.
    mirror: bool = False
    self_play: bool = False  # the rally: one learner plays both sides (implies mirror)
    # Single tasks in a step-by-step style (fe, he), beyond the thesis: after training, fit the
    # target to show the policy so that it lands on the one wanted, and play with it
    # (tennis2d_lab.experiments.calibration; GoalCalibrationConfig's keys).
    goal_calibration: dict[str, Any] | None = None
    # The algorithm's config overrides; a rally or single-step run starts from
    # AGENT_DEFAULTS_BY_KIND (the rally's tau 0.001, single-step's random_steps 40).
    agent: dict[str, Any] = field(default_factory=dict)
    # Overrides of the scene's constants (tennis2d.physics.CourtConfig's fields: the racket's
    # limits, the control rate, ...), which the thesis does not publish. None: the defaults.
    court: dict[str, Any] | None = None
    augment: Augment | None = None  # DynARL: {"predictor": true|dm|l2cdm|FILE, "k", "finetune"}
    # The environment's system: None (-v1, ours) or "thesis" (the author's, tennis2d.envs.thesis:
    # its world, rules, rewards and episode end; its frame stack opens with zero decisions).
    preset: str | None = None
    # The thesis preset's ablation knobs (ThesisEnv: short_episodes, target_range, reward_form),
    # each putting one detail of -v1 into the author's system. None: none.
    env_options: dict[str, Any] | None = None
    evaluation: Evaluation = field(default_factory=Evaluation)

    @property
    def seeds(self) -> RunSeeds:
        """Every seed of this run (:func:`tennis2d_lab.experiments.seeds.run_seeds`)."""
        return run_seeds(self.seed, self.evaluation.final_seed)

    def __post_init__(self) -> None:
        # The defaults that depend on the task, then the checks: a RunConfig is always valid.
        if self.task not in TASK_NAMES:
            raise ValueError(f"unknown task {self.task!r}; known: {list(TASK_NAMES)}")
        if self.reward is None:
            object.__setattr__(self, "reward", "counter_hit" if self.rally else "rbf")
        if self.evaluation.select_by is None:
            rule = "average_hits" if self.rally else "AR"
            object.__setattr__(self, "evaluation", replace(self.evaluation, select_by=rule))
        if self.self_play:  # one policy for both sides needs both to see the same frame
            object.__setattr__(self, "mirror", True)
        if isinstance(self.augment, dict):
            object.__setattr__(self, "augment", Augment.from_dict(self.augment))
        object.__setattr__(self, "agent", self._agent_defaults())
        self.validate()

    @property
    def rally(self) -> bool:
        return self.task == "rally"

    # -- JSON -------------------------------------------------------------------------------
    @classmethod
    def keys(cls) -> list[str]:
        """The JSON keys of a run config."""
        top = [k for k in cls.__dataclass_fields__ if k != "evaluation"]
        return sorted([*top, *_JSON_OF_EVALUATION])

    @classmethod
    def documented_keys(cls) -> dict[str, tuple[str, Any, str]]:
        """Each JSON key: its field's type (as annotated), default and comment — what the
        ``train`` command makes its flags from."""
        out: dict[str, tuple[str, Any, str]] = {}
        for owner, keys in ((cls, None), (Evaluation, _JSON_OF_EVALUATION)):
            docs = field_docs(owner)
            by_name = {f.name: f for f in dataclasses.fields(owner)}
            names = keys or {k: k for k in by_name if k != "evaluation"}
            for key, name in names.items():
                f = by_name[name]
                default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
                out[key] = (str(f.type), default, docs.get(name, ""))
        return dict(sorted(out.items()))

    @classmethod
    def from_dict(cls, config: dict[str, Any]) -> RunConfig:
        """Read a run config (JSON form), filling the defaults; ``ValueError`` if anything in it
        is unknown or out of range."""
        if isinstance(config, RunConfig):
            return config
        if not isinstance(config, dict):
            raise ValueError(f"a run config is a dict, got {type(config).__name__}")
        used = sorted(k for k, off in ARCHIVED_KEYS.items() if k in config and config[k] != off)
        if used:
            raise ValueError(
                f"run config uses archived option(s) {used} (docs/ARCHIVED.md): run it with the "
                "tennis2d commit that ARCHIVED.md names"
            )
        config = {k: v for k, v in config.items() if k not in ARCHIVED_KEYS}
        refuse_unknown(config, cls.keys(), "run config key(s)")
        top = {k: v for k, v in config.items() if k not in _JSON_OF_EVALUATION}
        evaluation = {n: config[k] for k, n in _JSON_OF_EVALUATION.items() if k in config}
        return cls(**top, evaluation=Evaluation(**evaluation))

    @classmethod
    def upgrade(cls, stored: dict[str, Any]) -> dict[str, Any]:
        """The JSON form today of a run config written by an earlier tennis2d of the same rules.

        A key added since means its default in a config written before it (the schema adds
        keys only that way), so a v1 config missing some is the same run: read and written
        back, it gains them. A config without ``env_version`` (rules v0) is returned as it
        is: it is another run, whatever it looks like."""
        if not isinstance(stored, dict) or stored.get("env_version") != ENV_VERSION:
            return stored
        try:
            return cls.from_dict(stored).to_dict()
        except ValueError:
            return stored

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: every key, the defaults filled in (what ``run.json`` holds)."""
        out: dict[str, Any] = {
            k: getattr(self, k) for k in self.__dataclass_fields__ if k != "evaluation"
        }
        for key, default in _OMITTED_WHEN_DEFAULT.items():
            if out[key] == default:
                del out[key]
        out["agent"] = dict(self.agent)
        out["augment"] = None if self.augment is None else self.augment.to_dict()
        for key, name in _JSON_OF_EVALUATION.items():
            value = getattr(self.evaluation, name)
            if key not in _EVALUATION_OMITTED_WHEN_DEFAULT or (
                value != _EVALUATION_OMITTED_WHEN_DEFAULT[key]
            ):
                out[key] = value
        return out

    def court_config(self) -> CourtConfig | None:
        """The scene's constants with ``court``'s overrides (None: no overrides)."""
        if self.court is None:
            return None
        if not isinstance(self.court, dict):
            raise ValueError(
                f"run config 'court' must be a dict of CourtConfig fields, got {self.court!r}"
            )
        refuse_unknown(self.court, field_names(CourtConfig), "court key(s)")
        values = {k: tuple(v) if isinstance(v, list) else v for k, v in self.court.items()}
        try:
            return CourtConfig(**values)
        except TypeError as e:  # e.g. a string where a number belongs
            raise ValueError(f"run config 'court': {e}") from None

    # -- checks -----------------------------------------------------------------------------
    def _agent_defaults(self) -> dict[str, Any]:
        if not isinstance(self.agent, dict):
            raise ValueError(f"run config 'agent' must be a dict of overrides, got {self.agent!r}")
        agent = dict(self.agent)
        has = field_names(ALGOS[self.algo].config_class) if self.algo in ALGOS else set()
        single_step = self.style in SINGLE_STEP_STYLES and not self.rally
        kinds = {"rally": self.rally, "single_step": single_step}
        for kind, defaults in AGENT_DEFAULTS_BY_KIND.items():
            if kinds[kind]:
                agent |= {k: v for k, v in defaults.items() if k in has and k not in agent}
        return agent

    def _validate_preset(self) -> None:
        """The thesis preset is the author's system: its tasks, rewards and parameter sets, in
        the full-episode style, with nothing of ours on top (relabeling, calibration, DynARL,
        court overrides, our reward's distance scale)."""
        if self.preset is None:
            if self.env_options is not None:
                raise ValueError("env_options are the thesis preset's ablation knobs: set preset")
            return
        if self.env_options is not None:
            if not isinstance(self.env_options, dict):
                raise ValueError(
                    f"run config 'env_options' must be a dict, got {self.env_options!r}"
                )
            refuse_unknown(self.env_options, THESIS_ENV_OPTIONS, "env_options key(s)")
        if self.preset != "thesis":
            raise ValueError(f"unknown preset {self.preset!r}; known: None (-v1), 'thesis'")
        if self.task not in THESIS_TASKS:
            raise ValueError(f"the thesis preset has no {self.task!r} yet: {THESIS_TASKS}")
        if self.reward not in THESIS_REWARDS:
            raise ValueError(
                f"unknown thesis reward {self.reward!r}; known: {list(THESIS_REWARDS)}"
            )
        ours = {"style": self.style != "fe", "relabel": self.relabel is not None,
                "goal_calibration": self.goal_calibration is not None,
                "augment": self.augment is not None, "court": self.court is not None,
                "distance_scale": self.distance_scale != 400.0}  # fmt: skip
        used = sorted(k for k, on in ours.items() if on)
        if used:
            raise ValueError(f"the thesis preset takes none of our options; this run sets {used}")
        for dyn in (self.dynamics, *self.evaluation.dynamics.values()):
            thesis_params_schedule(dyn)  # an unknown set fails now

    def _validate_options(self) -> None:
        """The options that apply to some tasks only: relabeling, goal calibration, the rally's
        mirror, self-play and swing style."""
        self._validate_preset()
        if self.relabel is not None:
            if self.rally:
                raise ValueError("relabel is for the single-agent tasks (the rally has no target)")
            parse_strategy(self.relabel)
        if self.goal_calibration is not None:
            if not isinstance(self.goal_calibration, dict):
                raise ValueError(
                    f"run config 'goal_calibration' must be a dict, got {self.goal_calibration!r}"
                )
            if self.rally or self.style not in ("fe", "he"):
                raise ValueError(
                    "goal_calibration is for the single-agent tasks in a step-by-step style "
                    f"(fe, he), not {self.task!r} in {self.style!r}"
                )
            config_from_dict(GoalCalibrationConfig, self.goal_calibration)  # bad keys, now
        if (self.mirror or self.self_play) and not self.rally:
            raise ValueError("mirror and self_play are for the rally (two players, one court)")
        if self.rally and self.style == "swing" and not self.self_play:
            raise ValueError("the swing style plays both rackets with one policy: set self_play")

    def validate(self) -> None:
        """``ValueError`` naming the first field out of range."""
        if self.algo not in ALGOS:
            raise ValueError(f"unknown algo {self.algo!r}; known: {sorted(ALGOS)}")
        config_from_dict(ALGOS[self.algo].config_class, self.agent)  # unknown agent keys, now
        styles = RALLY_STYLES if self.rally else TASK_STYLES
        if self.style not in styles:
            raise ValueError(
                f"unknown style {self.style!r} for task {self.task!r}; known: {sorted(styles)}"
            )
        if self.env_version != ENV_VERSION:
            raise ValueError(
                f"run config env_version {self.env_version!r}: this tennis2d plays version "
                f"{ENV_VERSION} of the rules (success = the ball touching the drawn target)"
            )
        ev = self.evaluation
        if ev.select_by not in SELECT_BY or (self.rally != (ev.select_by == "average_hits")):
            known = ["average_hits"] if self.rally else ["AR", "SR"]
            raise ValueError(f"unknown select_by {ev.select_by!r} for this task; known: {known}")
        self._validate_options()
        scale = self.distance_scale
        if (
            isinstance(scale, bool)
            or not isinstance(scale, int | float)
            or not math.isfinite(scale)
            or scale <= 0
        ):
            raise ValueError(
                f"run config 'distance_scale' must be a positive number, got {scale!r}"
            )
        for key, value in (("episodes", self.episodes), ("frame_stack", self.frame_stack),
                           ("final_eval_episodes", ev.final_episodes),
                           ("eval_episodes", ev.episodes)):  # fmt: skip
            _positive_int(value, key)
        if (
            isinstance(ev.final_seed, bool)
            or not isinstance(ev.final_seed, int)
            or (ev.final_seed < 0)
        ):
            raise ValueError(
                f"run config 'final_eval_seed' must be an int >= 0, got {ev.final_seed!r}"
            )
        if self.court is not None:
            self.court_config()  # unknown fields and impossible values, now
        if not isinstance(ev.dynamics, dict) or not ev.dynamics:
            raise ValueError("run config 'evaluations' must be a non-empty dict name -> dynamics")
