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
    "--envs 32 --update-every 16" \
    "--envs 32 --update-every 16 --batch-size 256" \
    "--envs 32 --update-every 8 --conv-channels 12" \
    "--envs 32 --update-every 16 --mirror" \
    "--envs 32 --update-every 16 --compile" \
    "--envs 32 --update-every 32 --compile" \
    "--envs 32 --update-every 16 --compile --conv-channels 12" \
    "--envs 32 --update-every 4096 --learning-starts 128"; do
    # shellcheck disable=SC2086
    b --seconds 60 $lever
    b $base
done
