#!/usr/bin/env bash
# LIRL's training env steps/s beside SAC's in one session (issue 8, "Speed"): every LIRL run
# sits between two SAC runs, each the issue's `lirl bench train` command, and only the ratio
# to the neighbours is read (the machine is shared). One JSON line per run, with "variant".
#
#   benchmarks/lirl_speed_pairs.sh OUT.jsonl ROUNDS [BEFORE_SRC]
#
# BEFORE_SRC: the src/ of an older checkout (git archive c6cfbf1 src | tar -x -C /tmp/old),
# run as "before" beside this tree's LIRL ("after").
set -euo pipefail
out=$1
rounds=$2
before=${3:-}
here=$(cd "$(dirname "$0")/.." && pwd)

bench() {  # variant, src folder, agent
  PYTHONPATH=$2 python -m lirl.cli bench train --agent "$3" --scenario office --seconds 45 \
    --learning-starts 300 --json | sed "s/^{/{\"variant\": \"$1\", /" >>"$out"
}

bench sac "$here/src" sac
for _ in $(seq "$rounds"); do
  if [ -n "$before" ]; then
    bench before "$before" lirl
    bench sac "$here/src" sac
  fi
  bench after "$here/src" lirl
  bench sac "$here/src" sac
done
