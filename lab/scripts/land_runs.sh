#!/usr/bin/env bash
# Stage what a sweep has finished in one table, safely while the sweep goes on; then `git commit`.
#
#   lab/scripts/land_runs.sh TABLE      # e.g. headline-rally, table-7.2, author-reference
#
# 1. each finished run not yet committed (a result.json git does not track): its directory,
#    never a checkpoint (a part-way run's are un-ignored by carry_checkpoints.py, and a run that
#    finished since the carrier's last pass still un-ignores them);
# 2. the table's report rewritten from its finished runs (`reproduce --report-only`), the page
#    of verdicts, the README's headline table (a held-out table) and the compute plan in
#    results/README.md;
# 3. the tests that check those files against each other.
# Never `git add results/TABLE`: it would take the part-way runs' directories and checkpoints.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ $# -eq 1 ] || { echo "usage: lab/scripts/land_runs.sh TABLE" >&2; exit 2; }
table=$1
[ -d "results/$table/runs" ] || { echo "no results/$table/runs" >&2; exit 2; }
bin=.venv/bin
"$bin/python" lab/scripts/carry_checkpoints.py >/dev/null  # finished runs' checkpoints ignored again
added=0
for dir in "results/$table"/runs/*/; do
    dir=${dir%/}
    [ -f "$dir/result.json" ] || continue
    git ls-files --error-unmatch "$dir/result.json" >/dev/null 2>&1 && continue
    git add -- "$dir" ":(exclude)$dir/*.pt"
    added=$((added + 1))
done
echo "$table: $added finished run(s) staged"
if git diff --cached --name-only | grep -q '\.pt$'; then
    git diff --cached --name-only | grep '\.pt$' | xargs git restore --staged --
    echo "error: a checkpoint was staged (unstaged again); nothing else changed" >&2
    exit 1
fi
if [ "$table" != author-reference ]; then
    "$bin/tennis2d" reproduce "$table" --profile full --out "results/$table" --report-only >/dev/null
fi
case $table in author-reference|table-4.1-thesis)  # the author's code beside the preset
    "$bin/python" lab/scripts/reference_report.py >/dev/null
    git add -- results/author-reference ;;
esac
"$bin/tennis2d" verdicts --root results >/dev/null
"$bin/python" lab/scripts/readme_headline.py  # the headline and the claims tables
"$bin/python" lab/scripts/compute_plan.py --update results/README.md >/dev/null
git add -- results/verdicts.md results/README.md README.md
for f in "results/$table/report.md" "results/$table/results.json"; do
    if [ -e "$f" ]; then git add -- "$f"; fi
done
for f in "results/$table"/*.png "results/$table/statistics-cache.json"; do
    if [ -e "$f" ]; then git add -- "$f"; fi
done
"$bin/python" -m pytest -q -p no:cacheprovider lab/tests/test_main_job.py \
    lab/tests/test_analysis_scripts.py lab/tests/test_verdicts.py
git status --short | grep -v '^??' || true
echo "staged; read the report's changes (git diff --cached), then git commit"
