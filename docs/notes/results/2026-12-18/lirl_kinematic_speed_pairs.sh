#!/usr/bin/env bash
# LIRL (plain and kinematic prior) beside SAC at the small scale's loop on the warehouse.
set -u
cd /work/wt-eval2
out=/work/runs/speed/pairs.jsonl
bench() {  # variant, flags...
  v=$1; shift
  .venv/bin/lirl bench train --scenario warehouse --set world.map_size=20 --seconds 45 \
    --set learning_starts=300 --prefill 2000 "$@" --json | sed "s/^{/{\"variant\": \"$v\", /" >> $out
}
for r in 1 2; do
  bench sac --agent sac
  bench lirl --agent lirl --world-model-warmup 100
  bench lirl-kinematic --agent lirl --set lim.prior=kinematic --world-model-warmup 100
done
bench sac --agent sac
cd /work/main && .venv/bin/python benchmarks/warp_prediction_error.py --lim-updates 1000 --figure docs/figures/kinematic_prior_prediction.png > /work/runs/speed/warp_prediction.txt 2>&1
echo done > /work/runs/speed/finished
