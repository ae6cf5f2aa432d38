"""The thesis's tables as data: which runs, under which profiles, with the thesis's numbers.

A spec names its runs by a grid (variants × seeds) and a profile (``full``: the thesis's
protocol; ``quick``: a reduced one for a few minutes on 2 cores). The runner and the reports
read these; nothing here runs anything.
"""

from __future__ import annotations

from typing import Any

__all__ = ["SPECS", "TABLE_6_1"]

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

SPECS: dict[str, dict[str, Any]] = {spec["name"]: spec for spec in (TABLE_6_1,)}
