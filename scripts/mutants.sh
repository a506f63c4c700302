#!/usr/bin/env bash
# Mutation testing of the three files issue 19 names (a benchmark, not a test; hours).
#
#   scripts/mutants.sh [--only FILE]... [--shard-of FILE=K/N]... [--name FILE=PATTERN]...
#                      [--re REGEX] [--iterate] [OUT_DIR]
#
# For each file, cargo-mutants (installed here when missing) changes one operator or
# body at a time and runs the tests that cover the file; a mutant no test catches is
# MISSED. The tests per file:
#   src/db/queue.rs       the lib's unit tests and tests/queue_sql.rs, job_params.rs,
#                         worker_process.rs (a real PostGIS, from scripts/pg.sh)
#   src/recon/select.rs   the lib's unit tests (recon::tests reconstructs whole buildings)
#   src/geom/validate.rs  the lib's unit tests
# Mutants run in a git worktree of HEAD (so the checkout can be edited meanwhile), in
# place there, built with the `mutants` profile (incremental, the crate at opt-level 0,
# dependencies at 3: about 3 s to build a mutant and 15 s to test it on 2 cores).
# --shard-of FILE=K/N tests only every N-th mutant of FILE (round robin, shard K), for
# a sample when the whole list would take too long (validate.rs has about 700).
# --only FILE runs that file alone (repeatable); --iterate skips the mutants an earlier
# run into the same OUT_DIR already caught or found unviable, to go on where it stopped.
# --re REGEX tests only the mutants whose name matches (for instance
# 'select.rs:(334|678):' to check that new tests catch the ones a run missed).
# --name FILE=PATTERN tests FILE's mutants first with only the tests whose names contain
# PATTERN (for validate.rs, `geom::` runs in 0.05 s against 9 s for every lib test),
# then tests the mutants that pass reports MISSED again with all the tests above, so
# the figures are those of the whole list in a fraction of the time: a mutant some
# test catches is caught by the full run too.
# Results: OUT_DIR/<file>/mutants.out/{caught,missed,timeout,unviable}.txt (with
# --name: OUT_DIR/<file>.named for the first pass, OUT_DIR/<file> for the second, and
# the sums are printed at the end).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
say() { printf 'mutants: %s\n' "$*" >&2; }

declare -A shard=() only=() name=()
out= iterate= re=
while [ $# -gt 0 ]; do
    case "$1" in
    --shard-of) shard[${2%%=*}]=${2#*=}; shift 2 ;;
    --only) only[$2]=1; shift 2 ;;
    --name) name[${2%%=*}]=${2#*=}; shift 2 ;;
    --iterate) iterate=1; shift ;;
    --re) re=$2; shift 2 ;;
    -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
    *) out=$1; shift ;;
    esac
done
out=$(realpath -m "${out:-$here/target/mutants}")

command -v cargo-mutants >/dev/null || cargo install --locked cargo-mutants
tree="${MUTANTS_TREE:-$here/target/mutants-tree}"
if [ ! -d "$tree" ]; then
    git -C "$here" worktree add --detach "$tree" HEAD >/dev/null
else
    git -C "$tree" checkout --detach --quiet "$(git -C "$here" rev-parse HEAD)"
fi
export TETTO_TEST_ADMIN_URL="${TETTO_TEST_ADMIN_URL:-$("$here/scripts/pg.sh")}"
export TETTO_DATA="${TETTO_DATA:-$here/../shared/data}"

# mutants FILE OUT RE NAMES TARGETS...: one cargo-mutants run over FILE's mutants
# (those matching RE when it is set), the test binaries given only the test-name
# filters NAMES (space-separated; empty: every test).
mutants() {
    local file=$1 dir=$2 regex=$3 names=$4; shift 4
    local args=(--in-place --profile mutants --features test-hooks -f "$file" -o "$dir")
    if [ -n "$iterate" ]; then
        args+=(--iterate)
    fi
    if [ -n "$regex" ]; then
        args+=(--re "$regex")
    fi
    if [ -n "${shard[$file]:-}" ]; then
        args+=(--shard "${shard[$file]}" --sharding round-robin)
    fi
    # The test targets go to every cargo call (--cargo-arg): after `--` they would
    # reach only the test runs, and each mutant would build all 35 test binaries.
    local target
    for target in "$@"; do args+=(--cargo-arg="$target"); done
    if [ -n "$names" ]; then
        # shellcheck disable=SC2206 # the names are space-separated filters
        args+=(-- -- $names)
    fi
    mkdir -p "$dir"
    # cargo-mutants exits 2 when a mutant was missed and 3 on a timeout: results, not
    # failures of the run.
    local status=0
    (cd "$tree" && cargo mutants "${args[@]}") || status=$?
    case $status in 0|2|3) ;; *) say "cargo mutants failed on $file (exit $status)"; exit "$status" ;; esac
}

run() {
    local file=$1; shift
    if [ ${#only[@]} -gt 0 ] && [ -z "${only[$file]:-}" ]; then
        return
    fi
    local dir="$out/${file//\//_}"
    say "$file ${shard[$file]:-all}${name[$file]:+, first with the tests named ${name[$file]}}"
    if [ -z "${name[$file]:-}" ]; then
        mutants "$file" "$dir" "$re" "" "$@"
        return
    fi
    mutants "$file" "$dir.named" "$re" "${name[$file]}" "$@"
    local missed="$dir.named/mutants.out/missed.txt"
    if [ ! -s "$missed" ]; then
        return
    fi
    # The names of the missed mutants, as one anchored alternation.
    local again
    again=$(sed -e 's/[][\\.^$*+?(){}|]/\\&/g' -e 's/^/^/' -e 's/$/$/' "$missed" | paste -sd'|')
    say "$file: $(wc -l <"$missed") missed by the named tests, again with all of them"
    local keep=$iterate
    iterate=
    mutants "$file" "$dir" "$again" "" "$@"
    iterate=$keep
}
run src/db/queue.rs --lib --test=queue_sql --test=job_params --test=worker_process
run src/recon/select.rs --lib
run src/geom/validate.rs --lib
# Per file: the first pass's caught, timeout and unviable plus the second pass's (or the
# one pass's) whole outcome.
count() { if [ -f "$1" ]; then wc -l <"$1"; else echo 0; fi; }
for file in src/db/queue.rs src/recon/select.rs src/geom/validate.rs; do
    dir="$out/${file//\//_}"
    [ -d "$dir/mutants.out" ] || [ -d "$dir.named/mutants.out" ] || continue
    caught=0 missed=0 timeout=0 unviable=0
    for d in "$dir.named/mutants.out" "$dir/mutants.out"; do
        caught=$((caught + $(count "$d/caught.txt")))
        timeout=$((timeout + $(count "$d/timeout.txt")))
        unviable=$((unviable + $(count "$d/unviable.txt")))
    done
    if [ -d "$dir/mutants.out" ]; then
        missed=$(count "$dir/mutants.out/missed.txt")
    fi
    printf '%s: caught %s, missed %s, timeout %s, unviable %s\n' "$file" "$caught" "$missed" "$timeout" "$unviable"
done
