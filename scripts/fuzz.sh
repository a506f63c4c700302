#!/usr/bin/env bash
# Fuzzes tetto with cargo-fuzz (libFuzzer).
#
#   scripts/fuzz.sh [TARGET] [SECONDS]
#
# TARGET is one of las, footprints, geotiff, wkb, recon, or "all" (the default: each
# in turn), or "seed" (only fill the corpora); SECONDS per target (default 600). One
# fuzz process at a time (libFuzzer's default: no -jobs/-workers).
#
# Seeds fuzz/corpus/TARGET (git-ignored) from the test data in $TETTO_DATA (default
# ../shared/data beside the checkout, else /work/shared/data) and from a few inputs
# made here (GeoTIFFs with gdal_create when it is installed, WKB and reconstruction
# inputs with python3); the data itself is never committed. Crashes land in
# fuzz/artifacts/TARGET; keep each as a regression under tests/fuzz_regressions/TARGET
# (tests/fuzz_regressions.rs replays them on stable Rust).
#
# Needs a nightly toolchain and cargo-fuzz (cargo install cargo-fuzz --locked).
# Extra libFuzzer flags can be given in $FUZZ_FLAGS.
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
target=${1:-all}
seconds=${2:-600}
targets=(las footprints geotiff wkb recon)
say() { printf 'fuzz.sh: %s\n' "$*" >&2; }

data=${TETTO_DATA:-}
if [ -z "$data" ]; then
    if [ -d "$here/../shared/data" ]; then data="$here/../shared/data"; else data=/work/shared/data; fi
fi
corpus="$here/fuzz/corpus"

copy_if() { # copy_if DEST FILE...: copies the files that exist
    local dest=$1
    shift
    mkdir -p "$dest"
    for f in "$@"; do
        if [ -f "$f" ]; then cp -f "$f" "$dest/"; chmod u+w "$dest/$(basename "$f")"; fi
    done
}

seed_las() {
    local d="$corpus/las"
    copy_if "$d" "$data"/format-edge-cases/*.las "$data"/format-edge-cases/*.laz \
        "$data"/amsterdam-ahn-bag-bgt/ahn/ahn_2386_9702.laz \
        "$data"/france-ignlidarhd-montpellier/test_data_77050_627760_LA93_IGN69.laz
    # A small LAS: the Nebraska header and VLRs with its first 200 points.
    local neb="$data/format-edge-cases/laspy_nebraska_wkt_and_geotiff_vlrs.las"
    if [ -f "$neb" ] && command -v python3 >/dev/null; then
        python3 - "$neb" "$d/nebraska_200.las" <<'EOF'
import struct, sys
b = bytearray(open(sys.argv[1], "rb").read())
off, = struct.unpack_from("<I", b, 96)
rec, = struct.unpack_from("<H", b, 105)
n = 200
b = b[: off + n * rec]
struct.pack_into("<I", b, 107, 0)        # legacy count: 0 for formats 6-10
struct.pack_into("<Q", b, 247, n)        # LAS 1.4 count
open(sys.argv[2], "wb").write(b)
EOF
    fi
}

seed_footprints() {
    local d="$corpus/footprints"
    copy_if "$d" "$data"/france-ignlidarhd-lidarprod/footprints_bdtopo_2d.geojson \
        "$data"/amsterdam-ahn-bag-bgt/footprints_bgt.geojson \
        "$data"/delft-3dfier-ahn3-bgt/footprints_bgt_pand.gpkg
    cat >"$d/tiny.geojson" <<'EOF'
{"type":"FeatureCollection","crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::28992"}},
 "features":[{"type":"Feature","properties":{"id":"a","h":3},"geometry":{"type":"Polygon","coordinates":[[[0,0],[10,0],[10,8],[0,8],[0,0]],[[2,2],[3,2],[3,3],[2,2]]]}},
 {"type":"Feature","properties":{"id":"b"},"geometry":{"type":"MultiPolygon","coordinates":[[[[20,0],[30,0],[25,5],[20,0]]]]}}]}
EOF
}

seed_geotiff() {
    local d="$corpus/geotiff"
    mkdir -p "$d"
    if ! command -v gdal_create >/dev/null; then
        say "gdal_create not found: the geotiff corpus starts empty"
        return
    fi
    local i=0
    for co in "COMPRESS=NONE" "COMPRESS=LZW" "COMPRESS=DEFLATE" "COMPRESS=LZW -co PREDICTOR=3" "TILED=YES -co BLOCKXSIZE=16 -co BLOCKYSIZE=16"; do
        for ot in Float32 Float64 Int16; do
            i=$((i + 1))
            # shellcheck disable=SC2086
            gdal_create -q -of GTiff -outsize 20 12 -bands 1 -ot "$ot" -burn 4.5 \
                -a_srs EPSG:28992 -a_ullr 85000 447012 85020 447000 -a_nodata -9999 \
                -co $co "$d/dtm_$i.tif" 2>/dev/null || true
        done
    done
}

seed_wkb() {
    local d="$corpus/wkb"
    mkdir -p "$d"
    command -v python3 >/dev/null || return 0
    python3 - "$d" <<'EOF'
import struct, sys, os
d = sys.argv[1]
def ring(pts, dims):
    return struct.pack("<I", len(pts)) + b"".join(struct.pack("<" + "d" * dims, *p[:dims]) for p in pts)
sq = [(0, 0, 1, 9), (4, 0, 1, 9), (4, 3, 2, 9), (0, 3, 2, 9), (0, 0, 1, 9)]
hole = [(1, 1, 1, 9), (2, 1, 1, 9), (2, 2, 1, 9), (1, 1, 1, 9)]
def poly(flag, dims, srid=None, le=True):
    t = 3 | flag | (0x20000000 if srid else 0)
    h = b"\x01" + struct.pack("<I", t) + (struct.pack("<i", srid) if srid else b"")
    return h + struct.pack("<I", 2) + ring(sq, dims) + ring(hole, dims)
seeds = {
    "ewkb_polygon_z": b"\x00" + poly(0x80000000, 3, 28992),
    "ewkb_polygon_zm": b"\x00" + poly(0xC0000000, 4, 28992),
    "wkb_polygon": b"\x00" + poly(0, 2),
    "ewkb_multipolygon_z": b"\x00\x01" + struct.pack("<Ii", 6 | 0xA0000000, 28992) + struct.pack("<I", 2)
        + poly(0x80000000, 3) + poly(0x80000000, 3),
    "iso_polygon_z": b"\x00\x01" + struct.pack("<I", 1003) + struct.pack("<I", 1) + ring(sq, 3),
    "big_endian": b"\x00\x00" + struct.pack(">I", 3) + struct.pack(">I", 1) + struct.pack(">I", 4)
        + b"".join(struct.pack(">dd", *p[:2]) for p in sq[:4]),
    "solid": b"\x01\x01\x00\x03" + os.urandom(600),
    "face": b"\x01\x02\x01\x00\x05" + os.urandom(300),
    "multipolygon_2d": b"\x02\x01\x00\x03" + os.urandom(600),
    "polygon_2d": b"\x02\x00\x01\x06" + os.urandom(200),
}
for k, v in seeds.items():
    open(os.path.join(d, k), "wb").write(v)
EOF
}

seed_recon() {
    local d="$corpus/recon"
    mkdir -p "$d"
    command -v python3 >/dev/null || return 0
    python3 - "$d" <<'EOF'
# Inputs in the byte layout of tetto_fuzz::recon: a 10 m x 8 m footprint (optionally
# an L shape) with a gable roof of points (class 6) and some ground points (class 2).
import struct, sys, os, math, random
d = sys.argv[1]
def make(name, verts, roof, n=1500, origin=1, seed=1):
    rnd = random.Random(seed)
    b = bytes([origin, len(verts) - 3])
    for x, y in verts:
        b += struct.pack("<hh", int(x * 100), int(y * 100))
    b += bytes([1, 50])                      # no hole; ground z = 0.0
    b += struct.pack("<H", n)
    xs = [v[0] for v in verts]; ys = [v[1] for v in verts]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    for _ in range(n):
        fx, fy = rnd.random(), rnd.random()
        x = x0 - 1 + fx * (x1 - x0 + 2); y = y0 - 1 + fy * (y1 - y0 + 2)
        inside = x0 <= x <= x1 and y0 <= y <= y1
        z = roof(x, y) if inside else 0.0
        cls = 2 if not inside else 2 if z <= 0 else 6  # index: 1 -> 2, 2 -> 6
        b += struct.pack("<HHH", int(fx * 65535), int(fy * 65535), int(max(z, 0) * 1000))
        b += bytes([1 if cls == 2 else 2, 0])
    open(os.path.join(d, name), "wb").write(b)
rect = [(0, 0), (10, 0), (10, 8), (0, 8)]
make("gable", rect, lambda x, y: 6 + 3 * (1 - abs(y - 4) / 4))
make("flat", rect, lambda x, y: 7.0, seed=2)
make("shed", rect, lambda x, y: 5 + 0.3 * x, seed=3, origin=0)
ell = [(0, 0), (12, 0), (12, 5), (5, 5), (5, 10), (0, 10)]
make("ell_steps", ell, lambda x, y: 9.0 if x < 5 else 6.0, seed=4)
make("few_points", rect, lambda x, y: 6.0, n=20, seed=5)
EOF
}

seed() {
    case $1 in
        las) seed_las ;;
        footprints) seed_footprints ;;
        geotiff) seed_geotiff ;;
        wkb) seed_wkb ;;
        recon) seed_recon ;;
        *) say "unknown target '$1' (one of: ${targets[*]} all)"; exit 2 ;;
    esac
}

run() {
    local t=$1
    seed "$t"
    say "$t: $(find "$corpus/$t" -type f | wc -l) corpus files; fuzzing for ${seconds}s"
    mkdir -p "$here/fuzz/artifacts/$t"
    cd "$here"
    # -s none: no sanitizer. tetto and its Rust dependencies are memory safe; the
    # findings are panics, stack overflows, timeouts and broken round trips.
    # -fork=1 with -ignore_*: one worker process that libFuzzer restarts after a
    # crash, so a run collects every finding in fuzz/artifacts instead of stopping
    # at the first.
    # shellcheck disable=SC2086
    cargo +nightly fuzz run -s none "$t" "$corpus/$t" -- \
        -max_total_time="$seconds" -rss_limit_mb=4096 -timeout=10 -print_final_stats=1 \
        -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
        ${FUZZ_FLAGS:-}
}

if [ "$target" = seed ]; then # only fill the corpora
    for t in "${targets[@]}"; do seed "$t"; done
elif [ "$target" = all ]; then
    for t in "${targets[@]}"; do run "$t"; done
else
    run "$target"
fi
