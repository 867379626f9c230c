#!/usr/bin/env bash
# Keep the §1 runs (benchmarks/loop_per_hour.sh) that trained SECONDS and scored every slice:
# their slices.csv and evaluation JSONs, a few kB each, copied to KEEP/ARM-sSEED/ to commit.
# Run directories do not outlive this machine; benchmarks/loop_per_hour_all.sh copies KEEP
# back into its root first, so a new machine trains only the runs that are not kept.
#
#   benchmarks/loop_per_hour_keep.sh ROOT SECONDS KEEP
#   benchmarks/loop_per_hour_keep.sh runs/loop 3600 results/loop/runs
set -euo pipefail
root=$1 seconds=$2 keep=$3
finished() {  # $1: a run folder; true when its slices reach SECONDS, each scored in both modes
    local at
    [[ -f "$1/slices.csv" ]] || return 1
    for at in $(tail -n +2 "$1/slices.csv" | cut -d, -f1); do
        [[ -f "$1/eval_${at}_mean.json" && -f "$1/eval_${at}_sampled.json" ]] || return 1
    done
    [[ -n ${at:-} ]] && (( at >= seconds ))
}
for folder in "$root"/*/; do
    folder=${folder%/}
    finished "$folder" || continue
    mkdir -p "$keep/${folder##*/}"
    cp "$folder/slices.csv" "$folder"/eval_*.json "$keep/${folder##*/}/"
    echo "kept ${folder##*/}"
done
