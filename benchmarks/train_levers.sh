#!/bin/bash
# Throughput levers of the training loop (issue 10 §1), measured with `lirl bench train`:
# each lever run sits between two baseline runs (default settings), so its ratio to its
# neighbours holds on a shared machine whose load changes from minute to minute.
#   benchmarks/train_levers.sh OUT.jsonl
set -u
out=${1:-runs/train_levers.jsonl}
export NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1
b() { lirl bench train --agent sac --scenario office --json "$@" >> "$out"; }
base="--seconds 40"
b $base
for lever in \
    "--envs 8" \
    "--envs 32 --set update_every=16" \
    "--envs 32 --set update_every=16 --set sac.batch_size=256" \
    "--envs 32 --set update_every=8 --set encoder.conv_channels=12" \
    "--envs 32 --set update_every=16 --set mirror=true" \
    "--envs 32 --set update_every=16 --set compile=true" \
    "--envs 32 --set update_every=32 --set compile=true" \
    "--envs 32 --set update_every=16 --set compile=true --set encoder.conv_channels=12" \
    "--envs 32 --set update_every=4096 --set learning_starts=128"; do
    # shellcheck disable=SC2086
    b --seconds 60 $lever
    b $base
done
