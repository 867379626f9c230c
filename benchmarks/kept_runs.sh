#!/usr/bin/env bash
# Issue 20's finished measurement runs, kept to commit and brought back on another machine.
# A run folder ROOT/NAME is finished when it holds `finished` (which the measurement
# scripts write last, with the settings it finished with: finished_stamp.sh).
#
#   benchmarks/kept_runs.sh keep ROOT KEEP      each finished ROOT/NAME into KEEP/NAME, all
#                                               but its run directory (checkpoints and replay,
#                                               up to GBs) and its links (map folders)
#   benchmarks/kept_runs.sh restore KEEP ROOT   each KEEP/NAME that ROOT has not finished into
#                                               ROOT/NAME (replacing an unfinished one), so a
#                                               new machine redoes only what is not kept
#   benchmarks/kept_runs.sh keep runs/loop results/loop/runs
set -euo pipefail
action=$1 from=$2 to=$3
for folder in "$from"/*/; do
    folder=${folder%/} name=$(basename "${folder%/}")
    [[ -f "$folder/finished" ]] || continue
    case $action in
        keep)
            (cd "$folder" && find . -path ./run -prune -o -type f -print) | while read -r file; do
                mkdir -p "$to/$name/$(dirname "$file")"
                cp "$folder/$file" "$to/$name/$file"
            done
            echo "kept $name" ;;
        restore)
            [[ -f "$to/$name/finished" ]] && continue
            rm -rf "${to:?}/$name"
            mkdir -p "$to"
            cp -R "$folder" "$to/$name"
            echo "restored $name" ;;
        *) echo "kept_runs.sh: unknown action '$action': keep or restore" >&2; exit 2 ;;
    esac
done
