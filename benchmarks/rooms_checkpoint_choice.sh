#!/usr/bin/env bash
# Issue 20 §2's first lever: the rooms fine-tune choosing its checkpoint on a validation
# split of its own training corpus, never on the held-out maps it is reported on.
#
# The `rooms-fine-tune` recipe (the sac-rooms run) with one change: its curriculum is
# rl_cpp_maps_split.toml, which holds train_1_3, train_2_6 and train_3_5 out of training,
# and its periodic evaluation scores those three (eval_maps), so `checkpoints/best` is the
# checkpoint that covered them best. Then benchmarks/escape_when_stuck.sh scores that
# checkpoint and the final one on the twelve held-out maps, both action modes, with and
# without the escape rules.
#
#   benchmarks/rooms_checkpoint_choice.sh SEED OUT_ROOT [STEPS [lirl train options...]]
#   benchmarks/rooms_checkpoint_choice.sh 0 runs/rooms-choice
#   python benchmarks/corpus_table.py runs/rooms-choice/s0/{best,final}/*.json
#
# Options after STEPS go to the fine-tune, so a further lever of §2 runs on the same
# validation split, one change per arm, into its own OUT_ROOT: for a narrower policy, whose
# mean action is closer to the actions it trained with,
#   benchmarks/rooms_checkpoint_choice.sh 0 runs/rooms-entropy4 350000 --set sac.target_entropy=-4
#
# FINAL=0 scores the chosen checkpoint only (a lever's arm: scoring one checkpoint took
# about 55 minutes, longer than the fine-tune, docs/training.md); SAMPLED=N sets the
# sampled episodes per map (escape_when_stuck.sh, default 3).
#
# Writes OUT_ROOT/sSEED/{validation/,run/,best/,final/} (final/ unless FINAL=0). Resumable:
# run it again after a kill (the training goes on from its last checkpoint; a finished
# scoring is not redone).
set -euo pipefail
seed=$1 root=$2 steps=${3:-350000}
shift $(( $# < 3 ? $# : 3 ))
MAPS=${MAPS:-../shared/maps/rl-cpp}
out="$root/s$seed"
source "$(dirname "$0")/finished_stamp.sh"
FINAL=${FINAL:-1}
stamp="steps=$steps sampled=${SAMPLED:-3} final=$FINAL options=${*:-none}"
refuse_other_finish "$out" "$stamp"
run="$out/run"
mkdir -p "$out/validation"
for name in train_1_3 train_2_6 train_3_5; do
    ln -sf "$(realpath "$MAPS/$name.png")" "$out/validation/$name.png"
done
if [[ -f "$out/trained" ]]; then
    :  # a rerun after the training ended: only what is left of the scoring
elif [[ -d "$run/checkpoints" ]]; then
    lirl train --resume "$run" --no-progress
else
    lirl train --config rooms-fine-tune --map "$MAPS/train_2_1.png" --meters-per-pixel 0.0375 \
        --preset rl-cpp --set curriculum=benchmarks/curricula/rl_cpp_maps_split.toml \
        --set eval_maps="$out/validation" --steps "$steps" --seed "$seed" --out "$run" \
        --no-progress "$@"
fi
touch "$out/trained"
benchmarks/escape_when_stuck.sh "$out/best" "$run/checkpoints/best"
(( FINAL )) && benchmarks/escape_when_stuck.sh "$out/final" "$run"
mark_finished "$out" "$stamp"
