#!/usr/bin/env bash
# Installs what tetto needs when it is missing: cmake, g++ and libclang-dev (the highs
# crate builds HiGHS from source) and PostgreSQL with PostGIS (via scripts/pg.sh).
# With --test also the clients the tests check the results with: GDAL (ogrinfo,
# ogr2ogr), QGIS with its Python bindings, cjval (CityJSON validator, from
# crates.io), the Khronos glTF validator and playwright-core (npm, pinned in
# tests/clients/package-lock.json) with Debian's chromium for the browser test.
# Always: Node.js, and CesiumJS for `tetto view` (npm, pinned in
# viewer/package-lock.json). As root it uses apt-get; otherwise it says what to install.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
say() { printf 'deps.sh: %s\n' "$*" >&2; }

need=()
command -v cmake >/dev/null || need+=(cmake)
command -v g++ >/dev/null || need+=(g++)
command -v pkg-config >/dev/null || need+=(pkg-config)
# bindgen needs libclang itself; libclang-cpp (which other packages pull in) is not it.
have_libclang() {
    local g
    for g in '/usr/lib/llvm-*/lib/libclang.so*' '/usr/lib/llvm-*/lib/libclang-[0-9]*.so*' \
        '/usr/lib/*-linux-gnu/libclang-[0-9]*.so*'; do
        compgen -G "$g" >/dev/null && return 0
    done
    return 1
}
have_libclang || need+=(libclang-dev)
command -v node >/dev/null || need+=(nodejs)
command -v npm >/dev/null || need+=(npm)
for_tests=false
[ "${1:-}" = "--test" ] && for_tests=true
if $for_tests; then
    command -v ogrinfo >/dev/null || need+=(gdal-bin)
    command -v chromium >/dev/null || need+=(chromium)
    # The system python, not a pyenv/venv one: python3-qgis installs there.
    if ! QT_QPA_PLATFORM=offscreen /usr/bin/python3 -c 'import qgis.core' >/dev/null 2>&1; then
        need+=(qgis python3-qgis)
    fi
fi

if [ ${#need[@]} -gt 0 ]; then
    if [ "$(id -u)" != 0 ]; then
        say "missing packages: ${need[*]}; install them with: sudo apt-get install -y ${need[*]}"
        exit 1
    fi
    say "installing ${need[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >&2 || true
    apt-get install -y -qq --no-install-recommends "${need[@]}" >&2
fi

if $for_tests && ! command -v cjval >/dev/null && [ ! -x "${CARGO_HOME:-$HOME/.cargo}/bin/cjval" ]; then
    say "installing cjval (cargo install cjval)"
    cargo install cjval --locked --features build-binary >&2
fi

# npm ci when node_modules is missing or older than the lock file.
npm_ci() {
    local dir="$here/$1"
    if [ ! -f "$dir/node_modules/.package-lock.json" ] ||
        [ "$dir/package-lock.json" -nt "$dir/node_modules/.package-lock.json" ]; then
        say "installing $2 (npm ci in $1)"
        (cd "$dir" && npm ci --no-audit --no-fund >&2)
    fi
}
npm_ci viewer "CesiumJS for tetto view"
if $for_tests; then
    npm_ci tests/clients "the glTF validator and playwright-core"
fi

# PostgreSQL + PostGIS (installs when missing; prints the URL, which we do not need here).
"$here/scripts/pg.sh" >/dev/null
