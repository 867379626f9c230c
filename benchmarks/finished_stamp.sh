# Sourced by issue 20's measurement scripts: a run folder's `finished` file names the settings
# it finished with, so a run kept under other settings (a quick check with EVAL_STEPS, a
# shorter budget) is refused instead of passing for this one.
#
#   source benchmarks/finished_stamp.sh
#   refuse_other_finish "$out" "$stamp"     # at the start: exits 2 on a mismatch
#   mark_finished "$out" "$stamp"           # at the end
refuse_other_finish() {
    [[ -f "$1/finished" ]] || return 0
    local theirs
    theirs=$(cat "$1/finished")
    if [[ $theirs != "$2" ]]; then
        echo "$1 finished with '$theirs', not '$2': give it another OUT_ROOT" >&2
        exit 2
    fi
}
mark_finished() { echo "$2" > "$1/finished"; }  # benchmarks/kept_runs.sh keeps it
