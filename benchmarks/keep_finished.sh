#!/usr/bin/env bash
# Keep the finished measurements of ROOT to commit: each folder ROOT/NAME holding a
# `finished` file (which issue 20's measurement scripts write last) is copied to KEEP/NAME,
# all but its run directory (checkpoints and replay, up to GBs) and its links (map folders,
# made again where it runs). Run directories do not outlive this machine; the *_all.sh
# scripts copy KEEP back into ROOT first, so a new machine redoes only what is not kept.
#
#   benchmarks/keep_finished.sh ROOT KEEP
#   benchmarks/keep_finished.sh runs/loop results/loop/runs
set -euo pipefail
root=$1 keep=$2
for folder in "$root"/*/; do
    folder=${folder%/} name=$(basename "${folder%/}")
    [[ -f "$folder/finished" ]] || continue
    (cd "$folder" && find . -path ./run -prune -o -type f -print) | while read -r file; do
        mkdir -p "$keep/$name/$(dirname "$file")"
        cp "$folder/$file" "$keep/$name/$file"
    done
    echo "kept $name"
done
