# The README's two commands: `make demo` and `make test`.
SHELL := /bin/bash
CARGO ?= cargo

.PHONY: demo test deps lint bench

## Install missing system packages (cmake, g++, libclang-dev, PostgreSQL + PostGIS);
## `scripts/deps.sh --test` adds GDAL, QGIS and cjval for the tests.
deps:
	scripts/deps.sh

## The whole pipeline on a generated town, in a private PostGIS; prints a summary.
demo: deps
	$(CARGO) run --release --quiet -- demo

## Every test: unit tests and integration tests against a real PostGIS, with the
## worker's fault injection compiled in (feature test-hooks, src/worker/testhooks.rs).
## A plain release binary is built first and kept as tetto-plain, for
## tests/test_hooks_off.rs (the plain build ignores TETTO_TEST_HOOKS); an example is
## built with it so that the dependencies get the features the tests give them (the
## dev-dependencies') and are compiled once, not twice. A test whose
## tool or shared data is missing fails; with TETTO_ALLOW_SKIP=1 it skips instead, and
## the skipped tests are listed at the end (scripts/skipped.sh).
RELEASE_DIR = $(abspath $(or $(CARGO_TARGET_DIR),target))/release
test: export TETTO_SKIP_LOG := $(CURDIR)/target/tetto-skipped.txt
test:
	scripts/deps.sh --test
	mkdir -p target && rm -f "$$TETTO_SKIP_LOG"
	$(CARGO) build --release --bin tetto --example recon_eval
	cp "$(RELEASE_DIR)/tetto" "$(RELEASE_DIR)/tetto-plain"
	TETTO_PLAIN_BIN="$(RELEASE_DIR)/tetto-plain" TETTO_TEST_ADMIN_URL="$$(scripts/pg.sh)" \
		$(CARGO) test --release --all-targets --features test-hooks; \
	    status=$$?; scripts/skipped.sh; exit $$status

## Figures for the record (not tests): a generated city through import, work and store
## in a private PostGIS, then reconstruction quality and speed on a generated town and,
## when the shared data is there, on the Delft test area.
DELFT ?= /work/shared/data/delft-3dfier-ahn3-bgt
bench:
	$(CARGO) run --release --quiet -- bench e2e
	$(CARGO) run --release --quiet --example recon_synth_eval
	if [ -d "$(DELFT)" ]; then $(CARGO) run --release --quiet --example recon_eval -- "$(DELFT)"; fi

## Formatting and lints as CI would want them, with and without the test hooks.
lint:
	$(CARGO) fmt --check
	$(CARGO) clippy --release --all-targets -- -D warnings
	$(CARGO) clippy --release --all-targets --features test-hooks -- -D warnings
