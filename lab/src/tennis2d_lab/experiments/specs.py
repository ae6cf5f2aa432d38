"""The thesis's tables as data: which runs, under which profiles, with the thesis's numbers.

A spec names its runs by a grid (variants × seeds) and a profile (``full``: the thesis's
protocol; ``quick``: a reduced one for a few minutes on 2 cores). The runner and the reports
read these; nothing here runs anything.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from tennis2d_lab.experiments.table_spec import Claim, DynamicsTable, Goal, RLTable

__all__ = [
    "AGENTS",
    "CALIBRATION",
    "OURS",
    "OURS_RELABEL",
    "RL_PROFILES",
    "SAC_OURS",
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

TABLE_6_1 = DynamicsTable(
    **{
        "name": "table-6.1",
        "title": "Table 6.1: one-step prediction RMSE of the dynamics models",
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
        # Thesis §6.6: "L2CDM has the lowest RMSE among other models in all datasets" for
        # position, and "our contrastive learning framework does not improve velocity
        # predictions" (the vanilla DM, trained without it, is no worse than either CDM).
        "claims": [
            *(
                Claim("L2CDM has the lowest position RMSE", s, "l2cdm", other, "position_rmse")
                for s in ("training", "interpolation", "extrapolation")
                for other in ("dm", "bilinear-cdm")
            ),
            *(
                Claim(
                    "the contrastive loss does not help velocity prediction",
                    s,
                    "dm",
                    cdm,
                    "velocity_rmse",
                    no_worse=True,
                )
                for s in ("training", "interpolation", "extrapolation")
                for cdm in ("bilinear-cdm", "l2cdm")
            ),
            # Thesis §6.6, Figs. 6.5-6.6: "L2CDM can disentangle trajectories with different
            # physical parameters in both Training and Extrapolation Datasets", while the
            # vanilla DM "cannot" on the training set and "slightly" on the extrapolation set;
            # read on z's separation score (the t-SNE pictures' neighbourhoods as a number).
            *(
                Claim(
                    "L2CDM's z separates the parameters better than the vanilla DM's",
                    s,
                    "l2cdm",
                    "dm",
                    "separation",
                )
                for s in ("training", "extrapolation")
            ),
        ],
    }
)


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

# The learning study (beyond the thesis; its table, CALIBRATION, is below): what makes our
# agents land on the target and stay there. The thesis's DDPG settings are the baseline row;
# each other DDPG row changes one factor; the last three rows combine the changes, for DDPG,
# TD3 and SAC. The combination was fixed before the one-factor rows had finished (each
# factor's expected direction); the report says whether each factor helped on its own. Its
# defaults become our own agents' ("ours").
OURS: dict[str, Any] = {
    "distance_scale": 100.0,
    "select_by": "SR",
    "eval_episodes": 100,
    "agent": {"buffer_size": 100_000, "critic_lr": 1e-3, "tau": 0.005},
}

# Our agents: the combination plus target relabeling (what each lever measured:
# docs/learning-study.md).
OURS_RELABEL: dict[str, Any] = {**OURS, "relabel": "future:4"}

# Our agent beside the thesis's learner in its tables (issue 34: SAC at our settings, the
# learner the shipped Serve, Counter and Smash agents are before their goal calibration; the
# agents and headline tables' `sac-ours` row): each thesis question about a method asked of
# a learner that plays.
SAC_OURS: dict[str, Any] = {**OURS_RELABEL, "algo": "sac"}

TABLE_4_1 = RLTable(**{
    "name": "table-4.1",
    "title": "Table 4.1: DDPG trained with different reward functions (HR / NPR / SR, %)",
    "protocol": "single",
    "fixed": {"algo": "ddpg", "style": "fe"},
    "curve": "SR",  # one axis for both learners (the thesis picks by AR, ours by SR)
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
                                     "agent": {"buffer_size": 60_000}, "profiles": ["full"]},
             # The thesis's DDPG with its critic's TD targets clipped to the returns' range
             # [0, 1]: the diagnosis's stability fix (results/thesis-ddpg), not a thesis
             # setting.
             "rbf-bounded": {"reward": "rbf", "agent": {"value_bounds": [0.0, 1.0]},
                             "profiles": ["full"]},
             # Our agent with each reward shape (its RBF row is the agents table's sac-ours).
             **{f"{shape}-sac-ours": {**SAC_OURS, "reward": shape, "profiles": ["full"]}
                for shape in ("linear", "polynomial", "rbf")}},
    "labels": {"linear": "Linear", "polynomial": "Polynomial", "rbf": "RBF",
               "rbf-relabel": "RBF + target relabeling (beyond the thesis)",
               "rbf-sac": "RBF, SAC (beyond the thesis)",
               "rbf-sac-relabel": "RBF, SAC + target relabeling (beyond the thesis)",
               "rbf-sac-relabel-mem": "RBF, SAC + target relabeling, buffer 60,000 (the plain "
                                      "row's memory in episodes; beyond the thesis)",
               "rbf-bounded": "RBF, critic targets clipped to [0, 1] (beyond the thesis)",
               "linear-sac-ours": "Linear, our agent (SAC, our settings + relabeling)",
               "polynomial-sac-ours": "Polynomial, our agent (SAC, our settings + relabeling)",
               "rbf-sac-ours": "RBF, our agent (SAC, our settings + relabeling)",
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
    # Thesis §4.3: the RBF reward beats the linear and the polynomial one (on every task), and
    # Serve is the easy task (SR 95.5 % against 37.0 and 44.6 %).
    "claims": [
        Claim(f"RBF beats {shape}", g, f"rbf{sfx}", f"{shape}{sfx}", learner=learner)
        for sfx, learner in (("", "thesis"), ("-sac-ours", "ours"))
        for shape in ("linear", "polynomial") for g in ("serve", "counter", "smash")
    ] + [
        Claim("Serve is easy", "serve", row, row, worse_group=g, learner=learner)
        for row, learner in (("rbf", "thesis"), ("rbf-sac-ours", "ours"))
        for g in ("counter", "smash")
    ],
})  # fmt: skip

# The rally played one swing per return (beyond the thesis; tennis2d.envs.swing), one policy
# for both sides. An episode is a handful of decisions, not one per control step, so these rows
# train 10× the protocol's episodes (their cost: results/README.md). SAC: a discount of 0.95
# (a return is worth more when it is returned in turn, up to about 20 returns ahead), our
# agents' buffer and learning rates, 2,000 random swings first, a low starting temperature
# that learns fast, 2 updates per swing.
SWING_SAC: dict[str, Any] = {
    "algo": "sac", "self_play": True, "style": "swing", "episodes_factor": 10,
    "agent": {"gamma": 0.95, "buffer_size": 200_000, "critic_lr": 1e-3, "actor_lr": 3e-4,
              "tau": 0.005, "random_steps": 2000, "init_alpha": 0.01, "alpha_lr": 1e-3,
              "gradient_steps": 2},
}  # fmt: skip
TABLE_4_2 = RLTable(**{
    "name": "table-4.2",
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
             "swing-self-play-sac-long": {**SWING_SAC, "episodes_factor": 20,
                                          "profiles": ["full"]}},
    "labels": {"drop": "Drop", "counter_hit": "Counter-hit", "rally": "Multi-agent",
               "counter_hit-sac": "Counter-hit, independent SAC (beyond the thesis)",
               "counter_hit-self-play-sac": "Counter-hit, SAC self-play (beyond the thesis)",
               "drop-self-play-sac": "Drop, SAC self-play (beyond the thesis)",
               "swing-self-play-sac": "One swing per return, SAC self-play (beyond the thesis)",
               "swing-self-play-sac-long": "One swing per return, SAC self-play, 40,000 "
                                           "rallies (beyond the thesis)"},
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
    # Thesis §4.4: the counter-hit reward keeps the rally going longer than drop.
    "claims": [
        Claim("counter-hit beats drop", "rally", "counter_hit", "drop", "average_hits"),
        Claim("counter-hit beats drop", "rally", "counter_hit-self-play-sac",
              "drop-self-play-sac", "average_hits", learner="ours"),
    ],
})  # fmt: skip

TABLE_5_1 = RLTable(**{
    "name": "table-5.1",
    "title": "Table 5.1: planning styles (HR / NPR / SR in %, AR with the RBF reward)",
    "protocol": "single",
    "fixed": {"algo": "ddpg", "reward": "rbf"},
    "curve": "SR",  # one axis for both learners (the thesis picks by AR, ours by SR)
    "groups": {"counter": {"task": "counter"}, "smash": {"task": "smash"}},
    # A single-step episode is one agent step: 40 random warm-up steps are the same 40
    # episodes that 1,000 steps are in full-episode play.
    # Beyond the thesis, at the full profile: the same four styles for our agent, so the
    # planning question is answered by a learner that plays too (its full-episode row is the
    # agents table's sac-ours).
    "rows": {"fe": {"style": "fe"}, "he": {"style": "he"},
             "sfe": {"style": "sfe", "agent": {"random_steps": 40}},
             "she": {"style": "she", "agent": {"random_steps": 40}},
             "fe-sac-ours": {**SAC_OURS, "style": "fe", "profiles": ["full"]},
             "he-sac-ours": {**SAC_OURS, "style": "he", "profiles": ["full"]},
             **{f"{style}-sac-ours": {**SAC_OURS, "style": style, "profiles": ["full"],
                                      "agent": {**SAC_OURS["agent"], "random_steps": 40}}
                for style in ("sfe", "she")}},
    "labels": {"fe": "Full-Episode", "he": "Half-Episode", "sfe": "Single-Step Full-Episode",
               "she": "Single-Step Half-Episode", "counter": "Counter", "smash": "Smash",
               "fe-sac-ours": "Full-Episode, our agent (SAC, our settings + relabeling)",
               "he-sac-ours": "Half-Episode, our agent (SAC, our settings + relabeling)",
               "sfe-sac-ours": "Single-Step Full-Episode, our agent (SAC, our settings + "
                               "relabeling)",
               "she-sac-ours": "Single-Step Half-Episode, our agent (SAC, our settings + "
                               "relabeling)"},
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
    # Thesis §5.3: full-episode planning is at least as good as half-episode, and both beat
    # the single-step styles.
    "claims": [
        c for g in ("counter", "smash") for sfx, learner in (("", "thesis"), ("-sac-ours", "ours"))
        for c in (
            Claim("full-episode no worse than half-episode", g, f"fe{sfx}", f"he{sfx}",
                  no_worse=True, learner=learner),
            Claim("half-episode beats single-step", g, f"he{sfx}", f"she{sfx}",
                  learner=learner),
            Claim("full-episode beats single-step", g, f"fe{sfx}", f"sfe{sfx}",
                  learner=learner),
            # §5.1: full-episode returns more than half-episode (AR 0.74 vs 0.66, 0.58 vs 0.57)
            Claim("full-episode beats half-episode on AR", g, f"fe{sfx}", f"he{sfx}", "AR",
                  learner=learner),
        )
    ],
})  # fmt: skip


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
         # The swing learner kept improving past 20,000 rallies (results/README.md): DynARL's,
         # twice as long.
         "dynarl-true-swing-self-play-sac-long": {**SWING_SAC, "episodes_factor": 20,
                                                  "augment": {"predictor": "true"},
                                                  "profiles": ["full"]},
         # The thesis's best rally row is DynARL with a learnt model: the same swing learner
         # with each learnt predictor, at the swing rows' 20,000 rallies.
         "dynarl-dm-swing-self-play-sac": {**SWING_SAC, "augment": {"predictor": "dm"}},
         "dynarl-l2cdm-swing-self-play-sac": {**SWING_SAC, "augment": {"predictor": "l2cdm"}}}
        if rally
        else {"dynarl-true-relabel": {"augment": {"predictor": "true"}, "relabel": "future:4"},
              # The thesis's rows for our agent too (full profile only), so each question of
              # the chapter has an answer from a learner that plays.
              "sac-ours": {**SAC_OURS, "profiles": ["full"]},
              **{f"dynarl-{model}-sac-ours": {**SAC_OURS, "augment": {"predictor": model},
                                              "profiles": ["full"]}
                 for model in ("dm", "l2cdm", "true")},
              "nonstationary-sac-ours": {**SAC_OURS, "dynamics": out_of_distribution,
                                         "profiles": ["full"]}}
    )  # fmt: skip
    if rally:  # the swing learner without DynARL, and trained nonstationary
        nonstationary = {**SWING_SAC, "profiles": ["full"], "dynamics": out_of_distribution}
        ours |= {"swing-self-play-sac": {**SWING_SAC, "profiles": ["full"]},
                 "nonstationary-swing-self-play-sac": nonstationary}  # fmt: skip
    return {
        "vanilla": {},
        "dynarl-dm": {"augment": {"predictor": "dm"}},
        "dynarl-l2cdm": {"augment": {"predictor": "l2cdm"}},
        "dynarl-true": {"augment": {"predictor": "true"}},
        "nonstationary": {"dynamics": out_of_distribution},
        "dynarl-l2cdm-finetune": {"augment": {"predictor": "l2cdm", "finetune": True}},
        **ours,
    }


DYNARL_LABELS = {
    "vanilla": "Vanilla RL",
    "dynarl-dm": "DynARL + DM",
    "dynarl-l2cdm": "DynARL + L2CDM",
    "dynarl-true": "DynARL + True Dynamics",
    "nonstationary": "Nonstationary RL",
    "dynarl-l2cdm-finetune": "DynARL + L2CDM fine-tuned online (beyond the thesis)",
    "sac-ours": "Vanilla, our agent (SAC, our settings + relabeling)",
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
    "dynarl-dm-sac-ours": "DynARL + DM, our agent (SAC, our settings + relabeling)",
    "dynarl-l2cdm-sac-ours": "DynARL + L2CDM, our agent (SAC, our settings + relabeling)",
    "dynarl-true-sac-ours": "DynARL + True Dynamics, our agent (SAC, our settings + relabeling)",
    "nonstationary-sac-ours": "Nonstationary, our agent (SAC, our settings + relabeling)",
    "swing-self-play-sac": "Vanilla, one swing per return, SAC self-play (beyond the thesis)",
    "nonstationary-swing-self-play-sac": "Nonstationary, one swing per return, SAC self-play "
    "(beyond the thesis)",
}


def _t7(rows: dict[str, tuple]) -> dict[str, dict[str, dict]]:
    """{row: {"in": metrics, "out": metrics}} from (in, out) tuples of HR/NPR/SR/AR pairs."""
    return {
        row: {e: _m(*v) for e, v in zip(("in", "out"), values, strict=True) if v}
        for row, values in rows.items()
    }


def _converges(group: str, vanilla: tuple[str, str]) -> list[Claim]:
    """Thesis Figs. 7.2-7.4: DynARL does not converge faster than vanilla — the vanilla row
    reaches its plateau no later (curves.episodes_to_plateau). ``vanilla``: the thesis
    learner's vanilla row and ours; our DynARL rows carry our vanilla row's name as suffix."""
    claims = []
    for base, learner in zip(vanilla, ("thesis", "ours"), strict=True):
        suffix = "" if learner == "thesis" else f"-{base}"
        for model in ("dynarl-dm", "dynarl-l2cdm", "dynarl-true"):
            claims.append(Claim("DynARL does not converge faster", group, base,
                                model + suffix, "episodes_to_plateau", no_worse=True,
                                learner=learner))  # fmt: skip
    return claims


TABLE_7_1 = RLTable(**{
    "name": "table-7.1",
    "title": "Table 7.1: DynARL on Counter, in- and out-of-distribution dynamics",
    "protocol": "single",
    "fixed": {"algo": "ddpg", "task": "counter", "reward": "rbf"},
    "curve": "SR",  # one axis for both learners (the thesis picks by AR, ours by SR)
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
    # Thesis §7.3: DynARL is no worse than vanilla in distribution and far better out of it.
    "claims": [
        *(Claim("DynARL no worse than vanilla", "counter", row, "vanilla", no_worse=True)
          for row in ("dynarl-dm", "dynarl-l2cdm", "dynarl-true")),
        *(Claim("DynARL beats vanilla", "counter", row, "vanilla", evaluation="out")
          for row in ("dynarl-dm", "dynarl-l2cdm", "dynarl-true")),
        *(Claim("DynARL no worse than vanilla", "counter", f"{row}-sac-ours", "sac-ours",
                no_worse=True, learner="ours") for row in ("dynarl-dm", "dynarl-l2cdm",
                                                           "dynarl-true")),
        *(Claim("DynARL beats vanilla", "counter", f"{row}-sac-ours", "sac-ours",
                evaluation="out", learner="ours")
          for row in ("dynarl-dm", "dynarl-l2cdm", "dynarl-true")),
        *_converges("counter", ("vanilla", "sac-ours")),
    ],
})  # fmt: skip

TABLE_7_2 = replace(TABLE_7_1, **{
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
    # Thesis §7.3: on Smash only the true dynamics helps out of distribution; the learned
    # models do not (vanilla is no worse than them).
    "claims": [
        Claim("DynARL (true dynamics) beats vanilla", "smash", "dynarl-true", "vanilla",
              evaluation="out"),
        *(Claim("a learned model does not help", "smash", "vanilla", row, evaluation="out",
                no_worse=True) for row in ("dynarl-dm", "dynarl-l2cdm")),
        # §7.2: in distribution DynARL does slightly better than vanilla
        *(Claim("DynARL beats vanilla in distribution", "smash", row + sfx, base,
                learner=learner)
          for sfx, base, learner in (("", "vanilla", "thesis"), ("-sac-ours", "sac-ours", "ours"))
          for row in ("dynarl-dm", "dynarl-l2cdm", "dynarl-true")),
        Claim("DynARL (true dynamics) beats vanilla", "smash", "dynarl-true-sac-ours",
              "sac-ours", evaluation="out", learner="ours"),
        *(Claim("a learned model does not help", "smash", "sac-ours", f"{row}-sac-ours",
                evaluation="out", no_worse=True, learner="ours")
          for row in ("dynarl-dm", "dynarl-l2cdm")),
        *_converges("smash", ("vanilla", "sac-ours")),
    ],
})  # fmt: skip


def _hits(avg: float, std: float, mx: int, mn: int) -> dict[str, tuple]:
    return {"average_hits": (avg, std), "max_hits": (mx, None), "min_hits": (mn, None)}


TABLE_7_3 = RLTable(**{
    "name": "table-7.3",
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
    # Thesis §7.3: in the rally only the true dynamics helps out of distribution.
    "claims": [
        Claim("DynARL (true dynamics) beats vanilla", "rally", "dynarl-true", "vanilla",
              "average_hits", "out"),
        *(Claim("a learned model does not help", "rally", "vanilla", row, "average_hits",
                "out", no_worse=True) for row in ("dynarl-dm", "dynarl-l2cdm")),
        # §7.3: in distribution DynARL rallies much longer than vanilla
        *(Claim("DynARL beats vanilla in distribution", "rally", row, "vanilla",
                "average_hits") for row in ("dynarl-dm", "dynarl-l2cdm", "dynarl-true")),
        *(Claim("DynARL beats vanilla in distribution", "rally", f"{row}-swing-self-play-sac",
                "swing-self-play-sac", "average_hits", learner="ours")
          for row in ("dynarl-dm", "dynarl-l2cdm", "dynarl-true")),
        Claim("DynARL (true dynamics) beats vanilla", "rally",
              "dynarl-true-swing-self-play-sac", "swing-self-play-sac", "average_hits", "out",
              learner="ours"),
        *(Claim("a learned model does not help", "rally", "swing-self-play-sac",
                f"{row}-swing-self-play-sac", "average_hits", "out", no_worse=True,
                learner="ours") for row in ("dynarl-dm", "dynarl-l2cdm")),
        *_converges("rally", ("vanilla", "swing-self-play-sac")),
    ],
})  # fmt: skip

# The learning study's table (its OURS settings are defined above the thesis's tables).

CALIBRATION = RLTable(**{
    "name": "calibration",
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
        # A sharper reward (d = error / 40), cheap to explore once relabeling pays every
        # landing: with d / 100 a near miss earns almost what a hit does.
        "td3-sharp-relabel": {**OURS, "algo": "td3", "distance_scale": 40.0, "relabel": "future:4"},
        "ddpg-sharp-relabel": {**OURS, "distance_scale": 40.0, "relabel": "future:4"},
        # Two levers on sample efficiency, one at a time (docs/learning-study.md says why).
        "sac-ours-relabel-utd2": {**OURS_RELABEL, "algo": "sac",
                                  "agent": {**OURS["agent"], "gradient_steps": 2}},
        "sac-ours-relabel-lr3e-4": {**OURS_RELABEL, "algo": "sac",
                                    "agent": {**OURS["agent"], "actor_lr": 3e-4,
                                              "alpha_lr": 3e-4}},
        # Is a plateau the reward's flatness near the target? SAC with the sharp reward.
        "sac-sharp-relabel": {**OURS_RELABEL, "algo": "sac", "distance_scale": 40.0},
        # SAC's entropy bonus is paid every step at γ = 1, the reward once: a low temperature
        # from the start.
        "sac-ours-relabel-alpha0.01": {**OURS_RELABEL, "algo": "sac",
                                       "agent": {**OURS["agent"], "init_alpha": 0.01}},
        # Is it the budget?
        "sac-ours-relabel-2000ep": {**OURS_RELABEL, "algo": "sac", "episodes": 2000},
        # Beyond the thesis's batch of 128 (half SAC's usual): four times it, at the same number
        # of updates (docs/learning-study.md has its result).
        "sac-ours-relabel-batch512": {**OURS_RELABEL, "algo": "sac",
                                      "agent": {**OURS["agent"], "batch_size": 512}},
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
        "sac-ours-relabel-batch512": "SAC, all four + relabeling, batches of 512",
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
    "curve": "SR",  # the learning curves show the periodic evaluations' SR
    "sample_efficiency": {"ddpg-ours-relabel": "ddpg-ours", "sac-ours-relabel": "sac-ours",
                          "sac-ours-relabel-batch512": "sac-ours-relabel"},
    "figures": {"learning_curves": True},
    "thesis": {},
})  # fmt: skip

# Our agents against the thesis's DDPG on the three tasks (beyond the thesis): five seeds, so
# that a seed that never scores shows in "Each run". Rows: the thesis's DDPG settings, and the
# settings the learning study picked (OURS) for DDPG, TD3 and SAC.
AGENTS = RLTable(**{
    "name": "agents",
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
             # (the same config; the run dirs copied by lab/scripts/copy_runs.py).
             "ddpg-ours-plain": OURS, "sac-ours-plain": {**OURS, "algo": "sac"}},
    "labels": {"thesis": "DDPG, thesis settings", "ddpg-ours": "DDPG, our settings + relabeling",
               "td3-ours": "TD3, our settings + relabeling",
               "sac-ours": "SAC, our settings + relabeling",
               "ddpg-ours-plain": "DDPG, our settings, no relabeling",
               "sac-ours-plain": "SAC, our settings, no relabeling",
               "serve": "Serve", "counter": "Counter", "smash": "Smash"},
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR", "AR", "median_error", "SR_40", "SR_80", "stability"],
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
})  # fmt: skip

# Why the thesis's DDPG plays at a fifth of the thesis's level here (issue 32): one factor at a
# time that the thesis leaves unpublished, never a published setting (actor / critic
# [512, 256, 128], 4 frames, γ 1, τ 0.01, Adam 1e-4, batch 128, buffer 10,000, OU noise decaying
# over the episodes, 1,000 episodes). Trained on tuning seeds (100 and up) and scored on
# tuning episodes (reset seeds 3·10**6 + i) that no report of a thesis table uses; the thesis
# tables' seeds (0-4) and evaluation episodes (0-999) stay unseen by every choice made here.
TUNING_SEED, TUNING_EPISODES = 100, 3_000_000


def _own_seeds_profiles(first_seed: int, seeds: int, episode_seed: int) -> dict[str, Any]:
    """The single-task profiles of a study on seeds and episodes of its own: ``seeds``
    training seeds from ``first_seed``, final evaluations from reset seed ``episode_seed``
    (the quick profile: its first seed, a smoke test)."""
    own = {"first_seed": first_seed, "final_eval_seed": episode_seed}
    return {
        "full": {"single": {"seeds": seeds, "episodes": 1000, "eval_every": 50,
                            "eval_episodes": 100, "final_eval_episodes": 1000, **own}},
        "quick": {"single": {"seeds": 1, "episodes": 60, "eval_every": 20, "eval_episodes": 10,
                             "final_eval_episodes": 50, **own}},
    }  # fmt: skip


THESIS_DDPG = RLTable(**{
    "name": "thesis-ddpg",
    "title": "Diagnosis: the thesis's DDPG, one unpublished detail at a time (RBF reward)",
    # The diagnosis written from these results (in the output directory): the report shows it
    # above the tables.
    "notes": "diagnosis.md",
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
        # the combination the one-factor rows point to (chosen before its runs): the critic kept
        # inside the returns' range, and a reward that pays the target's precision
        "bounds-scale-100": {"agent": {"value_bounds": [0.0, 1.0]}, "distance_scale": 100.0},
        # after torque-half's first seed: the torque limit's dose, and with the bounded critic
        "torque-quarter": {"court": {"max_torque": 15000.0}},
        "bounds-torque-half": {"agent": {"value_bounds": [0.0, 1.0]},
                               "court": {"max_torque": 30000.0}},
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
        "bounds-scale-100": "critic targets clipped to [0, 1] + RBF distance / 100 px",
        "torque-quarter": "racket torque a quarter",
        "bounds-torque-half": "critic targets clipped to [0, 1] + racket torque halved",
        "serve": "Serve", "counter": "Counter", "smash": "Smash",
    },
    "profiles": _own_seeds_profiles(TUNING_SEED, 2, TUNING_EPISODES),
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR", "AR", "median_error", "SR_80", "target_slope", "stability",
                "q_overestimate_late", "saturated_late"],
    "curve": "SR",
    "figures": {"learning_curves": True},
    # Table 4.1's RBF row.
    "thesis": {"serve": {"thesis": _m(100.0, 0, 100.0, 0, 95.5, 1.4)},
               "counter": {"thesis": _m(99.8, 0.3, 94.7, 2.4, 37.0, 7.1)},
               "smash": {"thesis": _m(100.0, 0, 83.0, 1.8, 44.6, 7.5)}},
})  # fmt: skip

# The thesis's system as its author ran it (issue 56): the thesis preset (the author's world,
# rules, rewards and episode end; tennis2d.envs.thesis), the author's DDPG (thesis_ddpg) and
# protocol: 1,000 episodes, a validation of 30 fresh episodes every 10, the best model by its
# validation return, 1,000 evaluation episodes (main_rl.py l. 63-115, 554). The author trains
# 30 seeds and reports the 5 with the highest best validation return (utils.py l. 120-133);
# this table trains the RBF row at 30 seeds (the linear and polynomial rows at 10) and reports
# both: all seeds, and the top 5. Seeds 0-29 and the protocol's evaluation episodes (reset
# seeds 0-999), as every thesis row here; nothing was chosen on them.
THESIS_PRESET = {"algo": "thesis_ddpg", "preset": "thesis", "style": "fe", "select_by": "AR"}
TABLE_4_1_THESIS = RLTable(**{
    "name": "table-4.1-thesis",
    "title": "Table 4.1 under the thesis preset: the author's system, DDPG and protocol "
             "(HR / NPR / SR, %)",
    "protocol": "single",
    "in_all": False,  # 150 runs of about 10 CPU-minutes: not the main job's
    "fixed": THESIS_PRESET,
    "curve": "SR",
    "groups": {"serve": {"task": "serve"}, "counter": {"task": "counter"},
               "smash": {"task": "smash"}},
    "rows": {"linear": {"reward": "linear", "max_seeds": 10},
             "polynomial": {"reward": "polynomial", "max_seeds": 10},
             "rbf": {"reward": "rbf"},
             # the author's protocol: each row's 5 seeds with the highest best validation return
             **{f"{shape}-top5": {"top_of": shape, "top": 5}
                for shape in ("linear", "polynomial", "rbf")}},
    "labels": {"linear": "Linear", "polynomial": "Polynomial", "rbf": "RBF",
               "linear-top5": "Linear, top 5 by validation",
               "polynomial-top5": "Polynomial, top 5 by validation",
               "rbf-top5": "RBF, top 5 by validation",
               "serve": "Serve", "counter": "Counter", "smash": "Smash"},
    "profiles": {
        "full": {"single": {"seeds": 30, "episodes": 1000, "eval_every": 10,
                            "eval_episodes": 30, "eval_fresh": True,
                            "final_eval_episodes": 1000}},
        "quick": {"single": {"seeds": 1, "episodes": 40, "eval_every": 10, "eval_episodes": 5,
                             "eval_fresh": True, "final_eval_episodes": 50}},
    },
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR", "AR"],
    # The thesis's figures are its top 5 of 30: beside the top-5 rows.
    "thesis": {group: {f"{row}-top5": numbers for row, numbers in rows.items()}
               for group, rows in TABLE_4_1.thesis.items()},
    # Read on all seeds, and on each row's top 5 (the thesis's own figures).
    "claims": [
        Claim(f"RBF beats {shape}{label}", g, f"rbf{sfx}", f"{shape}{sfx}")
        for sfx, label in (("", ""), ("-top5", " (top 5)"))
        for shape in ("linear", "polynomial") for g in ("serve", "counter", "smash")
    ] + [
        Claim(f"Serve is easy{label}", "serve", f"rbf{sfx}", f"rbf{sfx}", worse_group=g)
        for sfx, label in (("", ""), ("-top5", " (top 5)")) for g in ("counter", "smash")
    ],
})  # fmt: skip

# Which details matter (issue 56): from the full thesis preset, one detail at a time reverted
# to -v1's, on tuning seeds and episodes of its own (nothing reported elsewhere). The seed
# selection's part (top 5 of 30 against all seeds) is read on table-4.1-thesis's own rows.
THESIS_ABLATION = RLTable(**{
    "name": "thesis-ablation",
    "title": "Which details matter: the thesis preset with one detail of -v1 at a time (RBF)",
    "protocol": "single",
    "in_all": False,  # a study, not a thesis table
    "fixed": {**THESIS_PRESET, "reward": "rbf"},
    "curve": "SR",
    "groups": {"serve": {"task": "serve"}, "counter": {"task": "counter"}},
    "rows": {
        "preset": {},
        "v1-target": {"env_options": {"target_range": [440.0, 760.0]}},
        "v1-reward": {"env_options": {"reward_form": "v1"}},
        "v1-episode-end": {"env_options": {"short_episodes": False}},
        "v1-learner": {"algo": "ddpg"},  # the published settings, our choices where silent
        # -v1's environment whole (physics, control step, target, reward and end together):
        # the author's learner and protocol in our system
        "v1-environment": {"preset": None},
    },
    "labels": {"preset": "the thesis preset (the author's system, DDPG, protocol)",
               "v1-target": "-v1's target range (440-760 px)",
               "v1-reward": "-v1's reward (landing x, / 400 px)",
               "v1-episode-end": "-v1's episode end (the point goes on after the hit)",
               "v1-learner": "-v1's DDPG (published settings, our choices where silent)",
               "v1-environment": "-v1's environment, the author's DDPG and protocol",
               "serve": "Serve", "counter": "Counter"},
    "profiles": {
        "full": {"single": {"seeds": 5, "first_seed": TUNING_SEED, "episodes": 1000,
                            "eval_every": 10, "eval_episodes": 30, "eval_fresh": True,
                            "final_eval_episodes": 1000, "final_eval_seed": TUNING_EPISODES}},
        "quick": {"single": {"seeds": 1, "first_seed": TUNING_SEED, "episodes": 40,
                             "eval_every": 10, "eval_episodes": 5, "eval_fresh": True,
                             "final_eval_episodes": 50, "final_eval_seed": TUNING_EPISODES}},
    },
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR", "AR"],
})  # fmt: skip


# Held-out figures of our agents (issue 34): the shipped agents' settings, frozen, trained on
# fresh seeds (5-9) that no study used and scored on evaluation episodes that no selection,
# calibration or tuning played (reset seeds 7,000,000 and up; the studies used 0-999 for final
# evaluations, 10**6 + i for periodic ones, 3,000,000 + i for tuning, 3·10**9 + ... for goal
# calibration). The shipped Serve and Counter agents are the calibrated row; Smash's the plain.
HELD_OUT_FIRST_SEED, HELD_OUT_EPISODES = 5, 7_000_000
HEADLINE = RLTable(**{
    "name": "headline",
    "title": "Our agents, held out: the shipped settings on fresh seeds and unseen episodes",
    "protocol": "single",
    "in_all": False,
    "held_out": True,
    "fixed": {**OURS_RELABEL, "algo": "sac", "reward": "rbf", "style": "fe"},
    "groups": {"serve": {"task": "serve"}, "counter": {"task": "counter"},
               "smash": {"task": "smash"}},
    "rows": {"sac-ours": {},
             "sac-ours-gp": {"goal_calibration": {"episodes": 1000, "fit_steps": 3000,
                                                  "model": "gp"}}},
    "labels": {"sac-ours": "SAC, our settings + relabeling",
               "sac-ours-gp": "SAC, our settings + relabeling, GP goal calibration",
               "serve": "Serve", "counter": "Counter", "smash": "Smash"},
    "profiles": _own_seeds_profiles(HELD_OUT_FIRST_SEED, 5, HELD_OUT_EPISODES),
    # Out of distribution as in Tables 7.1-7.2 (new extrapolation-set parameters every episode):
    # the goals read Counter's NPR and Smash's SR there.
    "evaluation_dynamics": {"in": None, "out": "extrapolation"},
    "evaluations": ["in", "out"],
    "metrics": ["HR", "NPR", "SR", "AR", "median_error", "SR_40", "SR_80", "target_slope"],
    "curve": "SR",
    "figures": {"learning_curves": True},
    # No thesis rows: the goals (issue 34) compare the row we ship for each task with the
    # thesis's best row there.
    "goals": [
        Goal("Serve", "serve", "sac-ours-gp", "SR", "in", 95.5, "Table 4.1, DDPG + RBF", 1.4),
        Goal("Counter, in distribution", "counter", "sac-ours-gp", "SR", "in", 53.2,
             "Table 7.1, DynARL + true dynamics", 3.5),
        Goal("Counter, out of distribution", "counter", "sac-ours-gp", "NPR", "out", 83.7,
             "Table 7.1, trained nonstationary", 3.1),
        Goal("Smash, out of distribution", "smash", "sac-ours", "SR", "out", 17.1,
             "Table 7.2, DynARL + true dynamics", 5.6),
    ],
})  # fmt: skip

# The rally's held-out figure: the shipped rally agent's row (Table 7.3's DynARL + true
# dynamics, one swing per return, SAC self-play, 40,000 rallies; about 12 CPU-hours a seed) on
# fresh seeds 5-7 and rallies from reset seed 7,000,000. Three seeds, not five: 36 CPU-hours,
# checkpointed across sessions.
HEADLINE_RALLY = RLTable(**{
    "name": "headline-rally",
    "title": "Our rally agent, held out: the shipped settings on fresh seeds and unseen rallies",
    "protocol": "rally",
    "in_all": False,
    "held_out": True,
    "fixed": {"algo": "ddpg", "task": "rally", "reward": "counter_hit"},
    "groups": {"rally": {}},
    "rows": {"dynarl-true-swing-self-play-sac-long": {
        k: v for k, v in TABLE_7_3.rows["dynarl-true-swing-self-play-sac-long"].items()
        if k != "profiles"}},
    "labels": {"dynarl-true-swing-self-play-sac-long":
               DYNARL_LABELS["dynarl-true-swing-self-play-sac-long"], "rally": "Multi-agent"},
    "profiles": {
        "full": {"rally": {**RL_PROFILES["full"]["rally"], "seeds": 3,
                           "first_seed": HELD_OUT_FIRST_SEED,
                           "final_eval_seed": HELD_OUT_EPISODES}},
        # a smoke test: 5 x 20 = 100 rallies
        "quick": {"rally": {**RL_PROFILES["quick"]["rally"], "seeds": 1, "episodes": 5,
                            "eval_every": 5, "first_seed": HELD_OUT_FIRST_SEED,
                            "final_eval_seed": HELD_OUT_EPISODES}},
    },
    "evaluation_dynamics": TABLE_7_3.evaluation_dynamics,
    "evaluations": ["in", "out"],
    "metrics": ["average_hits", "max_hits", "min_hits"],
    "figures": {"learning_curves": True},
    # No thesis rows: the goal compares it with the thesis's best rally row.
    "goals": [Goal("Rally, in distribution", "rally", "dynarl-true-swing-self-play-sac-long",
                   "average_hits", "in", 76.3, "Table 7.3, DynARL + L2CDM", 93.6,
                   note="ours acts once per return (one swing, not one action per control "
                        "step), trains 40,000 rallies against the thesis's 2,000, and its "
                        "rallies are capped at 200 s")],
})  # fmt: skip

SPECS: dict[str, RLTable | DynamicsTable] = {
    spec.name: spec
    for spec in (
        TABLE_4_1, TABLE_4_2, TABLE_5_1, TABLE_6_1, TABLE_7_1, TABLE_7_2, TABLE_7_3, CALIBRATION,
        AGENTS, THESIS_DDPG, TABLE_4_1_THESIS, THESIS_ABLATION, HEADLINE, HEADLINE_RALLY,
    )
}  # fmt: skip
