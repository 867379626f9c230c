#!/usr/bin/env bash
# Issue 20 §1 whole: the three loop settings × 3 seeds, SECONDS of training each, two runs at
# a time with one thread each (the same for every arm), then their report.
#   default   the run config's loop (2 envs, an update round every 2 env steps)
#   envs16    16 envs, a round every 16 steps (the sac-rooms recipe's loop)
#   envs32c   32 envs, a round every 32 steps, compiled (the fast-cpu-loop recipe)
#
#   benchmarks/loop_per_hour_all.sh ROOT [SECONDS] [REPORT_DIR]
#   benchmarks/loop_per_hour_all.sh runs/loop 3600 results/loop     # make results-loop
#
# Resumable: run it again after a kill; each run goes on from its last checkpoint.
set -euo pipefail
root=$1 seconds=${2:-3600} report=${3:-results/loop}
mkdir -p "$root"
arm_options() {
    case $1 in
        default) ;;
        envs16) echo "--envs 16 --set update_every=16" ;;
        envs32c) echo "--config fast-cpu-loop" ;;
    esac
}
export -f arm_options
for seed in 0 1 2; do
    for arm in default envs16 envs32c; do
        echo "$arm $seed"
    done
done | xargs -P 2 -L 1 bash -c \
    'benchmarks/loop_per_hour.sh "$0" "$1" '"$seconds"' '"$root"' $(arm_options "$0") \
        > '"$root"'/"$0-s$1.log" 2>&1'
python benchmarks/loop_per_hour_report.py "$root" --out "$report"
