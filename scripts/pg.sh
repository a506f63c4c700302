#!/usr/bin/env bash
# Prints (on stdout) the URL of a PostgreSQL superuser connection with PostGIS, for
# development, tests and the demo. Messages go to stderr.
#
#   1. $DATABASE_URL, if set;
#   2. else the server on 127.0.0.1:5432, if one answers without a password;
#   3. else (or when TETTO_PG_PRIVATE=1) a private cluster in $TETTO_PG_DIR (default
#      target/pg) on port $TETTO_PG_PORT (default 55432),
#      created and started with the machine's PostgreSQL binaries.
#
# PostgreSQL and PostGIS are installed with apt-get when missing and we are root;
# otherwise the script says what to install and fails.
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
say() { printf 'pg.sh: %s\n' "$*" >&2; }

apt_install() {
    if [ "$(id -u)" != 0 ]; then
        say "missing packages: $*; install them with: sudo apt-get install -y $*"
        exit 1
    fi
    say "installing $*"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >&2 || true
    apt-get install -y -qq "$@" >&2
}

pg_major() { ls /usr/lib/postgresql 2>/dev/null | sort -V | tail -n 1; }

if [ -z "$(pg_major)" ]; then
    apt_install postgresql postgresql-client
fi
major=$(pg_major)
if [ ! -f "/usr/share/postgresql/$major/extension/postgis.control" ]; then
    apt_install "postgresql-$major-postgis-3" postgis
fi

if [ -n "${DATABASE_URL:-}" ]; then
    printf '%s\n' "$DATABASE_URL"
    exit 0
fi

if [ -z "${TETTO_PG_PRIVATE:-}" ] && command -v psql >/dev/null && PGCONNECT_TIMEOUT=3 psql -X -w -q -h 127.0.0.1 -p 5432 -U postgres -d postgres -Atc 'select 1' >/dev/null 2>&1; then
    printf '%s\n' "postgres://postgres@127.0.0.1:5432/postgres"
    exit 0
fi

bin=/usr/lib/postgresql/$major/bin
port=${TETTO_PG_PORT:-55432}
dir=${TETTO_PG_DIR:-$here/target/pg}
data=$dir/data
as_pg=()
if [ "$(id -u)" = 0 ]; then
    # initdb and postgres refuse to run as root.
    as_pg=(runuser -u postgres --)
fi
mkdir -p "$dir"
if [ ! -f "$data/PG_VERSION" ]; then
    say "creating a private cluster in $data"
    mkdir -p "$data"
    [ "$(id -u)" = 0 ] && chown -R postgres:postgres "$dir"
    "${as_pg[@]}" "$bin/initdb" -D "$data" -U postgres --auth=trust -E UTF8 --locale=C.UTF-8 >&2
fi
if ! "${as_pg[@]}" "$bin/pg_ctl" -D "$data" status >/dev/null 2>&1; then
    say "starting the private cluster on 127.0.0.1:$port"
    "${as_pg[@]}" "$bin/pg_ctl" -D "$data" -l "$dir/server.log" -w \
        -o "-p $port -k $dir -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=200" start >&2
fi
printf '%s\n' "postgres://postgres@127.0.0.1:$port/postgres"
