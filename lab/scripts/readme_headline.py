"""Write (or check) the README's headline table from the files its figures come from.

    .venv/bin/python lab/scripts/readme_headline.py           # rewrite the table in README.md
    .venv/bin/python lab/scripts/readme_headline.py --check   # exit 1 when README.md differs

The table (``verdicts.headline_table``) sits between two HTML comments in the README, so a
figure there is always its file's: the heuristic's and the shipped agents' evaluations under
``results/evaluation/`` and the held-out goals in ``results/headline*/results.json``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tennis2d.files import write_text_atomic
from tennis2d_lab.experiments.verdicts import collect, headline_table, systems_table

REPO = Path(__file__).resolve().parents[2]
BEGIN = "<!-- headline table: lab/scripts/readme_headline.py writes it from its files -->"
END = "<!-- end of the headline table -->"
CLAIMS_BEGIN = "<!-- claims table: lab/scripts/readme_headline.py writes it from verdicts -->"
CLAIMS_END = "<!-- end of the claims table -->"


def claims_summary(root: Path) -> list[str]:
    """Table 4.1's claims by system and the page's verdicts by learner (the verdicts page has
    the rule and every comparison)."""
    return systems_table(collect(root)[0])


def _replaced(readme: str, begin: str, end: str, lines: list[str]) -> str:
    head, found, rest = readme.partition(begin)
    _, found_end, tail = rest.partition(end)
    if not found or not found_end:
        raise ValueError(f"the README has no {begin!r} ... {end!r} block")
    return head + begin + "\n" + "\n".join(lines) + "\n" + end + tail


def with_table(readme: str, root: Path) -> str:
    """``readme`` with the headline and the claims tables (between their markers) rewritten
    from the files under ``root``."""
    readme = _replaced(readme, BEGIN, END, headline_table(root))
    return _replaced(readme, CLAIMS_BEGIN, CLAIMS_END, claims_summary(root))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when README.md differs")
    parser.add_argument("--readme", type=Path, default=REPO / "README.md")
    parser.add_argument("--root", type=Path, default=REPO / "results")
    args = parser.parse_args(argv)
    text = args.readme.read_text()
    wanted = with_table(text, args.root)
    if args.check:
        if wanted != text:
            print(f"{args.readme}: the headline table differs from its files; run "
                  "lab/scripts/readme_headline.py", file=sys.stderr)  # fmt: skip
            return 1
        return 0
    if wanted != text:
        write_text_atomic(args.readme, wanted)
    return 0


if __name__ == "__main__":
    sys.exit(main())
