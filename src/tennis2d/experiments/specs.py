"""The thesis's tables as data: which runs, under which profiles, with the thesis's numbers.

A spec names its runs by a grid (variants × seeds) and a profile (``full``: the thesis's
protocol; ``quick``: a reduced one for a few minutes on 2 cores). The runner and the reports
read these; nothing here runs anything.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "AGENTS",
    "CALIBRATION",
    "OURS",
    "OURS_RELABEL",
    "RL_PROFILES",
    "SPECS",
    "TABLE_4_1",
    "TABLE_4_2",
    "TABLE_5_1",
    "TABLE_6_1",
    "TABLE_7_1",
    "TABLE_7_2",
    "TABLE_7_3",
    "THESIS_DDPG",
]

TABLE_6_1: dict[str, Any] = {
    "name": "table-6.1",
    "title": "Table 6.1: one-step prediction RMSE of the dynamics models",
    "kind": "dynamics",
    "variants": ["dm", "bilinear-cdm", "l2cdm"],
    "labels": {"dm": "Vanilla DM", "bilinear-cdm": "Bilinear CDM", "l2cdm": "L2CDM"},
    "eval_sets": ["training", "interpolation", "extrapolation"],
    "profiles": {
        "full": {"seeds": 10, "epochs": 200, "trajectories": 100},
        "quick": {"seeds": 3, "epochs": 15, "trajectories": 100},
    },
    # Thesis Table 6.1: mean (std) over 10 seeds, position px / velocity px/s.
    "thesis": {
        "dm": {
            "training": (9.28, 0.42, 46.34, 0.22),
            "interpolation": (9.25, 0.39, 46.53, 0.23),
            "extrapolation": (9.60, 0.67, 45.42, 0.14),
        },
        "bilinear-cdm": {
            "training": (9.38, 0.50, 46.35, 0.34),
            "interpolation": (9.35, 0.49, 46.54, 0.33),
            "extrapolation": (9.58, 0.57, 45.41, 0.32),
        },
        "l2cdm": {
            "training": (9.17, 0.28, 46.35, 0.36),
            "interpolation": (9.14, 0.28, 46.53, 0.40),
            "extrapolation": (9.40, 0.30, 45.42, 0.36),
        },
    },
}


def _m(*pairs: float) -> dict[str, tuple[float, float]]:
    """Thesis numbers as {metric: (mean, std)} from HR, NPR, SR (and AR) pairs."""
    names = ("HR", "NPR", "SR", "AR")
    return {names[i]: (pairs[2 * i], pairs[2 * i + 1]) for i in range(len(pairs) // 2)}


# An RL table: runs = groups × rows × seeds; each run's config is ``fixed`` updated by its
# group's and its row's overrides and the profile's settings. Its cells are the final
# evaluations named in ``evaluations`` of each run's best model.
RL_PROFILES: dict[str, dict[str, dict[str, Any]]] = {
    # The thesis's protocol (§4.2.2, §4.3.2): 5 seeds, 1,000 / 2,000 episodes, 1,000 / 100
    # evaluation episodes. The periodic evaluation that picks the best model is ours: the
    # thesis does not give its size.
    "full": {
        "single": {"seeds": 5, "episodes": 1000, "eval_every": 50, "eval_episodes": 100,
                   "final_eval_episodes": 1000},
        "rally": {"seeds": 5, "episodes": 2000, "eval_every": 100, "eval_episodes": 20,
                  "final_eval_episodes": 100},
    },
    # A reduced protocol for a few minutes on 2 cores: fewer seeds, episodes and evaluation
    # episodes, everything else as in full.
    "quick": {
        "single": {"seeds": 2, "episodes": 200, "eval_every": 25, "eval_episodes": 30,
                   "final_eval_episodes": 200},
        "rally": {"seeds": 2, "episodes": 150, "eval_every": 25, "eval_episodes": 10,
                  "final_eval_episodes": 30, "max_cycles": 600},
    },
}  # fmt: skip

TABLE_4_1: dict[str, Any] = {
    "name": "table-4.1",
    "kind": "rl",
    "title": "Table 4.1: DDPG trained with different reward functions (HR / NPR / SR, %)",
    "protocol": "single",
    "fixed": {"algo": "ddpg", "style": "fe"},
    "groups": {"serve": {"task": "serve"}, "counter": {"task": "counter"},
               "smash": {"task": "smash"}},
    # Beyond the thesis: target relabeling (hindsight, issue 10) beside the plain learner, for
    # DDPG and SAC with the thesis's other settings, so the rows differ by relabeling alone.
    "rows": {"linear": {"reward": "linear"}, "polynomial": {"reward": "polynomial"},
             "rbf": {"reward": "rbf"},
             "rbf-relabel": {"reward": "rbf", "relabel": "future:4"},
             "rbf-sac": {"reward": "rbf", "algo": "sac"},
             "rbf-sac-relabel": {"reward": "rbf", "algo": "sac", "relabel": "future:4"},
             # The same with a buffer six times the thesis's 10,000: future:4 stores each
             # landed episode six times (itself, its landing's copy, four drawn targets), so
             # this keeps the plain row's memory in episodes (about 330 rather than 55). A
             # test of why rbf-sac-relabel lost on 4 of 9 seeds; not controlled for what a
             # bigger buffer does to the plain learner.
             "rbf-sac-relabel-mem": {"reward": "rbf", "algo": "sac", "relabel": "future:4",
                                     "agent": {"buffer_size": 60_000}}},
    "labels": {"linear": "Linear", "polynomial": "Polynomial", "rbf": "RBF",
               "rbf-relabel": "RBF + target relabeling (beyond the thesis)",
               "rbf-sac": "RBF, SAC (beyond the thesis)",
               "rbf-sac-relabel": "RBF, SAC + target relabeling (beyond the thesis)",
               "rbf-sac-relabel-mem": "RBF, SAC + target relabeling, buffer 60,000 (the plain "
                                      "row's memory in episodes; beyond the thesis)",
               "serve": "Serve", "counter": "Counter", "smash": "Smash"},
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR"],
    # Issue 10's goal for relabeling: the plain row's final SR in at most half its episodes.
    "sample_efficiency": {"rbf-relabel": "rbf", "rbf-sac-relabel": "rbf-sac",
                          "rbf-sac-relabel-mem": "rbf-sac"},
    "figures": {"learning_curves": True, "flights": ["counter", "smash"]},
    "thesis": {
        "serve": {"linear": _m(100.0, 0, 100.0, 0, 84.1, 7.6),
                  "polynomial": _m(100.0, 0, 100.0, 0, 91.3, 4.3),
                  "rbf": _m(100.0, 0, 100.0, 0, 95.5, 1.4)},
        "counter": {"linear": _m(99.9, 0.2, 93.8, 2.6, 20.3, 13.0),
                    "polynomial": _m(100.0, 0, 89.1, 8.4, 21.3, 20.0),
                    "rbf": _m(99.8, 0.3, 94.7, 2.4, 37.0, 7.1)},
        "smash": {"linear": _m(100.0, 0, 81.4, 2.6, 33.3, 5.6),
                  "polynomial": _m(100.0, 0, 80.3, 2.2, 33.9, 3.4),
                  "rbf": _m(100.0, 0, 83.0, 1.8, 44.6, 7.5)},
    },
}  # fmt: skip

# The rally played one swing per return (beyond the thesis; tennis2d.envs.swing), one policy
# for both sides. An episode is a handful of decisions, not one per control step, so these rows
# train 10× the protocol's episodes (20,000 rallies at full: 72 min of training for seed 0,
# against 108 min for the 2,000 rallies of the per-step self-play SAC row, both on one core
# beside other work). SAC: a discount of 0.95 (a return is worth more when it is returned in
# turn, up to about 20 returns ahead), our agents' buffer and learning rates, 2,000 random
# swings first, a low starting temperature that learns fast, 2 updates per swing.
SWING_SAC: dict[str, Any] = {
    "algo": "sac", "self_play": True, "style": "swing", "episodes_factor": 10,
    "agent": {"gamma": 0.95, "buffer_size": 200_000, "critic_lr": 1e-3, "actor_lr": 3e-4,
              "tau": 0.005, "random_steps": 2000, "init_alpha": 0.01, "alpha_lr": 1e-3,
              "gradient_steps": 2},
}  # fmt: skip
# The rally's periodic evaluations are 20 rallies (the thesis's), and its rallies all or
# nothing: the best-model rule kept the DynARL + true long row's reading of 53.75 at rally
# 20,100, a policy that returns 24.4 per rally over 100. Rows run since then confirm a
# candidate best on 80 more rallies (Evaluation.confirm_episodes): 100, as the final one.
CONFIRM_RALLIES = 80
# Imitation (beyond the thesis): DAgger from the swing oracle (tennis2d.envs.swing.SwingOracle);
# the oracle plays the first 30 rallies, the learner after, the oracle labelling its states.
# Each swing asks the oracle for a search, so a fifth of the protocol's episodes (400 at full).
SWING_DAGGER: dict[str, Any] = {
    "algo": "dagger", "self_play": True, "style": "swing", "episodes_factor": 0.2,
    "agent": {"expert_episodes": 30, "gradient_steps": 8},
}  # fmt: skip

TABLE_4_2: dict[str, Any] = {
    "name": "table-4.2",
    "kind": "rl",
    "title": "Table 4.2: independent multi-agent DDPG in the rally, by reward function",
    "protocol": "rally",
    "fixed": {"algo": "ddpg", "task": "rally"},
    "groups": {"rally": {}},
    # Beyond the thesis: independent SAC agents, and one SAC learner playing both sides from
    # mirrored observations (self-play, issue 10).
    "rows": {"drop": {"reward": "drop"}, "counter_hit": {"reward": "counter_hit"},
             "counter_hit-sac": {"reward": "counter_hit", "algo": "sac"},
             "counter_hit-self-play-sac": {"reward": "counter_hit", "algo": "sac",
                                           "self_play": True},
             # Counter-hit pays a return only once the other racket returns it in turn; drop
             # pays a well-placed return at its landing, whatever comes next.
             "drop-self-play-sac": {"reward": "drop", "algo": "sac", "self_play": True},
             # One swing per return (tennis2d.envs.swing): the reward is the swing env's own
             # (a return that lands over the net), so the rally reward is unused.
             "swing-self-play-sac": SWING_SAC,
             # Its two 20,000-rally seeds were still improving at the end (periodic
             # evaluations of 10-12 returns): the same learner, twice as long.
             "swing-self-play-sac-long": {**SWING_SAC, "episodes_factor": 20},
             # Its seed 0 returns 46.2 balls per rally, but 56 of its 100 rallies end on the
             # first swing, the serve's return: one transition per rally in its buffer, beside
             # up to ~200 exchanges. A quarter of every batch from the rallies' first swings.
             # A candidate best is confirmed on 80 more rallies (CONFIRM_RALLIES).
             "swing-self-play-sac-starts": {**SWING_SAC, "episodes_factor": 20,
                                            "confirm_eval_episodes": CONFIRM_RALLIES,
                                            "agent": {**SWING_SAC["agent"],
                                                      "start_fraction": 0.25}},
             "swing-dagger": SWING_DAGGER},
    "labels": {"drop": "Drop", "counter_hit": "Counter-hit", "rally": "Multi-agent",
               "counter_hit-sac": "Counter-hit, independent SAC (beyond the thesis)",
               "counter_hit-self-play-sac": "Counter-hit, SAC self-play (beyond the thesis)",
               "drop-self-play-sac": "Drop, SAC self-play (beyond the thesis)",
               "swing-self-play-sac": "One swing per return, SAC self-play (beyond the thesis)",
               "swing-self-play-sac-long": "One swing per return, SAC self-play, 40,000 "
                                           "rallies (beyond the thesis)",
               "swing-self-play-sac-starts": "One swing per return, SAC self-play, a quarter "
                                             "of each batch from serve returns, 40,000 "
                                             "rallies (beyond the thesis)",
               "swing-dagger": "One swing per return, DAgger from the swing oracle "
                               "(imitation; beyond the thesis)"},
    "evaluations": ["in"],
    "metrics": ["average_hits", "max_hits", "min_hits"],
    "figures": {"learning_curves": True},
    # Max / Min Hits are over all episodes and seeds: the thesis gives no std for them.
    "thesis": {
        "rally": {"drop": {"average_hits": (6.81, 4.6), "max_hits": (108, None),
                           "min_hits": (0, None)},
                  "counter_hit": {"average_hits": (11.1, 3.9), "max_hits": (33, None),
                                  "min_hits": (0, None)}},
    },
}  # fmt: skip

TABLE_5_1: dict[str, Any] = {
    "name": "table-5.1",
    "kind": "rl",
    "title": "Table 5.1: planning styles (HR / NPR / SR in %, AR with the RBF reward)",
    "protocol": "single",
    "fixed": {"algo": "ddpg", "reward": "rbf"},
    "groups": {"counter": {"task": "counter"}, "smash": {"task": "smash"}},
    # A single-step episode is one agent step: 40 random warm-up steps are the same 40
    # episodes that 1,000 steps are in full-episode play.
    "rows": {"fe": {"style": "fe"}, "he": {"style": "he"},
             "sfe": {"style": "sfe", "agent": {"random_steps": 40}},
             "she": {"style": "she", "agent": {"random_steps": 40}}},
    "labels": {"fe": "Full-Episode", "he": "Half-Episode", "sfe": "Single-Step Full-Episode",
               "she": "Single-Step Half-Episode", "counter": "Counter", "smash": "Smash"},
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR", "AR"],
    # Figs. 5.1-5.2 (learning curves of the four styles), 5.3-5.4 (hit speed / angle against
    # the ball's distance to the target, for the full-episode agents).
    "figures": {"learning_curves": True, "hits": {"counter": "fe", "smash": "fe"}},
    # The thesis tabulates FE and HE only; SFE and SHE appear in its learning curves.
    "thesis": {
        "counter": {"fe": _m(100.0, 0, 93.8, 2.8, 43.4, 8.9, 0.74, 0.04),
                    "he": _m(100.0, 0, 80.3, 10.9, 44.0, 11.7, 0.66, 0.10)},
        "smash": {"fe": _m(99.9, 0.1, 80.9, 2.5, 36.0, 2.9, 0.58, 0.03),
                  "he": _m(99.9, 0.1, 78.7, 3.0, 36.7, 3.1, 0.57, 0.03)},
    },
}  # fmt: skip


# Chapter 7. Rows are the thesis's variants plus ours: the L2CDM fine-tuned online during RL
# (its §7.4.2 future work) and SAC (its §7.4.1 proposal for the rally's overfitting). Every row
# is evaluated in- and out-of-distribution; the thesis gives Nonstationary RL out-of-distribution
# only.
def _dynarl_rows(out_of_distribution: str, rally: bool = False) -> dict[str, dict[str, Any]]:
    """The rows of Tables 7.1-7.3: the thesis's, then ours; relabeling for the single tasks,
    self-play for the rally (issue 10)."""
    ours: dict[str, dict[str, Any]] = (
        {"dynarl-true-self-play-sac": {"algo": "sac", "self_play": True,
                                       "augment": {"predictor": "true"}},
         "dynarl-true-swing-self-play-sac": {**SWING_SAC, "augment": {"predictor": "true"}},
         # The plain swing learner went from 8.42 returns per rally at 20,000 rallies to 46.2
         # at 40,000 (Table 4.2, seed 0): DynARL's, twice as long.
         "dynarl-true-swing-self-play-sac-long": {**SWING_SAC, "episodes_factor": 20,
                                                  "augment": {"predictor": "true"}},
         # The thesis's best rally row is DynARL with a learnt model (L2CDM, 76.3): the same
         # swing learner with each learnt predictor, at the swing rows' 20,000 rallies.
         "dynarl-dm-swing-self-play-sac": {**SWING_SAC, "augment": {"predictor": "dm"}},
         "dynarl-l2cdm-swing-self-play-sac": {**SWING_SAC, "augment": {"predictor": "l2cdm"}},
         # Table 4.2's serve-return mix (start_fraction; its seed 0 was 2.2x the plain row's
         # periodic returns at 12,000 rallies), with DynARL.
         "dynarl-true-swing-self-play-sac-starts": {
             **SWING_SAC, "episodes_factor": 20, "augment": {"predictor": "true"},
             "confirm_eval_episodes": CONFIRM_RALLIES,
             "agent": {**SWING_SAC["agent"], "start_fraction": 0.25}}}
        if rally
        else {"dynarl-true-relabel": {"augment": {"predictor": "true"}, "relabel": "future:4"}}
    )  # fmt: skip
    return {
        "vanilla": {},
        "dynarl-dm": {"augment": {"predictor": "dm"}},
        "dynarl-l2cdm": {"augment": {"predictor": "l2cdm"}},
        "dynarl-true": {"augment": {"predictor": "true"}},
        "nonstationary": {"dynamics": out_of_distribution},
        "dynarl-l2cdm-finetune": {"augment": {"predictor": "l2cdm", "finetune": True}},
        "sac": {"algo": "sac"},
        "dynarl-true-sac": {"algo": "sac", "augment": {"predictor": "true"}},
        **ours,
    }


DYNARL_LABELS = {
    "vanilla": "Vanilla RL",
    "dynarl-dm": "DynARL + DM",
    "dynarl-l2cdm": "DynARL + L2CDM",
    "dynarl-true": "DynARL + True Dynamics",
    "nonstationary": "Nonstationary RL",
    "dynarl-l2cdm-finetune": "DynARL + L2CDM fine-tuned online (beyond the thesis)",
    "sac": "Vanilla SAC (beyond the thesis)",
    "dynarl-true-sac": "DynARL + True Dynamics, SAC (beyond the thesis)",
    "dynarl-true-relabel": "DynARL + True Dynamics + target relabeling (beyond the thesis)",
    "dynarl-true-self-play-sac": "DynARL + True Dynamics, one SAC in self-play (beyond the thesis)",
    "dynarl-true-swing-self-play-sac": "DynARL + True Dynamics, one swing per return, SAC "
    "self-play (beyond the thesis)",
    "dynarl-true-swing-self-play-sac-long": "DynARL + True Dynamics, one swing per return, SAC "
    "self-play, 40,000 rallies (beyond the thesis)",
    "dynarl-dm-swing-self-play-sac": "DynARL + DM, one swing per return, SAC self-play "
    "(beyond the thesis)",
    "dynarl-l2cdm-swing-self-play-sac": "DynARL + L2CDM, one swing per return, SAC self-play "
    "(beyond the thesis)",
    "dynarl-true-swing-self-play-sac-starts": "DynARL + True Dynamics, one swing per return, SAC "
    "self-play, a quarter of each batch from serve returns, 40,000 rallies (beyond the thesis)",
}


def _t7(rows: dict[str, tuple]) -> dict[str, dict[str, dict]]:
    """{row: {"in": metrics, "out": metrics}} from (in, out) tuples of HR/NPR/SR/AR pairs."""
    return {
        row: {e: _m(*v) for e, v in zip(("in", "out"), values, strict=True) if v}
        for row, values in rows.items()
    }


TABLE_7_1: dict[str, Any] = {
    "name": "table-7.1",
    "kind": "rl",
    "title": "Table 7.1: DynARL on Counter, in- and out-of-distribution dynamics",
    "protocol": "single",
    "fixed": {"algo": "ddpg", "task": "counter", "reward": "rbf"},
    "groups": {"counter": {}},
    "rows": _dynarl_rows("extrapolation"),
    # Out of distribution: new parameters from the extrapolation set every episode (§7.2.1).
    "evaluation_dynamics": {"in": None, "out": "extrapolation"},
    "labels": {**DYNARL_LABELS, "counter": "Counter"},
    "evaluations": ["in", "out"],
    "metrics": ["HR", "NPR", "SR", "AR"],
    "sample_efficiency": {"dynarl-true-relabel": "dynarl-true"},
    "figures": {"learning_curves": True, "flights": ["counter"]},
    "thesis": {"counter": _t7({
        "vanilla": ((99.9, 0.1, 93.6, 4.6, 40.2, 15.3, 0.74, 0.04),
                    (99.7, 0.4, 33.5, 12.1, 13.9, 4.6, 0.23, 0.08)),
        "dynarl-dm": ((99.2, 0.2, 90.4, 5.9, 49.7, 10.0, 0.74, 0.04),
                      (98.7, 2.6, 51.3, 24.1, 18.8, 9.0, 0.34, 0.16)),
        "dynarl-l2cdm": ((100, 0, 95.7, 3.8, 48.3, 14.8, 0.77, 0.04),
                         (92.5, 6.5, 48.4, 15.0, 19.2, 4.7, 0.33, 0.09)),
        "dynarl-true": ((100, 0, 92.8, 5.6, 53.2, 3.5, 0.76, 0.04),
                        (99.4, 0.7, 58.2, 10.8, 17.4, 4.6, 0.34, 0.07)),
        "nonstationary": ((), (99.3, 0.3, 83.7, 3.1, 31.9, 2.0, 0.57, 0.02)),
    })},
}  # fmt: skip

TABLE_7_2: dict[str, Any] = {
    **TABLE_7_1,
    "name": "table-7.2",
    "title": "Table 7.2: DynARL on Smash, in- and out-of-distribution dynamics",
    "fixed": {"algo": "ddpg", "task": "smash", "reward": "rbf"},
    "groups": {"smash": {}},
    "labels": {**DYNARL_LABELS, "smash": "Smash"},
    "figures": {"learning_curves": True, "flights": ["smash"]},
    "thesis": {"smash": _t7({
        "vanilla": ((100, 0, 82.9, 1.5, 42.0, 6.4, 0.62, 0.04),
                    (90.8, 3.9, 32.8, 2.9, 10.6, 1.0, 0.20, 0.02)),
        "dynarl-dm": ((100, 0, 81.9, 1.3, 41.0, 5.9, 0.61, 0.03),
                      (93.0, 3.0, 30.0, 2.5, 7.9, 1.9, 0.17, 0.03)),
        "dynarl-l2cdm": ((100, 0, 84.4, 2.0, 45.9, 7.9, 0.64, 0.04),
                         (92.4, 3.9, 32.6, 3.4, 8.5, 2.0, 0.18, 0.03)),
        "dynarl-true": ((100, 0, 92.4, 4.1, 50.7, 9.6, 0.70, 0.06),
                        (92.2, 4.2, 48.8, 12.6, 17.1, 5.6, 0.31, 0.09)),
        "nonstationary": ((), (90.6, 3.8, 36.1, 10.6, 9.0, 3.5, 0.20, 0.06)),
    })},
}  # fmt: skip


def _hits(avg: float, std: float, mx: int, mn: int) -> dict[str, tuple]:
    return {"average_hits": (avg, std), "max_hits": (mx, None), "min_hits": (mn, None)}


TABLE_7_3: dict[str, Any] = {
    "name": "table-7.3",
    "kind": "rl",
    "title": "Table 7.3: DynARL in the rally, in- and out-of-distribution dynamics",
    "protocol": "rally",
    "fixed": {"algo": "ddpg", "task": "rally", "reward": "counter_hit"},
    "groups": {"rally": {}},
    # Out of distribution: the wind re-drawn every 100 control steps, the mass kept (§7.2.1).
    "rows": _dynarl_rows("gusts:extrapolation", rally=True),
    "evaluation_dynamics": {"in": None, "out": "gusts:extrapolation"},
    # Eight rows of two-agent runs: the quick profile trains 100 episodes, not 150, to stay
    # near 15 minutes on 2 cores.
    "profiles": {
        "full": RL_PROFILES["full"],
        "quick": {"rally": {**RL_PROFILES["quick"]["rally"], "episodes": 100}},
    },
    "labels": {**DYNARL_LABELS, "rally": "Multi-agent"},
    "evaluations": ["in", "out"],
    "metrics": ["average_hits", "max_hits", "min_hits"],
    "figures": {"learning_curves": True},
    "thesis": {"rally": {
        "vanilla": {"in": _hits(15.4, 10.2, 177, 0), "out": _hits(11.3, 6.2, 135, 0)},
        "dynarl-dm": {"in": _hits(27.4, 9.8, 256, 0), "out": _hits(14.0, 5.5, 123, 0)},
        "dynarl-l2cdm": {"in": _hits(76.3, 93.6, 1679, 0), "out": _hits(9.9, 3.4, 79, 0)},
        "dynarl-true": {"in": _hits(70.9, 34.9, 798, 0), "out": _hits(23.7, 6.9, 247, 0)},
        "nonstationary": {"out": _hits(12.5, 5.9, 168, 0)},
    }},
}  # fmt: skip

# The learning study (beyond the thesis): what makes our agents land on the target and stay
# there. The thesis's DDPG settings are the baseline row; each other DDPG row changes one factor;
# the last three rows combine the changes, for DDPG, TD3 and SAC. The combination was fixed
# before the one-factor rows had finished (each factor's expected direction); the report says
# whether each factor helped on its own. Its defaults become our own agents' ("ours").
OURS: dict[str, Any] = {
    "distance_scale": 100.0,
    "select_by": "SR",
    "eval_episodes": 100,
    "agent": {"buffer_size": 100_000, "critic_lr": 1e-3, "tau": 0.005},
}

# Our agents: the combination plus target relabeling (on Serve, seeds 0-1: +18 SR points for
# DDPG, +6 for SAC; the algorithm, SAC, is the larger lever).
OURS_RELABEL: dict[str, Any] = {**OURS, "relabel": "future:4"}

CALIBRATION: dict[str, Any] = {
    "name": "calibration",
    "kind": "rl",
    "title": "Learning study: what makes the agents land on the target (RBF reward)",
    "protocol": "single",
    "in_all": False,  # not part of `reproduce all`: a study, not a thesis table
    "fixed": {"algo": "ddpg", "reward": "rbf", "style": "fe"},
    "groups": {"serve": {"task": "serve"}, "counter": {"task": "counter"}},
    "rows": {
        "thesis": {},
        "scale-100": {"distance_scale": 100.0},
        "scale-40": {"distance_scale": 40.0},
        "buffer-100k": {"agent": {"buffer_size": 100_000}},
        "select-sr": {"select_by": "SR", "eval_episodes": 100},
        "critic-lr": {"agent": {"critic_lr": 1e-3, "tau": 0.005}},
        "gaussian-noise": {"agent": {"noise": "gaussian", "noise_sigma": 0.3}},
        "ddpg-ours": OURS,
        "td3-ours": {**OURS, "algo": "td3"},
        "sac-ours": {**OURS, "algo": "sac"},
        # Beyond the thesis: target relabeling (hindsight) on top of the combination.
        "ddpg-ours-relabel": {**OURS, "relabel": "future:4"},
        "sac-ours-relabel": {**OURS, "algo": "sac", "relabel": "future:4"},
        # A sharper reward (d = error / 40) is cheap to explore once relabeling pays every
        # landing: with d / 100 a 25-px miss still earns 0.94, no more than the critic's error.
        "td3-sharp-relabel": {**OURS, "algo": "td3", "distance_scale": 40.0, "relabel": "future:4"},
        "ddpg-sharp-relabel": {**OURS, "distance_scale": 40.0, "relabel": "future:4"},
        # Our SAC learns late (its periodic SR is near 0 for 300-400 episodes) and is still
        # rising at 1,000 on Counter and Smash: two levers on sample efficiency, one at a time.
        "sac-ours-relabel-utd2": {**OURS_RELABEL, "algo": "sac",
                                  "agent": {**OURS["agent"], "gradient_steps": 2}},
        "sac-ours-relabel-lr3e-4": {**OURS_RELABEL, "algo": "sac",
                                    "agent": {**OURS["agent"], "actor_lr": 3e-4,
                                              "alpha_lr": 3e-4}},
        # Both levers learn earlier but plateau no higher on Serve (seed 0: 77.5 and 76.6 %
        # against 82.3 %): is the plateau the reward's flatness near the target (d / 100 pays a
        # 25-px miss 0.94)? SAC with the sharp reward, relabeled.
        "sac-sharp-relabel": {**OURS_RELABEL, "algo": "sac", "distance_scale": 40.0},
        # None lifts it. But SAC's entropy bonus is paid every step and γ = 1: at the start
        # (α = 0.1) ~40 steps of it outweigh the one terminal reward (≤ 1), and the periodic SR
        # rose only once α had decayed to ~0.02-0.03 (episode 300, seed 0). Start α there.
        "sac-ours-relabel-alpha0.01": {**OURS_RELABEL, "algo": "sac",
                                       "agent": {**OURS["agent"], "init_alpha": 0.01}},
        # Two of five Serve seeds are still rising at 1,000 episodes: is it the budget?
        "sac-ours-relabel-2000ep": {**OURS_RELABEL, "algo": "sac", "episodes": 2000},
        # Nor the budget: its periodic SR still swings between 27 and 87 % over the last 1,000
        # episodes, and the five agents' seeds by up to 60 points between two evaluations. The
        # policy does not settle: evaluate (and keep) a moving average of the actor's weights
        # over about its last 1,000 updates (~25 Serve episodes) instead of the actor itself.
        "sac-ours-relabel-avg": {**OURS_RELABEL, "algo": "sac",
                                 "agent": {**OURS["agent"], "policy_average": 0.001}},
        # Seed 0: 83.9 % against 82.3 %, its periodic SR smoother but no higher. What is left is
        # precision: the critic's gradient is flat near the target (a 25-px miss earns 0.94 of
        # a hit). Every relabeled landing is an exact demonstration of where its actions land:
        # the actor also regresses on them (weight 1; "goal-conditioned supervised learning").
        "sac-ours-relabel-hbc": {**OURS_RELABEL, "algo": "sac",
                                 "agent": {**OURS["agent"], "hindsight_bc": 1.0}},
        # Seed 0: 48.1 %, far below. Its demonstrations hold every landing since the start,
        # most of them of a policy still exploring widely (α 0.1 at first), and at weight 1
        # they outweigh the critic. A tenth of the weight, and only the last 10,000
        # demonstrations (about 260 Serve episodes).
        "sac-ours-relabel-hbc-recent": {**OURS_RELABEL, "algo": "sac",
                                        "agent": {**OURS["agent"], "hindsight_bc": 0.1,
                                                  "demonstrations_size": 10_000}},
        # None of these lifts the precision of the step-by-step learner. The heuristic's
        # swings land every Serve target: give the learner that decision instead, one swing
        # per episode from the first observation (tennis2d.envs.swing.TaskSwing, a bandit).
        # One agent step per episode, so 3× the episodes at about the same number of updates
        # (4 per swing), 500 random swings first.
        "sac-swing-relabel": {**OURS_RELABEL, "algo": "sac", "style": "swing", "episodes": 3000,
                              "agent": {**OURS["agent"], "gradient_steps": 4,
                                        "random_steps": 500}},
        # It fails (9.3 %): the toss-to-swing map is sharp. Back to the step-by-step learner,
        # whose policy still swings by tens of SR points between evaluations late in training:
        # anneal every learning rate linearly to a tenth by the last episode.
        "sac-ours-relabel-lr-anneal": {**OURS_RELABEL, "algo": "sac",
                                       "agent": {**OURS["agent"], "lr_end": 0.1}},
        # Seeds 0-1: 85.0 and 75.0 % (baseline 82.3, 79.4); seed 1 settled, lower. The critic:
        # LayerNorm on its hidden layers, which keeps its features and values in scale.
        "sac-ours-relabel-layernorm": {**OURS_RELABEL, "algo": "sac",
                                       "agent": {**OURS["agent"], "critic_layer_norm": True}},
        # Seeds 0-1: 68.5 and 76.9 %: earlier, lower. The target: the landing's reward comes
        # 20-40 steps after the first action, at γ = 1, and a one-step target carries it back
        # one step per round of updates. 5-step returns (tennis2d.agents.nstep).
        "sac-ours-relabel-nstep5": {**OURS_RELABEL, "algo": "sac",
                                    "agent": {**OURS["agent"], "n_step": 5}},
        # Seeds 0-1: 75.0 and 54.7 %: earlier, lower. The exploration: the shipped Serve policy
        # (seed 0 of sac-ours-relabel) still has a pre-tanh std of ~0.6 at episode 1,000 while
        # α has fallen to 0.002, and sampled it lands 69.0 % against its mean action's 81.5 % (200
        # episodes): it learns from, and its critic values, a far noisier policy than the one
        # evaluated. Narrow it as DDPG's noise decays: the std's bound falls log-linearly from
        # e^2 to 0.05 by the last episode.
        "sac-ours-relabel-std-anneal": {**OURS_RELABEL, "algo": "sac",
                                        "agent": {**OURS["agent"], "std_max_end": 0.05}},
        # Seeds 0-1: 73.2 and 73.5 %: earlier, lower, and less steady; the noise is what gives
        # this critic its action gradient.
        # So give each action more weight instead: hold it for 2 control steps (half the
        # decisions per serve, each moving the outcome twice as much), with 2 updates per
        # decision and a 500-decision warm-up, so updates and warm-up match the baseline's.
        "sac-ours-relabel-repeat2": {**OURS_RELABEL, "algo": "sac", "action_repeat": 2,
                                     "agent": {**OURS["agent"], "gradient_steps": 2,
                                               "random_steps": 500}},
        # Seeds 0-1: 84.0 and 65.0 % (baseline 82.3, 79.4). Twice as far: 4 control steps per
        # decision (about 10 per serve), 4 updates per decision, a 250-decision warm-up.
        "sac-ours-relabel-repeat4": {**OURS_RELABEL, "algo": "sac", "action_repeat": 4,
                                     "agent": {**OURS["agent"], "gradient_steps": 4,
                                               "random_steps": 250}},
        # Seeds 0-1: 54.3 and 52.1 %, still rising at 1,000: coarser control costs more than
        # the weightier decision gains.
        # The critic, then: the policy keeps a pre-tanh std of ~0.6 because the critic barely
        # tells nearby actions apart. Twice as wide in every layer (1024, 512, 256: about 4x
        # its weights); the actor unchanged.
        "sac-ours-relabel-wide-critic": {**OURS_RELABEL, "algo": "sac",
                                         "agent": {**OURS["agent"],
                                                   "critic_hidden": [1024, 512, 256]}},
        # Seeds 0-1: 68.7 and 91.1 % (baseline 82.3, 79.4): seed 1 the first run above 90 %,
        # the mean (79.9) level with the baseline's (80.8). scripts/critic_probe.py
        # reads our trained critics nearly blind to one step's action (results/critic-probe):
        # a one-step change that moves a serve's true return by more than 0.1 moves the
        # critic's value 6-66x less, and at the precision that decides a hit the critic gets
        # the direction right about half the time. The action enters only at the critic's
        # first layer: feed the state and action to every hidden layer (D2RL, Sinha et al.,
        # 2020).
        "sac-ours-relabel-dense-critic": {**OURS_RELABEL, "algo": "sac",
                                          "agent": {**OURS["agent"], "critic_dense": True}},
        # Seeds 0-1: 74.2 and 80.0 % (mean 77.1): earlier, no higher.
        # Width and inputs did not sharpen it; the loss might: a histogram critic learnt by
        # classification (HL-Gauss, Farebrother et al., 2024), 151 bins of 0.02 on [-1, 2]
        # (early soft values reach ~1.4 with the entropy bonus), smoothed over 0.75 bins.
        "sac-ours-relabel-hist-critic": {**OURS_RELABEL, "algo": "sac",
                                         "agent": {**OURS["agent"], "critic_bins": 151,
                                                   "critic_value_range": [-1.0, 2.0]}},
        # Seeds 0-1: 70.4 and 88.3 % (mean 79.3), its critics as blind in the probe. What the
        # critic has to learn, then: with one-step targets the landing's value crosses the
        # 10-20 control steps of free flight after the hit, in which no action matters, before
        # it reaches the actions that decided it. End each training episode at the release
        # (tennis2d.envs.release.ReleaseEnd), paid exactly the landing its free flight makes.
        "sac-ours-relabel-release": {**OURS_RELABEL, "algo": "sac", "release_end": True},
        # Seeds 0-1: 72.5 and 54.8 %, later and lower; but its episodes are shorter, so it
        # made 27,003 and 29,750 updates against the baseline's 38,077 and 37,222. The same
        # with 1.5 updates per step (3 every 2 steps), about the baseline's count.
        "sac-ours-relabel-release-utd1.5": {**OURS_RELABEL, "algo": "sac", "release_end": True,
                                            "agent": {**OURS["agent"], "gradient_steps": 3,
                                                      "train_freq": 2}},
        # Seeds 0-1: 77.3 and 88.9 % (mean 83.1); seeds 2-4 in the agents table (row
        # sac-ours-release): 72.0, 65.9, 73.9, a five-seed mean of 75.6, level with SAC's.
        # Every critic lever reads the same: the critic's gradient is noise at the precision
        # that decides a hit. The thesis's batch of 128 is half SAC's usual; four times it
        # halves the noise of every update's gradient, at the same number of updates.
        "sac-ours-relabel-batch512": {**OURS_RELABEL, "algo": "sac",
                                      "agent": {**OURS["agent"], "batch_size": 512}},
        # Seeds 0-1: 80.5 and 70.2 % (mean 75.4); seed 0's periodic SR reached 85-89 % over
        # its last 150 episodes, but its 1,000 final episodes read 80.5.
        # The best combination: of the single levers only the release with 1.5 updates per
        # step raised the pair's mean (83.1 against 80.0 on the same machine); annealing the
        # learning rates steadied the policy where it stood (seed 1's SR spread 2.1 points).
        # Both together.
        "sac-ours-relabel-release-anneal": {**OURS_RELABEL, "algo": "sac", "release_end": True,
                                            "agent": {**OURS["agent"], "gradient_steps": 3,
                                                      "train_freq": 2, "lr_end": 0.1}},
        # Seeds 0-1: 78.8 and 82.2 % (mean 80.5, the release alone 83.1), the steadiest pair
        # of the study (SR spread 2.1 and 6.0 points), its near-net band at 55.5 %.
        # The critic's blindness is shared by both twins (results/critic-probe): not noise an
        # ensemble would average out. A supervised fit of the landing on the hit step's
        # observation and action reaches ~7 px held out: steer the actor through such a model
        # of each real episode's landing (tennis2d.agents.outcome), weight 1.
        "sac-ours-relabel-outcome": {**OURS_RELABEL, "algo": "sac",
                                     "agent": {**OURS["agent"], "outcome_steer": 1.0}},
        # Seeds 0-1 stop hitting the ball (HR 7-50 % in the periodic evaluations from episode
        # 250): the actor exploits a model fitted on the few landed episodes of the start,
        # far from the actions it was fitted on. Guarded: no steering before 5,000 labelled
        # steps (~150 landed serves), and only where μ(s) is within 0.2 of the action taken;
        # at weights 0.1 and 1.
        "sac-ours-relabel-outcome-guarded": {
            **OURS_RELABEL, "algo": "sac",
            "agent": {**OURS["agent"], "outcome_steer": 0.1, "outcome_starts": 5000,
                      "outcome_radius": 0.2}},
        "sac-ours-relabel-outcome-guarded-w1": {
            **OURS_RELABEL, "algo": "sac",
            "agent": {**OURS["agent"], "outcome_steer": 1.0, "outcome_starts": 5000,
                      "outcome_radius": 0.2}},
        # Seeds 0-1: 83.7 and 76.7 % (weight 0.1, mean 80.2), 77.7 and 85.4 % (weight 1, mean
        # 81.6); the baseline on the same machine 80.0. Near-net band 58 and 59 %.
        # Fitted on every step, the model's landing at the hit step was 18.7 px (median) from
        # the true one on seed 0 of weight 1, worse than the policy's own 16 px; fitted on hit
        # steps alone, ~7 px, and a search over actions within 0.5 of the policy's at the hit,
        # through such a model, lifted that policy from 81.6 to 87.6 % (500 serves; one-off
        # probe, 2026-12-15). So: the same guarded steering, weight 1, on hit steps alone
        # (~150 of them before the term starts).
        "sac-ours-relabel-outcome-hit": {
            **OURS_RELABEL, "algo": "sac",
            "agent": {**OURS["agent"], "outcome_steer": 1.0, "outcome_steps": "decisive",
                      "outcome_starts": 150, "outcome_radius": 0.2}},
        # Seeds 0-1: 82.3 and 77.0 % (mean 79.7): no lift. Its online model, fitted on the
        # run's ~900 hits of a policy still changing, reads the final policy's hits 16.6 and
        # 12.2 px off (median); a fit on 1,000 hits of the final policy alone, 8.9 px, and a
        # search through it at the hit lifted that policy from 81.6 to 89.2 % (radius 0.5,
        # 500 serves; scripts/hit_search_probe.py at eeaf782, since replaced by `tennis2d
        # search`). So: no steering; after training, 1,000
        # more serves of the trained policy to fit a search at the hit, which it then plays
        # with (tennis2d.experiments.decisive). Its budget: 1,000 training episodes + 1,000.
        "sac-ours-relabel-search": {**OURS_RELABEL, "algo": "sac",
                                    "decisive_search": {"episodes": 1000}},
        # Seeds 0-1: 71.2 and 84.4 % (mean 77.8), the same policies alone 74.6 and 85.3 (its
        # training replays the baseline's on this machine exactly): no lift. The search's
        # models read the landing 12.5 and 9.8 px off held out, against the policies' own
        # 15.7 and 13.7 px; the search gains only where its model is well ahead of the
        # policy (results/search).
    },
    "labels": {
        "thesis": "DDPG, thesis settings",
        "scale-100": "DDPG, d = error / 100",
        "scale-40": "DDPG, d = error / 40",
        "buffer-100k": "DDPG, buffer 100k",
        "select-sr": "DDPG, best by SR over 100 episodes",
        "critic-lr": "DDPG, critic lr 1e-3, τ 0.005",
        "gaussian-noise": "DDPG, Gaussian noise σ 0.3",
        "ddpg-ours": "DDPG, all four changes",
        "td3-ours": "TD3, all four changes",
        "sac-ours": "SAC, all four changes",
        "ddpg-ours-relabel": "DDPG, all four changes + target relabeling (future:4)",
        "sac-ours-relabel": "SAC, all four changes + target relabeling (future:4)",
        "td3-sharp-relabel": "TD3, all four changes, d = error / 40, relabeling",
        "ddpg-sharp-relabel": "DDPG, all four changes, d = error / 40, relabeling",
        "sac-ours-relabel-utd2": "SAC, all four + relabeling, 2 updates per step",
        "sac-ours-relabel-lr3e-4": "SAC, all four + relabeling, actor and α lr 3e-4",
        "sac-sharp-relabel": "SAC, all four changes, d = error / 40, relabeling",
        "sac-ours-relabel-alpha0.01": "SAC, all four + relabeling, initial α 0.01",
        "sac-ours-relabel-2000ep": "SAC, all four + relabeling, 2,000 episodes",
        "sac-ours-relabel-avg": "SAC, all four + relabeling, policy = weight average (0.001)",
        "sac-ours-relabel-hbc": "SAC, all four + relabeling, regression on hindsight demos (1.0)",
        "sac-ours-relabel-hbc-recent": "SAC, all four + relabeling, regression on the last "
                                       "10,000 hindsight demos (0.1)",
        "sac-swing-relabel": "SAC, one swing per episode + relabeling, 3,000 episodes",
        "sac-ours-relabel-lr-anneal": "SAC, all four + relabeling, learning rates annealed "
                                      "to a tenth",
        "sac-ours-relabel-layernorm": "SAC, all four + relabeling, LayerNorm in the critics",
        "sac-ours-relabel-nstep5": "SAC, all four + relabeling, 5-step returns",
        "sac-ours-relabel-std-anneal": "SAC, all four + relabeling, policy std bound annealed "
                                       "to 0.05",
        "sac-ours-relabel-repeat2": "SAC, all four + relabeling, each action held 2 steps",
        "sac-ours-relabel-repeat4": "SAC, all four + relabeling, each action held 4 steps",
        "sac-ours-relabel-wide-critic": "SAC, all four + relabeling, critics twice as wide",
        "sac-ours-relabel-dense-critic": "SAC, all four + relabeling, state and action fed to "
                                         "every critic layer",
        "sac-ours-relabel-hist-critic": "SAC, all four + relabeling, histogram critics "
                                        "(HL-Gauss, 151 bins)",
        "sac-ours-relabel-release": "SAC, all four + relabeling, training episodes end at "
                                    "the release",
        "sac-ours-relabel-release-utd1.5": "SAC, all four + relabeling, training episodes end "
                                           "at the release, 1.5 updates per step",
        "sac-ours-relabel-batch512": "SAC, all four + relabeling, batches of 512",
        "sac-ours-relabel-release-anneal": "SAC, all four + relabeling, training episodes end "
                                           "at the release, 1.5 updates per step, learning "
                                           "rates annealed to a tenth",
        "sac-ours-relabel-outcome": "SAC, all four + relabeling, steered by a model of each "
                                    "episode's landing (weight 1)",
        "sac-ours-relabel-outcome-guarded": "SAC, all four + relabeling, steered by a model of "
                                            "each episode's landing (weight 0.1, guarded)",
        "sac-ours-relabel-outcome-guarded-w1": "SAC, all four + relabeling, steered by a model "
                                               "of each episode's landing (weight 1, guarded)",
        "sac-ours-relabel-outcome-hit": "SAC, all four + relabeling, steered by a model of "
                                        "the landing fitted on hit steps (weight 1, guarded)",
        "sac-ours-relabel-search": "SAC, all four + relabeling, then a search at the hit "
                                   "fitted on 1,000 more episodes",
        "serve": "Serve", "counter": "Counter",
    },
    "profiles": {
        "full": {"single": {"seeds": 2, "episodes": 1000, "eval_every": 50, "eval_episodes": 50,
                            "final_eval_episodes": 1000}},
        "quick": {"single": {"seeds": 1, "episodes": 150, "eval_every": 25, "eval_episodes": 30,
                             "final_eval_episodes": 200}},
    },
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR", "AR", "median_error", "SR_40", "SR_80", "stability"],
    "per_seed": True,
    "curve": "SR",  # the learning curves show the periodic evaluations' SR
    "sample_efficiency": {"ddpg-ours-relabel": "ddpg-ours", "sac-ours-relabel": "sac-ours",
                          "sac-ours-relabel-nstep5": "sac-ours-relabel",
                          "sac-ours-relabel-std-anneal": "sac-ours-relabel",
                          "sac-ours-relabel-repeat2": "sac-ours-relabel",
                          "sac-ours-relabel-repeat4": "sac-ours-relabel",
                          "sac-ours-relabel-wide-critic": "sac-ours-relabel",
                          "sac-ours-relabel-dense-critic": "sac-ours-relabel",
                          "sac-ours-relabel-hist-critic": "sac-ours-relabel",
                          "sac-ours-relabel-release": "sac-ours-relabel",
                          "sac-ours-relabel-release-utd1.5": "sac-ours-relabel",
                          "sac-ours-relabel-batch512": "sac-ours-relabel",
                          "sac-ours-relabel-release-anneal": "sac-ours-relabel",
                          "sac-ours-relabel-outcome": "sac-ours-relabel",
                          "sac-ours-relabel-outcome-guarded": "sac-ours-relabel",
                          "sac-ours-relabel-outcome-guarded-w1": "sac-ours-relabel",
                          "sac-ours-relabel-outcome-hit": "sac-ours-relabel",
                          "sac-ours-relabel-search": "sac-ours-relabel"},
    "figures": {"learning_curves": True},
    "thesis": {},
}  # fmt: skip

# The agents table's SAC trained on episodes that end at the release, 1.5 updates per step:
# the learning study's best Serve pair (77.3 and 88.9 %, against 74.6 and 85.3 for its
# baseline on the same machine). Its Serve seeds 0-1 are calibration's
# sac-ours-relabel-release-utd1.5 runs (the same config; the run dirs copied).
SAC_RELEASE: dict[str, Any] = {
    **OURS_RELABEL,
    "algo": "sac",
    "release_end": True,
    "agent": {**OURS["agent"], "gradient_steps": 3, "train_freq": 2},
}

# Our agents against the thesis's DDPG on the three tasks (beyond the thesis): five seeds, so
# that a seed that never scores shows in "Each run". Rows: the thesis's DDPG settings, and the
# settings the learning study picked (OURS) for DDPG, TD3 and SAC.
AGENTS: dict[str, Any] = {
    "name": "agents",
    "kind": "rl",
    "title": "Our agents and the thesis's DDPG on Serve, Counter and Smash (RBF reward)",
    "protocol": "single",
    "in_all": False,
    "fixed": {"algo": "ddpg", "reward": "rbf", "style": "fe"},
    "groups": {"serve": {"task": "serve"}, "counter": {"task": "counter"},
               "smash": {"task": "smash"}},
    "rows": {"thesis": {}, "ddpg-ours": OURS_RELABEL, "td3-ours": {**OURS_RELABEL, "algo": "td3"},
             "sac-ours": {**OURS_RELABEL, "algo": "sac"},
             # The same two learners without target relabeling: what relabeling does at the
             # settings the learning study picked (at the thesis's settings: Table 4.1's rows).
             # Their Serve and Counter seeds 0-1 are calibration's ddpg-ours and sac-ours runs
             # (the same config; the run dirs copied by scripts/copy_runs.py).
             "ddpg-ours-plain": OURS, "sac-ours-plain": {**OURS, "algo": "sac"},
             # The same SAC with critics twice as wide: in the learning study its Serve seed 1
             # was the first run above 90 % (91.1, against 79.4), seed 0 lower (68.7, against
             # 82.3). Its Serve seeds 0-1 have the config of calibration's
             # sac-ours-relabel-wide-critic exactly (the run dirs were copied from there).
             "sac-ours-wide": {**OURS_RELABEL, "algo": "sac",
                               "agent": {**OURS["agent"], "critic_hidden": [1024, 512, 256]}},
             # The same trained policies, then calibrated, as sac-ours-release-calibrated's.
             "sac-ours-wide-calibrated": {**OURS_RELABEL, "algo": "sac",
                                          "agent": {**OURS["agent"],
                                                    "critic_hidden": [1024, 512, 256]},
                                          "goal_calibration": {"episodes": 1000}},
             # The same SAC trained on episodes that end at the release (SAC_RELEASE).
             "sac-ours-release": SAC_RELEASE,
             # sac-ours-release's trained policies, then calibrated
             # (tennis2d.agents.goal_calibration):
             # each plays 1,000 more episodes, without learning, from which the target to show
             # it is fitted. The training is sac-ours-release's (a post-training phase is no
             # part of a checkpoint's identity: the run dirs were copied and continued).
             "sac-ours-release-calibrated": {**SAC_RELEASE, "goal_calibration": {"episodes": 1000}},
             # The same trained policies (release and wide; run dirs copied), calibrated on the
             # same 1,000 episodes by a Gaussian process (tennis2d calibrate --model gp).
             "sac-ours-release-calibrated-gp": {
                 **SAC_RELEASE, "goal_calibration": {"episodes": 1000, "model": "gp"}},
             "sac-ours-wide-calibrated-gp": {
                 **OURS_RELABEL, "algo": "sac",
                 "agent": {**OURS["agent"], "critic_hidden": [1024, 512, 256]},
                 "goal_calibration": {"episodes": 1000, "model": "gp"}},
             # The protocol's budget of 1,000 episodes in all: 700 of training, then 300 of
             # calibration (300 calibration episodes gave 86-87 % on two Serve policies).
             "sac-ours-release-700-calibrated-300": {**SAC_RELEASE, "episodes_factor": 0.7,
                                                     "goal_calibration": {"episodes": 300}},
             # The same 700-episode policies (run dirs copied), calibrated on the same 300
             # episodes by an ensemble of five (post hoc it was better on 12 of 15 policies).
             "sac-ours-release-700-calibrated-300-ensemble5": {
                 **SAC_RELEASE, "episodes_factor": 0.7,
                 "goal_calibration": {"episodes": 300, "ensemble": 5}},
             # The same policies (run dirs copied) and 300 episodes, a Gaussian-process
             # calibrator (held-out error of the shown target on seed 0's plain play: 0.022
             # against one MLP's 0.028 and five's 0.027; scripts/calibrator_probe.py).
             "sac-ours-release-700-calibrated-300-gp": {
                 **SAC_RELEASE, "episodes_factor": 0.7,
                 "goal_calibration": {"episodes": 300, "model": "gp"}}},
    "labels": {"thesis": "DDPG, thesis settings", "ddpg-ours": "DDPG, our settings + relabeling",
               "td3-ours": "TD3, our settings + relabeling",
               "sac-ours": "SAC, our settings + relabeling",
               "ddpg-ours-plain": "DDPG, our settings, no relabeling",
               "sac-ours-plain": "SAC, our settings, no relabeling",
               "sac-ours-wide": "SAC, our settings + relabeling, critics twice as wide",
               "sac-ours-release": "SAC, our settings + relabeling, trained on episodes that "
                                   "end at the release (1.5 updates per step)",
               "sac-ours-wide-calibrated": "SAC, critics twice as wide, then goal calibration "
                                           "(1,000 more episodes of play)",
               "sac-ours-release-calibrated": "SAC, trained on episodes that end at the "
                                              "release, then goal calibration (1,000 more "
                                              "episodes of play)",
               "sac-ours-release-calibrated-gp": "SAC, trained on episodes that end at the "
                                                 "release, then a Gaussian-process goal "
                                                 "calibrator (1,000 more episodes of play)",
               "sac-ours-wide-calibrated-gp": "SAC, critics twice as wide, then a "
                                              "Gaussian-process goal calibrator (1,000 more "
                                              "episodes of play)",
               "sac-ours-release-700-calibrated-300": "SAC, trained on episodes that end at "
                                                      "the release for 700 episodes, then goal "
                                                      "calibration on 300 (1,000 in all)",
               "sac-ours-release-700-calibrated-300-ensemble5": "SAC, trained on episodes "
                                                                "that end at the release for "
                                                                "700 episodes, then five goal "
                                                                "calibrators on 300 (1,000 in "
                                                                "all)",
               "sac-ours-release-700-calibrated-300-gp": "SAC, trained on episodes that end "
                                                         "at the release for 700 episodes, "
                                                         "then a Gaussian-process goal "
                                                         "calibrator on 300 (1,000 in all)",
               "serve": "Serve", "counter": "Counter", "smash": "Smash"},
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR", "AR", "median_error", "SR_40", "SR_80", "stability"],
    "per_seed": True,
    "curve": "SR",
    "sample_efficiency": {"ddpg-ours": "ddpg-ours-plain", "sac-ours": "sac-ours-plain"},
    "figures": {"learning_curves": True},
    # The random policy's AR (RBF, d = error / 400), 1,000 episodes: `tennis2d evaluate TASK
    # --policy random --episodes 1000 --seed 0 --json` as it was on 2026-12-13, one random
    # stream through all episodes. Seeded per episode (since 2026-12-14; results/evaluation/)
    # the same command gives 0.068, 0.018 and 0.083: lower, so these keep the check stricter.
    # Our rows' reward divides by 100, which pays every miss no more than d / 400 does: for
    # them the check is stricter still.
    "collapse_check": {
        "reference_ar": {"serve": 0.0669, "counter": 0.0293, "smash": 0.1016}, "margin": 0.3,
        "source": "AR with d = error / 400, `tennis2d evaluate TASK --policy random --episodes "
                  "1000 --seed 0 --json`; our rows divide by 100, so for them it is stricter",
    },
    # Table 4.1's RBF row (the thesis's target size is not published: compare landing errors).
    "thesis": {"serve": {"thesis": _m(100.0, 0, 100.0, 0, 95.5, 1.4)},
               "counter": {"thesis": _m(99.8, 0.3, 94.7, 2.4, 37.0, 7.1)},
               "smash": {"thesis": _m(100.0, 0, 83.0, 1.8, 44.6, 7.5)}},
}  # fmt: skip

# Why the thesis's DDPG plays at a fifth of the thesis's level here (issue 32): one factor at a
# time that the thesis leaves unpublished, never a published setting (actor / critic
# [512, 256, 128], 4 frames, γ 1, τ 0.01, Adam 1e-4, batch 128, buffer 10,000, OU noise decaying
# over the episodes, 1,000 episodes). Trained on tuning seeds (100 and up) and scored on
# tuning episodes (reset seeds 3·10**6 + i) that no report of a thesis table uses; the thesis
# tables' seeds (0-4) and evaluation episodes (0-999) stay unseen by every choice made here.
TUNING_SEED, TUNING_EPISODES = 100, 3_000_000
THESIS_DDPG: dict[str, Any] = {
    "name": "thesis-ddpg",
    "kind": "rl",
    "title": "Diagnosis: the thesis's DDPG, one unpublished detail at a time (RBF reward)",
    "protocol": "single",
    "in_all": False,  # a study, not a thesis table
    "fixed": {"algo": "ddpg", "reward": "rbf", "style": "fe"},
    "groups": {"serve": {"task": "serve"}, "counter": {"task": "counter"},
               "smash": {"task": "smash"}},
    "rows": {
        "thesis": {},
        # the agent
        "value-bounds": {"agent": {"value_bounds": [0.0, 1.0]}},  # the return's known range
        "ou-sigma-0.2": {"agent": {"noise_sigma": 0.2}},  # the DDPG paper's σ (ours: 0.5)
        "noise-end-0": {"agent": {"noise_end": 0.0}},  # the decay ends at no noise (ours: 0.1)
        "warmup-0": {"agent": {"random_steps": 0}},  # no uniform warm-up (ours: 1,000 steps)
        "warmup-5000": {"agent": {"random_steps": 5000}},
        "critic-l2": {"agent": {"critic_weight_decay": 0.01}},  # the DDPG paper's
        "no-penalty": {"agent": {"preactivation_penalty": 0.0}},  # our own addition, off
        "utd-4": {"agent": {"gradient_steps": 4}},  # four updates per step (ours: one)
        "select-sr": {"select_by": "SR"},  # the best-model rule: SR (ours: AR)
        # the reward: eq. 4.7's normalised distance (ours: / 400 px, the half court)
        "scale-100": {"distance_scale": 100.0},
        # the environment: the racket's limits (ours: 8 rad/s, 60,000 torque units)
        "angular-speed-5": {"court": {"max_angular_speed": 5.0}},
        "torque-half": {"court": {"max_torque": 30000.0}},
    },
    "labels": {
        "thesis": "thesis settings (our unpublished details)",
        "value-bounds": "critic targets clipped to [0, 1]",
        "ou-sigma-0.2": "OU σ 0.2 (ours 0.5)",
        "noise-end-0": "noise decays to 0 (ours 0.1)",
        "warmup-0": "no random warm-up (ours 1,000 steps)",
        "warmup-5000": "5,000 random warm-up steps",
        "critic-l2": "critic L2 1e-2",
        "no-penalty": "no pre-activation penalty (ours 0.01)",
        "utd-4": "4 updates per step (ours 1)",
        "select-sr": "best model by SR (ours AR)",
        "scale-100": "RBF distance / 100 px (ours / 400)",
        "angular-speed-5": "racket ≤ 5 rad/s (ours 8)",
        "torque-half": "racket torque halved",
        "serve": "Serve", "counter": "Counter", "smash": "Smash",
    },
    "profiles": {
        "full": {"single": {"seeds": 2, "first_seed": TUNING_SEED, "episodes": 1000,
                            "eval_every": 50, "eval_episodes": 100, "final_eval_episodes": 1000,
                            "final_eval_seed": TUNING_EPISODES}},
        "quick": {"single": {"seeds": 1, "first_seed": TUNING_SEED, "episodes": 60,
                             "eval_every": 20, "eval_episodes": 10, "final_eval_episodes": 50,
                             "final_eval_seed": TUNING_EPISODES}},
    },
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR", "AR", "median_error", "SR_80", "stability",
                "q_overestimate_late", "saturated_late"],
    "per_seed": True,
    "curve": "SR",
    "figures": {"learning_curves": True},
    # Table 4.1's RBF row.
    "thesis": {"serve": {"thesis": _m(100.0, 0, 100.0, 0, 95.5, 1.4)},
               "counter": {"thesis": _m(99.8, 0.3, 94.7, 2.4, 37.0, 7.1)},
               "smash": {"thesis": _m(100.0, 0, 83.0, 1.8, 44.6, 7.5)}},
}  # fmt: skip

SPECS: dict[str, dict[str, Any]] = {
    spec["name"]: spec
    for spec in (
        TABLE_4_1, TABLE_4_2, TABLE_5_1, TABLE_6_1, TABLE_7_1, TABLE_7_2, TABLE_7_3, CALIBRATION,
        AGENTS, THESIS_DDPG,
    )
}  # fmt: skip
