# The README's two commands: `make demo` and `make test`.
SHELL := /bin/bash
CARGO ?= cargo

.PHONY: demo test deps lint bench

## Install missing system packages (cmake, g++, libclang-dev, PostgreSQL + PostGIS).
deps:
	scripts/deps.sh

## The whole pipeline on a generated town, in a private PostGIS; prints a summary.
demo: deps
	$(CARGO) run --release --quiet -- demo

## Every test: unit tests and integration tests against a real PostGIS.
test: deps
	TETTO_TEST_ADMIN_URL="$$(scripts/pg.sh)" $(CARGO) test --release --all-targets

## Formatting and lints as CI would want them.
lint:
	$(CARGO) fmt --check
	$(CARGO) clippy --all-targets -- -D warnings
