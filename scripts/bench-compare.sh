#!/usr/bin/env bash
# Whole-run wall time of tetto on one data set, side by side with roofer's when a
# `roofer` binary is on PATH (a benchmark, not a test).
#
#   scripts/bench-compare.sh [--runs N] [--threads N] [--srid N] [--ref-field NAME] FOOTPRINTS LAZ...
#   scripts/bench-compare.sh --delft      # ../shared/data/delft-3dfier-ahn3-bgt
#
# Each tetto run is the whole pipeline on a fresh database: db migrate, import
# footprints, import points --dtm (the points and the DTM from their ground in one
# pass over the files; before session 18 two steps), work --until-empty, with
# --threads reconstruction threads (default 2). Printed per run: each step's wall time,
# the total and the per-building median and p95 of `tetto.building.elapsed_ms`; then
# the median total over the runs. roofer runs with --jobs threads+1 (its reader takes one
# thread), the same files and SRID; its per-building figure is the median `rf_t_run`
# of its output. Without roofer the script says so and prints tetto's figures alone.
# ROOFER_ARGS adds arguments to roofer's command line.
#
# The database comes from scripts/pg.sh (DATABASE_URL, the local server, or a private
# cluster); each run creates and drops its own database there.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
say() { printf 'bench-compare: %s\n' "$*" >&2; }
die() { say "$*"; exit 2; }

runs=3 threads=2 srid=28992 ref_field=identificatiebagpnd files=()
while [ $# -gt 0 ]; do
    case "$1" in
    --runs) runs=${2:?--runs needs a number}; shift 2 ;;
    --threads) threads=${2:?--threads needs a number}; shift 2 ;;
    --srid) srid=${2:?--srid needs an EPSG code}; shift 2 ;;
    --ref-field) ref_field=${2:?--ref-field needs a field name}; shift 2 ;;
    --delft)
        d="$here/../shared/data/delft-3dfier-ahn3-bgt"
        [ -d "$d" ] || die "--delft: $d not found"
        files=("$d/footprints_bgt_pand.gpkg" "$d"/ahn3/*.laz)
        shift ;;
    -h | --help) sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) files+=("$1"); shift ;;
    esac
done
for n in "$runs" "$threads" "$srid"; do
    [[ "$n" =~ ^[1-9][0-9]*$ ]] || die "expected a positive whole number, got '$n'"
done
[ ${#files[@]} -ge 2 ] || die "give a footprint file and at least one LAS/LAZ file (see --help)"
footprints=${files[0]}
laz=("${files[@]:1}")
for f in "${files[@]}"; do [ -r "$f" ] || die "cannot read $f"; done

tetto="$here/target/release/tetto"
(cd "$here" && cargo build --release --quiet --bin tetto)
admin=$("$here/scripts/pg.sh")
command -v psql >/dev/null || die "psql not found (it comes with PostgreSQL's client)"

now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }'; }

totals=()
for run in $(seq "$runs"); do
    db="tetto_bench_compare_$$_$run"
    url="${admin%/*}/$db"
    psql -q "$admin" -c "CREATE DATABASE $db" >/dev/null
    trap 'psql -q "$admin" -c "DROP DATABASE IF EXISTS $db" >/dev/null 2>&1 || true' EXIT
    line="run $run:"
    start=$(now)
    step() {
        local name=$1 t
        shift
        t=$(now)
        "$tetto" --db "$url" "$@" >/dev/null 2>"$here/target/bench-compare.log" ||
            { cat "$here/target/bench-compare.log" >&2; die "$name failed"; }
        line="$line $name $(since "$t") s,"
    }
    step migrate db migrate --srid "$srid"
    step footprints import footprints "$footprints" --ref-field "$ref_field"
    step points+dtm import points --dtm --srid "$srid" "${laz[@]}"
    step work work --until-empty --threads "$threads"
    total=$(since "$start")
    totals+=("$total")
    per=$(psql -qAt "$url" -c "SELECT count(*), round(percentile_cont(0.5) WITHIN GROUP
        (ORDER BY elapsed_ms)::numeric, 1), round(percentile_cont(0.95) WITHIN GROUP
        (ORDER BY elapsed_ms)::numeric, 1) FROM tetto.building")
    IFS='|' read -r n p50 p95 <<<"$per"
    echo "tetto $line total $total s; $n buildings, per building median $p50 ms, p95 $p95 ms"
    psql -q "$admin" -c "DROP DATABASE $db" >/dev/null
    trap - EXIT
done
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
tetto_wall=$(median "${totals[@]}")
echo "tetto: median whole run $tetto_wall s over $runs runs ($threads threads)"

if ! command -v roofer >/dev/null; then
    echo "roofer: not on PATH, so no comparison; install roofer (https://github.com/3DBAG/roofer) and rerun"
    exit 0
fi
roofer_totals=()
for run in $(seq "$runs"); do
    out=$(mktemp -d)
    start=$(now)
    # shellcheck disable=SC2086 # ROOFER_ARGS is a list of arguments
    roofer --jobs $((threads + 1)) --srs "EPSG:$srid" --id-attribute "$ref_field" ${ROOFER_ARGS:-} \
        "${laz[@]}" "$footprints" "$out" >"$here/target/bench-compare-roofer.log" 2>&1 ||
        { tail -20 "$here/target/bench-compare-roofer.log" >&2; die "roofer failed"; }
    total=$(since "$start")
    roofer_totals+=("$total")
    p50=$(find "$out" -name '*.jsonl' -o -name '*.city.json' | xargs cat 2>/dev/null |
        grep -o '"rf_t_run": *[0-9.eE+-]*' | sed 's/.*: *//' | sort -g |
        awk '{ v[NR] = $1 } END { if (NR) print v[int((NR + 1) / 2)]; else print "n/a" }')
    echo "roofer run $run: total $total s, per building median rf_t_run $p50"
    rm -rf "$out"
done
roofer_wall=$(median "${roofer_totals[@]}")
echo "roofer: median whole run $roofer_wall s over $runs runs (--jobs $((threads + 1)))"
awk -v a="$tetto_wall" -v b="$roofer_wall" 'BEGIN { printf "ratio tetto / roofer: %.2f\n", a / b }'
