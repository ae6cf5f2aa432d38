"""What the thesis's own AR, NPR and SR say about its RBF reward's distance scale.

The thesis pays the RBF reward ``exp(-d²)`` once, at a landing right of the net, and reports AR
(the mean reward over all episodes) beside NPR and SR for Tables 5.1, 7.1 and 7.2. An episode
that passes the net and misses the target earns at most what a success does and, with our
``d = error / 400``, at least ``exp(-(360 / 400)²) = 0.445`` (no landing right of the net is
farther than 360 px from a target in [440, 760]). So ``(AR − SR) / (NPR − SR)`` bounds from
above the mean reward of the net passes that missed (a success earns at most 1); a row where
that bound is below 0.445 cannot have been scored with our scale, unless many of its net passes
earned nothing (a ball that flew out). Prints one line per thesis row::

    .venv/bin/python lab/scripts/thesis_ar.py
"""

from __future__ import annotations

import math

from tennis2d_lab.experiments.specs import SPECS

FLOOR = math.exp(-((360.0 / 400.0) ** 2))  # the least a landing earns with d = error / 400


def rows() -> list[tuple[str, str, str, float, float, float, float]]:
    """(table, group, row and evaluation, NPR, SR, AR, the misses' mean reward at most)."""
    out = []
    for name in ("table-5.1", "table-7.1", "table-7.2"):
        for group, by_row in SPECS[name].thesis.items():
            for row, cells in by_row.items():
                evaluations = cells if "HR" not in cells else {"in": cells}
                for ev, m in evaluations.items():
                    if "AR" not in m:
                        continue
                    npr, sr, ar = m["NPR"][0] / 100, m["SR"][0] / 100, m["AR"][0]
                    misses = (ar - sr) / (npr - sr)
                    out.append((name, group, f"{row} ({ev})", npr, sr, ar, misses))
    return out


def main() -> None:
    print(f"a net pass that misses earns at least {FLOOR:.3f} with d = error / 400")
    print("(the last two columns: the miss distance that earns that reward, px, if every miss")
    print(" earned it, with d = error / 400 and with d = error / 100)")
    header = ("table", "task", "row", "NPR", "SR", "AR", "misses' mean reward, at most",
              "px at /400", "px at /100")  # fmt: skip
    print("| " + " | ".join(header) + " |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, group, row, npr, sr, ar, misses in rows():
        flag = " (below the floor)" if misses < FLOOR else ""
        at = [scale * math.sqrt(-math.log(misses)) for scale in (400.0, 100.0)]
        print(f"| {name} | {group} | {row} | {npr:.3f} | {sr:.3f} | {ar:.2f} | "
              f"{misses:.2f}{flag} | {at[0]:.0f} | {at[1]:.0f} |")  # fmt: skip


if __name__ == "__main__":
    main()
