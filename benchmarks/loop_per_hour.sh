#!/usr/bin/env bash
# Coverage per hour of wall-clock for one training-loop setting (issue 20 §1).
#
# Trains SAC from scratch on the rooms curriculum (benchmarks/curricula/rl_cpp_rooms.toml,
# rl-cpp robot) in slices of SLICE seconds of training (the run's total_seconds: training
# seconds summed over resumes), and after each slice scores the newest checkpoint on the
# four held-out rl-cpp maps with the mean action and with sampled actions (one episode
# each, seed 0, capped at EVAL_STEPS steps). Training and evaluation alternate in this one
# process, so a run never competes with its own scoring. Resumable: run it again after a
# kill and it goes on from the run's last checkpoint to the same slice boundaries, scoring
# any slice whose scoring was cut short. A run checkpoints only at its slices' ends, so
# every setting pays the same checkpoint cost per hour (a checkpoint holds the replay, up to
# 1.3 GB: every 20,000 steps it would cost the 480-steps/s loop 15 times what it costs the
# default one), and a kill loses at most one slice of training, not its accounting.
set -euo pipefail
arm=$1 seed=$2 total=$3 root=$4
shift 4
SLICE=${SLICE:-600}
EVAL_STEPS=${EVAL_STEPS:-3000}
MAPS=${MAPS:-../shared/maps/rl-cpp}
out="$root/$arm-s$seed"
source "$(dirname "$0")/finished_stamp.sh"
stamp="train_seconds=$total slice=$SLICE eval_steps=$EVAL_STEPS options=${*:-none}"
refuse_other_finish "$out" "$stamp"
mkdir -p "$out/held-out"
for name in train_1_4 train_2_7 train_2_8 train_3_6; do
    ln -sf "$(realpath "$MAPS/$name.png")" "$out/held-out/$name.png"
done
run="$out/run"
[[ -f "$out/slices.csv" ]] || echo "train_seconds,env_steps,load1,finished_at" > "$out/slices.csv"

evaluate() {  # the newest checkpoint after $1 training seconds, each action mode not yet scored
    for mode in mean sampled; do
        json="$out/eval_$1_${mode}.json"
        [[ -f $json ]] && continue
        flag=(); [[ $mode == sampled ]] && flag=(--stochastic)
        lirl eval --agent "$run" --maps "$out/held-out" --meters-per-pixel 0.0375 \
            --preset rl-cpp --episodes 1 --seed 0 --max-steps "$EVAL_STEPS" --quiet \
            "${flag[@]}" --json "$json"
    done
}

done_s=$(( ($(wc -l < "$out/slices.csv") - 1) * SLICE ))
(( done_s > 0 )) && evaluate "$done_s"  # killed between a slice and its scoring
while (( done_s < total )); do
    done_s=$(( done_s + SLICE ))
    if [[ -d "$run/checkpoints" ]]; then
        lirl train --resume "$run" --set total_seconds="$done_s" --no-progress
    else
        lirl train --agent sac --map "$MAPS/train_2_8.png" --meters-per-pixel 0.0375 \
            --preset rl-cpp --set curriculum=benchmarks/curricula/rl_cpp_rooms.toml \
            --steps 100000000 --set learning_starts=2000 --set checkpoint_every=1000000000 \
            --set eval_every=100000000 --seed "$seed" --set total_seconds="$done_s" \
            --out "$run" --no-progress "$@"
    fi
    newest=$(ls "$run/checkpoints" | grep -E '^step_[0-9]+$' | sort | tail -n 1)
    steps=$((10#${newest#step_}))  # the checkpoint the slice ended with
    echo "$done_s,$steps,$(cut -d' ' -f1 /proc/loadavg),$(date -Is)" >> "$out/slices.csv"
    evaluate "$done_s"
done
mark_finished "$out" "$stamp"
