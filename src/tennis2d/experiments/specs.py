"""The thesis's tables as data: which runs, under which profiles, with the thesis's numbers.

A spec names its runs by a grid (variants × seeds) and a profile (``full``: the thesis's
protocol; ``quick``: a reduced one for a few minutes on 2 cores). The runner and the reports
read these; nothing here runs anything.
"""

from __future__ import annotations

from typing import Any

__all__ = ["RL_PROFILES", "SPECS", "TABLE_4_1", "TABLE_4_2", "TABLE_5_1", "TABLE_6_1"]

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
    "rows": {"linear": {"reward": "linear"}, "polynomial": {"reward": "polynomial"},
             "rbf": {"reward": "rbf"}},
    "labels": {"linear": "Linear", "polynomial": "Polynomial", "rbf": "RBF",
               "serve": "Serve", "counter": "Counter", "smash": "Smash"},
    "evaluations": ["in"],
    "metrics": ["HR", "NPR", "SR"],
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

TABLE_4_2: dict[str, Any] = {
    "name": "table-4.2",
    "kind": "rl",
    "title": "Table 4.2: independent multi-agent DDPG in the rally, by reward function",
    "protocol": "rally",
    "fixed": {"algo": "ddpg", "task": "rally"},
    "groups": {"rally": {}},
    "rows": {"drop": {"reward": "drop"}, "counter_hit": {"reward": "counter_hit"}},
    "labels": {"drop": "Drop", "counter_hit": "Counter-hit", "rally": "Multi-agent"},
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
    "rows": {"fe": {"style": "fe"}, "he": {"style": "he"}, "sfe": {"style": "sfe"},
             "she": {"style": "she"}},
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

SPECS: dict[str, dict[str, Any]] = {
    spec["name"]: spec for spec in (TABLE_4_1, TABLE_4_2, TABLE_5_1, TABLE_6_1)
}
