#!/usr/bin/env bash
# The end of `make test`: lists the tests that skipped for a missing tool or missing
# shared data, which they do only with TETTO_ALLOW_SKIP=1 (src/testing.rs); each
# appended a line `binary test: what is missing` to TETTO_SKIP_LOG.
set -euo pipefail
log=${TETTO_SKIP_LOG:-target/tetto-skipped.txt}
if [ -s "$log" ]; then
    echo "make test: $(sort -u "$log" | wc -l) skipped (TETTO_ALLOW_SKIP=1), not run:"
    sort -u "$log" | sed 's/^/  /'
else
    echo "make test: nothing skipped"
fi
