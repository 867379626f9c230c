#!/usr/bin/env bash
# A learned agent on the twelve held-out rl-cpp maps with and without the escape rule
# (lirl eval --escape-when-stuck N, issue 20 §2): the mean action (one episode per map from
# seed 0) and sampled actions (SAMPLED episodes per map from seed 0), each plain and with
# the rule.
#
#   benchmarks/escape_when_stuck.sh OUT [AGENT] [N]
#   benchmarks/escape_when_stuck.sh runs/escape pretrained:sac-rooms 5
#   python benchmarks/corpus_table.py runs/escape/*.json
#
# Writes OUT/{mean,sampled}_{plain,escape}.json (lirl eval --json), one line each in
# OUT/runs.csv with the machine's load when it started.
set -euo pipefail
out=$1
agent=${2:-pretrained:sac-rooms}
after=${3:-5}
SAMPLED=${SAMPLED:-3}
MAPS=${MAPS:-../shared/maps/rl-cpp}
mkdir -p "$out/held-out"
for name in train_1_4 train_2_7 train_2_8 train_3_6 train_4_1 train_4_2 train_4_3 train_4_4 \
    train_4_5 train_4_6 train_4_7 train_4_8; do
    ln -sf "$(realpath "$MAPS/$name.png")" "$out/held-out/$name.png"
done
[[ -f "$out/runs.csv" ]] || echo "file,agent,load1,started_at" > "$out/runs.csv"
for mode in mean sampled; do
    for rule in plain escape; do
        file="$out/${mode}_${rule}.json"
        [[ -f "$file" ]] && continue
        args=(--agent "$agent" --maps "$out/held-out" --meters-per-pixel 0.0375 --preset rl-cpp
              --seed 0 --workers 1 --quiet --json "$file.part")
        if [[ $mode == mean ]]; then args+=(--episodes 1); else args+=(--episodes "$SAMPLED" --stochastic); fi
        if [[ $rule == escape ]]; then args+=(--escape-when-stuck "$after"); fi
        echo "$(basename "$file"),$agent,$(cut -d' ' -f1 /proc/loadavg),$(date -Is)" >> "$out/runs.csv"
        lirl eval "${args[@]}" > /dev/null
        mv "$file.part" "$file"
    done
done
