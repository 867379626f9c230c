#!/usr/bin/env bash
# Issue 20 §3 whole: the four collision terms × 3 seeds (benchmarks/office_collision_arms.sh),
# JOBS runs at a time (default 2, benchmarks/job_queue.sh), then their table in
# REPORT_DIR/table.md.
#
#   benchmarks/office_collision_all.sh ROOT [STEPS] [REPORT_DIR]
#   benchmarks/office_collision_all.sh runs/office-collision 350000 results/office-collision
#
# Resumable: run it again after a kill. What another machine finished, kept in
# REPORT_DIR/runs (benchmarks/kept_runs.sh), is copied in first and not redone.
set -euo pipefail
root=$1 steps=${2:-350000} report=${3:-results/office-collision}
mkdir -p "$root"
[[ -d "$report/runs" ]] && benchmarks/kept_runs.sh restore "$report/runs" "$root"
for seed in 0 1 2; do
    for arm in penalty ends share free; do
        echo "benchmarks/office_collision_arms.sh $arm $seed $root $steps"
    done
done | benchmarks/job_queue.sh "$root/logs" || failed=$?  # keep what did finish
mkdir -p "$report"
benchmarks/kept_runs.sh keep "$root" "$report/runs"
python benchmarks/office_collision_table.py "$root" > "$report/table.md"
exit "${failed:-0}"
