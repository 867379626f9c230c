#!/usr/bin/env bash
# Issue 20 §2's checkpoint-choice arm whole: benchmarks/rooms_checkpoint_choice.sh for seeds
# 0-2, JOBS at a time (default 2, benchmarks/job_queue.sh), then one table of the chosen and
# the final checkpoints on the twelve held-out maps (both action modes, with and without the
# escape rules) in REPORT_DIR.
#
#   benchmarks/rooms_checkpoint_choice_all.sh ROOT [STEPS] [REPORT_DIR]
#   benchmarks/rooms_checkpoint_choice_all.sh runs/rooms-choice 350000 results/rooms-choice
#
# Resumable: run it again after a kill. What another machine finished, kept in
# REPORT_DIR/runs (benchmarks/kept_runs.sh), is copied in first and not redone.
set -euo pipefail
root=$1 steps=${2:-350000} report=${3:-results/rooms-choice}
mkdir -p "$root"
[[ -d "$report/runs" ]] && benchmarks/kept_runs.sh restore "$report/runs" "$root"
for seed in 0 1 2; do
    echo "FINAL=1 benchmarks/rooms_checkpoint_choice.sh $seed $root $steps"  # both: the choice
done | benchmarks/job_queue.sh "$root/logs" || failed=$?  # keep what did finish
mkdir -p "$report"
benchmarks/kept_runs.sh keep "$root" "$report/runs"
python benchmarks/corpus_table.py "$root"/s*/{best,final}/*.json > "$report/table.md"
exit "${failed:-0}"
