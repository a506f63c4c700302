#!/usr/bin/env bash
# Installs the system packages tetto needs to build and test, when they are missing:
# cmake, g++ and libclang-dev (the highs crate builds HiGHS from source), GDAL and QGIS
# with its Python bindings (the client tests open the results in ogrinfo/ogr2ogr and
# PyQGIS) and PostgreSQL with PostGIS (via scripts/pg.sh). As root it uses apt-get;
# otherwise it says what to install.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
say() { printf 'deps.sh: %s\n' "$*" >&2; }

need=()
command -v cmake >/dev/null || need+=(cmake)
command -v g++ >/dev/null || need+=(g++)
command -v pkg-config >/dev/null || need+=(pkg-config)
ls /usr/lib/llvm-*/lib/libclang*.so* >/dev/null 2>&1 || ls /usr/lib/x86_64-linux-gnu/libclang*.so* >/dev/null 2>&1 || need+=(libclang-dev)
command -v ogrinfo >/dev/null || need+=(gdal-bin)
# The system python, not a pyenv/venv one: python3-qgis installs there.
if ! QT_QPA_PLATFORM=offscreen /usr/bin/python3 -c 'import qgis.core' >/dev/null 2>&1; then
    need+=(qgis python3-qgis)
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

# PostgreSQL + PostGIS (installs when missing; prints the URL, which we do not need here).
"$here/scripts/pg.sh" >/dev/null
