#!/bin/bash
# LIRL against SAC on the same world and the same wall-clock (issue 8, Figures): the
# curriculum's empty rooms (curricula/empty_rooms.toml, office robot), 16 lock-stepped
# envs, one update per 16 env steps, 15 minutes of training per run. Each SAC run goes
# side by side with the LIRL run of the same seed, so both see the same load; then the
# ablations, two at a time. Plot with `lirl plot curve --run sac=OUT/sac-s0 ...`.
#   benchmarks/lirl_vs_sac.sh OUT [SECONDS]
set -u
out=${1:?usage: lirl_vs_sac.sh OUT [SECONDS]}
seconds=${2:-900}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
run() {  # NAME SEED AGENT-FLAGS...
    local name=$1 seed=$2
    shift 2
    lirl train "$@" --scenario office --curriculum "$here/curricula/empty_rooms.toml" \
        --envs 16 --update-every 16 --learning-starts 2000 --steps 5000000 \
        --max-seconds "$seconds" --eval-episodes 0 --checkpoint-every 20000 --seed "$seed" \
        --out "$out/$name-s$seed" --no-progress > "$out/$name-s$seed.log" 2>&1
}
for seed in 0 1 2; do
    run sac $seed --agent sac & run lirl $seed --agent lirl & wait
done
run lirl-no-maer 0 --agent lirl --no-maer & run lirl-no-lim 0 --agent lirl --no-lim & wait
run lirl-no-mspl 0 --agent lirl --no-mspl & run lirl-fixed-n3 0 --agent lirl --fixed-n 3 & wait
