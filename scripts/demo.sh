#!/usr/bin/env bash
# The main job on a small default: every thesis table built so far at the `quick` profile
# (Tables 4.1, 4.2, 5.1, 6.1, 7.1-7.3), each report in results/quick/<table>/report.md and an
# index in results/quick/README.md. Finished runs (runs/*/result.json) are skipped, so this
# resumes where it stopped; delete results/quick (or pass --out elsewhere) to run it all again
# (116 RL runs: 1 h 52 min on 2 cores, measured 2026-12-14; 12 fewer since 2026-12-23). Extra arguments go to `tennis2d reproduce`.
source "$(dirname "$0")/_venv.sh"
tennis2d reproduce all --profile quick --out results/quick "$@"
