#!/usr/bin/env bash
# LIRL's training env steps/s beside SAC's in one session (issue 8, "Speed"): every LIRL run
# sits between two SAC runs, each the issue's `lirl bench train` command, and only the ratio
# to the neighbours is read (the machine is shared). One JSON line per run, with "variant".
#
#   benchmarks/lirl_speed_pairs.sh OUT.jsonl ROUNDS [BEFORE_SRC]
#   PREFILL=10000 WARMUP=300 benchmarks/lirl_speed_pairs.sh OUT.jsonl 2   # a long run's replay
#   PRIOR="--set lim.prior=kinematic" benchmarks/lirl_speed_pairs.sh OUT.jsonl 1
#
# BEFORE_SRC: the src/ of an older checkout (git archive c6cfbf1 src | tar -x -C /tmp/old),
# run as "before" beside this tree's LIRL ("after"). PREFILL random env steps are stored
# and WARMUP world-model steps taken (LIRL) before each run's clock starts (`--prefill`,
# `--world-model-warmup`; the BEFORE_SRC must know them). EXTRA: more flags for every run.
# PRIOR: LIRL flags run as variant "prior" in every round too (issue 21's kinematic prior).
# RUN_SECONDS: the wall time of each run (default 45).
set -euo pipefail
out=$1
rounds=$2
before=${3:-}
here=$(cd "$(dirname "$0")/.." && pwd)
long=()
if [ "${PREFILL:-0}" -gt 0 ]; then
  long=(--prefill "$PREFILL" --world-model-warmup "${WARMUP:-0}")
fi

bench() {  # variant, src folder, agent, more flags
  # shellcheck disable=SC2086  # EXTRA and the fourth argument are lists of flags
  PYTHONPATH=$2 python -m lirl.cli bench train --agent "$3" --scenario office \
    --seconds "${RUN_SECONDS:-45}" \
    --set learning_starts=300 "${long[@]}" ${EXTRA:-} ${4:-} --json |
    sed "s/^{/{\"variant\": \"$1\", /" >>"$out"
}

bench sac "$here/src" sac
for _ in $(seq "$rounds"); do
  if [ -n "$before" ]; then
    bench before "$before" lirl
    bench sac "$here/src" sac
  fi
  bench after "$here/src" lirl
  bench sac "$here/src" sac
  if [ -n "${PRIOR:-}" ]; then
    bench prior "$here/src" lirl "$PRIOR"
    bench sac "$here/src" sac
  fi
done
