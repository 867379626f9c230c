#!/bin/bash
# LIRL against SAC on the same world (issue 8, Figures): the curriculum's empty rooms
# (curricula/empty_rooms.toml, office robot), 16 lock-stepped envs, one update per 16 env
# steps. First SECONDS (default 15 min) of training per run, each SAC run side by side
# with the LIRL run of the same seed so both see the same load; then every run resumed to
# an equal step budget (SAC 70k, LIRL 50k env steps), and the ablations (--no-maer,
# --no-lim, --no-mspl, --fixed-n 5, mb-i) to 50k, two or three at a time. Plot with
# `lirl plot curve --run sac=OUT/sac-s0 ...` (docs/benchmarks.md).
#   benchmarks/lirl_vs_sac.sh OUT [SECONDS]
set -u
out=${1:?usage: lirl_vs_sac.sh OUT [SECONDS]}
seconds=${2:-900}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
run() {  # NAME SEED STEPS AGENT-FLAGS... (a fresh run, or a resume of NAME-sSEED)
    local name=$1 seed=$2 steps=$3
    shift 3
    if [ -d "$out/$name-s$seed/checkpoints" ]; then
        lirl train --resume "$out/$name-s$seed" --steps "$steps" --no-progress \
            >> "$out/$name-s$seed.log" 2>&1
        return
    fi
    lirl train "$@" --scenario office --curriculum "$here/curricula/empty_rooms.toml" \
        --envs 16 --update-every 16 --learning-starts 2000 --steps "$steps" \
        --eval-episodes 0 --checkpoint-every 20000 --seed "$seed" \
        --out "$out/$name-s$seed" --no-progress > "$out/$name-s$seed.log" 2>&1
}
for seed in 0 1 2; do  # equal wall-clock, side by side
    run sac $seed 5000000 --agent sac --max-seconds "$seconds" &
    run lirl $seed 5000000 --agent lirl --max-seconds "$seconds" &
    wait
done
for seed in 0 1 2; do run sac $seed 70000 & run lirl $seed 50000 & done
wait
run lirl-no-maer 0 50000 --agent lirl --no-maer & run lirl-no-lim 0 50000 --agent lirl --no-lim &
run lirl-no-mspl 0 50000 --agent lirl --no-mspl &
wait
run lirl-fixed-n5 0 50000 --agent lirl --fixed-n 5 & run mb-i 0 50000 --agent mb-i &
wait
