#!/usr/bin/env bash
# Run the commands read from stdin (one per line) JOBS at a time (default 2: this machine's
# two cores, one process each, the same load for every run; JOBS=1 leaves a core to other
# work). Each command's output goes to LOG_DIR/<its line number>.log, whose first line is
# the command itself. Exits non-zero if any command failed, after the others have run.
#
#   printf '%s\n' "cmd a" "cmd b" "cmd c" | benchmarks/job_queue.sh runs/logs
#   JOBS=1 make results-loop
set -euo pipefail
export LOGS=$1
mkdir -p "$LOGS"
run_one() {  # $1 is "NUMBER<tab>COMMAND", as nl writes it
    local number=${1%%$'\t'*} command=${1#*$'\t'}
    { echo "\$ $command"; bash -c "$command"; } > "$LOGS/$number.log" 2>&1
}
export -f run_one
nl -ba -nrz -w3 | xargs -P "${JOBS:-2}" -d '\n' -I{} bash -c 'run_one "$1"' _ {}
