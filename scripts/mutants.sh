#!/usr/bin/env bash
# Mutation testing of the three files issue 19 names (a benchmark, not a test; hours).
#
#   scripts/mutants.sh [--only FILE]... [--shard-of FILE=K/N]... [--re REGEX] [--iterate] [OUT_DIR]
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
# Results: OUT_DIR/<file>/mutants.out/{caught,missed,timeout,unviable}.txt.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
say() { printf 'mutants: %s\n' "$*" >&2; }

declare -A shard=() only=()
out= iterate= re=
while [ $# -gt 0 ]; do
    case "$1" in
    --shard-of) shard[${2%%=*}]=${2#*=}; shift 2 ;;
    --only) only[$2]=1; shift 2 ;;
    --iterate) iterate=1; shift ;;
    --re) re=$2; shift 2 ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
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

run() {
    local file=$1; shift
    if [ ${#only[@]} -gt 0 ] && [ -z "${only[$file]:-}" ]; then
        return
    fi
    local args=(--in-place --profile mutants --features test-hooks -f "$file"
        -o "$out/${file//\//_}")
    if [ -n "$iterate" ]; then
        args+=(--iterate)
    fi
    if [ -n "$re" ]; then
        args+=(--re "$re")
    fi
    if [ -n "${shard[$file]:-}" ]; then
        args+=(--shard "${shard[$file]}" --sharding round-robin)
    fi
    say "$file ${shard[$file]:-all}"
    # cargo-mutants exits 2 when a mutant was missed and 3 on a timeout: results, not
    # failures of the run.
    local status=0
    mkdir -p "$out/${file//\//_}"
    # The test targets go to every cargo call (--cargo-arg): after `--` they would
    # reach only the test runs, and each mutant would build all 35 test binaries.
    local target
    for target in "$@"; do args+=(--cargo-arg="$target"); done
    (cd "$tree" && cargo mutants "${args[@]}") || status=$?
    case $status in 0|2|3) ;; *) say "cargo mutants failed on $file (exit $status)"; exit "$status" ;; esac
}
run src/db/queue.rs --lib --test=queue_sql --test=job_params --test=worker_process
run src/recon/select.rs --lib
run src/geom/validate.rs --lib
shopt -s nullglob
for d in "$out"/*/mutants.out; do
    printf '%s: caught %s, missed %s, timeout %s, unviable %s\n' "$(basename "$(dirname "$d")")" \
        "$(wc -l <"$d/caught.txt")" "$(wc -l <"$d/missed.txt")" \
        "$(wc -l <"$d/timeout.txt")" "$(wc -l <"$d/unviable.txt")"
done
