#!/usr/bin/env bash
# Issue 20 §1 whole: the three loop settings × 3 seeds, SECONDS of training each, JOBS runs at
# a time (default 2, benchmarks/job_queue.sh) with one thread each, then their report.
#   default   the run config's loop (2 envs, an update round every 2 env steps)
#   envs16    16 envs, a round every 16 steps (the sac-rooms recipe's loop)
#   envs32c   32 envs, a round every 32 steps, compiled (the fast-cpu-loop recipe)
#
#   benchmarks/loop_per_hour_all.sh ROOT [SECONDS] [REPORT_DIR]
#   benchmarks/loop_per_hour_all.sh runs/loop 3600 results/loop     # make results-loop
#
# Resumable: run it again after a kill; each run goes on from its last checkpoint. The runs
# finished on another machine, kept in REPORT_DIR/runs (benchmarks/kept_runs.sh), are
# copied in first and not trained again.
set -euo pipefail
root=$1 seconds=${2:-3600} report=${3:-results/loop}
mkdir -p "$root"
[[ -d "$report/runs" ]] && benchmarks/kept_runs.sh restore "$report/runs" "$root"
declare -A options=([default]="" [envs16]="--envs 16 --set update_every=16"
                    [envs32c]="--config fast-cpu-loop")
for seed in 0 1 2; do
    for arm in default envs16 envs32c; do
        echo "benchmarks/loop_per_hour.sh $arm $seed $seconds $root ${options[$arm]}"
    done
done | benchmarks/job_queue.sh "$root/logs" || failed=$?  # keep what did finish
benchmarks/kept_runs.sh keep "$root" "$report/runs"
python benchmarks/loop_per_hour_report.py "$root" --out "$report"
exit "${failed:-0}"
