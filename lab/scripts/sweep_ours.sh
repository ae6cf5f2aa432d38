#!/bin/sh
# The rest of issue 34's full protocol, in priority order: Table 5.1's rows for our agent
# (18 runs, ~1.3 CPU-hours: its single-step styles are one decision an episode); the held-out
# rally's seeds; our agent's other rows the issue names (Table 7.2, Table 7.3's vanilla and
# true dynamics); then those our claims also compare (Table 4.2's two rewards, Table 7.3's
# learned models).
# results/README.md has the plan and its costs. Start it twice, one core each, with the
# checkpoint carrier beside them:
#
#   nohup lab/scripts/sweep_ours.sh > sweep-a.log 2>&1 &
#   sleep 5; nohup lab/scripts/sweep_ours.sh > sweep-b.log 2>&1 &
#   nohup .venv/bin/python lab/scripts/carry_checkpoints.py --every 120 > carry.log 2>&1 &
#
# Both walk the same list: a run holds a lock while it trains, so the second process skips a
# run the first is training and takes the next (a report written while the other still trains
# lists that run as held; one written after it finished has it); finished runs are skipped,
# part-way runs continue from their checkpoints. Rewrite a table's report from every finished
# run with `tennis2d reproduce TABLE --profile full --out results/TABLE --report-only`.
cd "$(dirname "$0")/../.." || exit 1
T=.venv/bin/tennis2d
$T reproduce table-5.1 --profile full --out results/table-5.1 --workers 1 \
  --only '*-sac-ours-seed[012]'
$T reproduce headline-rally --profile full --out results/headline-rally --workers 1
$T reproduce table-7.2 --profile full --out results/table-7.2 --workers 1 \
  --only 'smash-*sac-ours-seed[012]'
$T reproduce table-7.3 --profile full --out results/table-7.3 --workers 1 \
  --only 'rally-swing-self-play-sac-seed[012],rally-dynarl-true-swing-self-play-sac-seed[012]'
$T reproduce table-4.2 --profile full --out results/table-4.2 --workers 1 \
  --only 'rally-counter_hit-self-play-sac-seed[012],rally-drop-self-play-sac-seed[012]'
$T reproduce table-7.3 --profile full --out results/table-7.3 --workers 1 \
  --only 'rally-dynarl-dm-swing-self-play-sac-seed[012],rally-dynarl-l2cdm-swing-self-play-sac-seed[012]'
