#!/usr/bin/env bash
# A learned agent on the twelve held-out rl-cpp maps with and without the escape rules
# (lirl eval --escape-when-stuck N, --sample-when-stalled S; issue 20 §2): the mean action
# (one episode per map from seed 0) plain, with the collision rule and with both rules;
# sampled actions (SAMPLED episodes per map from seed 0) plain and with the collision rule
# (the stall rule samples, which sampled actions already do).
#
#   benchmarks/escape_when_stuck.sh OUT [AGENT] [N] [S]
#   benchmarks/escape_when_stuck.sh runs/escape pretrained:sac-rooms 5 20
#   python benchmarks/corpus_table.py runs/escape/*.json
#
# Writes OUT/{mean_plain,mean_escape,mean_escape_stall,sampled_plain,sampled_escape}.json
# (lirl eval --json), one line each in OUT/runs.csv with the machine's load when it started.
set -euo pipefail
out=$1
agent=${2:-pretrained:sac-rooms}
after=${3:-5}
stalled=${4:-20}
SAMPLED=${SAMPLED:-3}
MAPS=${MAPS:-../shared/maps/rl-cpp}
mkdir -p "$out/held-out"
for name in train_1_4 train_2_7 train_2_8 train_3_6 train_4_1 train_4_2 train_4_3 train_4_4 \
    train_4_5 train_4_6 train_4_7 train_4_8; do
    ln -sf "$(realpath "$MAPS/$name.png")" "$out/held-out/$name.png"
done
[[ -f "$out/runs.csv" ]] || echo "file,agent,load1,started_at" > "$out/runs.csv"
for arm in mean_plain mean_escape mean_escape_stall sampled_plain sampled_escape; do
    mode=${arm%%_*} rule=${arm#*_}
    file="$out/$arm.json"
    [[ -f "$file" ]] && continue
    args=(--agent "$agent" --maps "$out/held-out" --meters-per-pixel 0.0375 --preset rl-cpp
          --seed 0 --workers 1 --quiet --json "$file.part")
    if [[ $mode == mean ]]; then args+=(--episodes 1); else args+=(--episodes "$SAMPLED" --stochastic); fi
    if [[ $rule == escape* ]]; then args+=(--escape-when-stuck "$after"); fi
    if [[ $rule == escape_stall ]]; then args+=(--sample-when-stalled "$stalled"); fi
    echo "$(basename "$file"),$agent,$(cut -d' ' -f1 /proc/loadavg),$(date -Is)" >> "$out/runs.csv"
    lirl eval "${args[@]}" > /dev/null
    mv "$file.part" "$file"
done
