# grasp-rs — the one test command is `make test` (what .ci/run calls).
#
# It needs only a Rust toolchain and CPython >= 3.10 with venv support; everything else
# comes from the package registries.

CARGO ?= cargo
SHELL := /bin/bash

.PHONY: test rust-test lint run bench doc clean py-venv py-build py-test

## Every check, Rust and Python: formatting, clippy, cargo tests, docs.
test: lint rust-test doc py-test

## Plan the built-in default scene.
run:
	$(CARGO) run --release -- plan

lint:
	$(CARGO) fmt --all --check
	$(CARGO) clippy --release --workspace --all-targets -- -D warnings

rust-test:
	$(CARGO) test --release

doc:
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --release --no-deps --workspace

bench:
	$(CARGO) bench

clean:
	$(CARGO) clean
	rm -rf .venv python/grasp_rs/*.so

# ---- Python package `grasp_rs` (crates/grasp-py + python/) ---------------------------
PYTHON ?= python3
VENV := .venv
VENV_BIN := $(CURDIR)/$(VENV)/bin
VENV_STAMP := $(VENV)/.requirements-installed

## The test virtualenv: created once, re-installed only when the requirements change.
py-venv: $(VENV_STAMP)

$(VENV_STAMP): python/requirements-test.txt
	test -x $(VENV_BIN)/python || $(PYTHON) -m venv $(VENV)
	$(VENV_BIN)/python -m pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
	touch $@

## Build the extension (release, abi3) into the virtualenv as an editable install;
## incremental: cargo reuses the workspace's release artefacts.
py-build: py-venv
	VIRTUAL_ENV=$(CURDIR)/$(VENV) PATH=$(VENV_BIN):$$PATH $(VENV_BIN)/maturin develop --release --quiet

## Python tests (they also run the CLI binary, built here), the stub check and mypy on
## the package.
py-test: py-build
	# The CLI binary the tests compare against. `cargo test --no-run` resolves features
	# exactly as `rust-test` does, so after it this builds nothing (a bare
	# `cargo build -p grasp-cli` would rebuild the dependencies with other features).
	$(CARGO) test --release --no-run --quiet
	$(VENV_BIN)/python -m pytest python/tests
	$(VENV_BIN)/python -m mypy.stubtest grasp_rs._grasp_rs
	$(VENV_BIN)/python -m mypy --strict python/grasp_rs
	$(VENV_BIN)/python -m mypy python/tests
