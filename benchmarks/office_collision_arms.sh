#!/usr/bin/env bash
# The collision term on the office, one change per arm (issue 20 §3).
#
# Each arm fine-tunes the shipped rooms agent on office variants with the `rooms-fine-tune`
# recipe (its policy, fresh critics held 100k steps, α where its run left it) and the
# `rl-cpp-large` sensor, the same start and budget for every arm; only the world's collision
# term differs:
#   penalty  the default: −10 per collision (reward.collision_penalty)
#   ends     a collision ends the training episode (episode.end_on_collision)
#   share    each collision costs 1.7 % of the map's whole area reward
#            (reward.collision_penalty_share = 0.017: what −10 costs in an empty 5 m room
#            with the rl-cpp robot, where the rooms agent learned; docs/environment.md)
#   free     a collision costs its time and no reward (reward.collision_penalty = 0)
# Then the run is scored with both action modes on the canonical office (5 episodes) and on
# 10 office variants it never trained on (map seeds 9001–9010, one episode each), always
# under the default world, so every arm is measured by the same rules.
#
#   benchmarks/office_collision_arms.sh ARM SEED OUT_ROOT [STEPS]
#   benchmarks/office_collision_arms.sh ends 0 runs/office-collision
# EVAL_STEPS=N caps each evaluation episode at N steps (a quick check of the script only).
#
# Then benchmarks/critic_standstill.py reads the critic at a standstill against moving along
# one canonical office episode per action mode.
#
# Writes OUT_ROOT/ARM-sSEED/{run/,office_{mean,sampled}.json,variants_{mean,sampled}.csv,
# critic_{mean,sampled}.json}. Resumable: run it again after a kill (the training goes on
# from its last checkpoint; a finished evaluation is not redone).
set -euo pipefail
arm=$1 seed=$2 root=$3 steps=${4:-350000}
case $arm in
    penalty) term=() ;;
    ends) term=(--set world.episode.end_on_collision=true) ;;
    share) term=(--set world.reward.collision_penalty_share=0.017) ;;
    free) term=(--set world.reward.collision_penalty=0) ;;
    *) echo "unknown arm '$arm': choose penalty, ends, share or free" >&2; exit 2 ;;
esac
out="$root/$arm-s$seed"
source "$(dirname "$0")/finished_stamp.sh"
stamp="steps=$steps eval_steps=${EVAL_STEPS:-uncapped}"
refuse_other_finish "$out" "$stamp"
run="$out/run"
cap=(); [[ -n ${EVAL_STEPS:-} ]] && cap=(--max-steps "$EVAL_STEPS")
mkdir -p "$out"
if [[ -f "$out/trained" ]]; then
    :  # a rerun after the training ended: only what is left of the scoring
elif [[ -d "$run/checkpoints" ]]; then
    lirl train --resume "$run" --no-progress
else
    lirl train --config rooms-fine-tune --scenario office --preset rl-cpp-large \
        --set curriculum=benchmarks/curricula/office_variants.toml --steps "$steps" \
        --seed "$seed" --out "$run" --no-progress "${term[@]}"
fi
touch "$out/trained"

once() {  # run "$@" (which writes $1.part) unless $1 exists, then give it its name
    local file=$1; shift
    [[ -f $file ]] && return 0
    "$@"
    mv "$file.part" "$file"
}
for mode in mean sampled; do
    flag=(); [[ $mode == sampled ]] && flag=(--stochastic)
    file="$out/office_${mode}.json"
    once "$file" lirl eval --agent "$run" --scenario office --preset rl-cpp-large --episodes 5 \
        --seed 0 --quiet "${flag[@]}" "${cap[@]}" --json "$file.part"
    echo "map_seed,coverage,collisions_per_min" > "$out/variants_${mode}.csv"
    for map_seed in $(seq 9001 9010); do
        file="$out/variant_${map_seed}_${mode}.json"
        once "$file" lirl eval --agent "$run" --scenario office --preset rl-cpp-large \
            --episodes 1 --seed 0 --set map_seed="$map_seed" --quiet "${flag[@]}" "${cap[@]}" \
            --json "$file.part"
        python - "$file" "$map_seed" >> "$out/variants_${mode}.csv" <<'EOF'
import json, sys
summary = json.load(open(sys.argv[1]))["summary"]
print(f"{sys.argv[2]},{summary['coverage']['mean']:.2f},{summary['collisions_per_min']['mean']:.3f}")
EOF
    done
    file="$out/critic_${mode}.json"
    once "$file" python benchmarks/critic_standstill.py --agent "$run" --scenario office \
        --preset rl-cpp-large --episodes 1 --seed 0 "${flag[@]}" "${cap[@]}" --json "$file.part"
done
mark_finished "$out" "$stamp"
