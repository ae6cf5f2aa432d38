#!/usr/bin/env bash
# The main job on a small default: the heuristic and random policies on every task, metrics and
# a GIF per task into results/demo/ (≈ 4 minutes on 2 cores). Extra arguments go to `tennis2d demo`.
source "$(dirname "$0")/_venv.sh"
tennis2d demo --out results/demo --episodes 50 --rally-episodes 3 "$@"
