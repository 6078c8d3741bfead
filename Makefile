# grasp-rs — the one test command is `make test` (what .ci/run calls).
#
# It needs only a Rust toolchain and CPython >= 3.10 with venv support; everything else
# comes from the package registries.

CARGO ?= cargo
SHELL := /bin/bash

.PHONY: test rust-test lint run bench bench-peer doc clean py-venv py-build py-test fuzz-smoke fuzz-long

## Every check, Rust and Python: formatting, clippy, cargo tests, docs.
test: lint rust-test doc py-test fuzz-smoke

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

## Peer benchmark in one Python process (not part of `test`): grasp_rs against Pinocchio
## (FK + fingertip Jacobians) and scipy-HiGHS (the focus LP); Pinocchio is the `pin` wheel.
bench-peer: py-build
	$(VENV_BIN)/python -m pip install --quiet --disable-pip-version-check pin
	$(VENV_BIN)/python benches/peer_pinocchio.py --json benches/peer_pinocchio.json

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

# ---- Fuzzing (fuzz/: cargo-fuzz + libFuzzer on the stable toolchain) ------------------
# `--sanitizer none` is what makes cargo-fuzz work on stable: it then passes only stable
# rustc flags (`-Cpasses=sancov-module`, `-Cllvm-args=-sanitizer-coverage-…`, `--cfg
# fuzzing`), no `-Z`. The code is `unsafe`-free, so AddressSanitizer would add little.
CARGO_FUZZ_VERSION := 0.13.2
TOOLS := $(CURDIR)/.tools
CARGO_FUZZ := $(TOOLS)/bin/cargo-fuzz
FUZZ_TARGETS := obj stl urdf scene stability
## The smoke run: per target, the whole committed corpus, then seeded mutations for at
## most FUZZ_SECONDS seconds or FUZZ_RUNS executions. New inputs go to fuzz/target/smoke/
## (the committed corpus is only read).
FUZZ_SECONDS ?= 10
FUZZ_RUNS ?= 200000
## Long runs (`make fuzz-long`): seconds per target.
FUZZ_LONG_SECONDS ?= 300

$(CARGO_FUZZ):
	$(CARGO) install --locked --root $(TOOLS) --version $(CARGO_FUZZ_VERSION) cargo-fuzz

## Short seeded run of every fuzz target (part of `make test`).
fuzz-smoke: $(CARGO_FUZZ)
	cd fuzz && $(CARGO) fmt --check
	cd fuzz && $(CARGO_FUZZ) fuzz build --sanitizer none --dev
	set -e; for t in $(FUZZ_TARGETS); do \
	  rm -rf fuzz/target/smoke/$$t && mkdir -p fuzz/target/smoke/$$t fuzz/artifacts/$$t; \
	  if ! (cd fuzz && $(CARGO_FUZZ) fuzz run --sanitizer none --dev $$t target/smoke/$$t corpus/$$t -- \
	    -seed=1 -runs=$(FUZZ_RUNS) -max_total_time=$(FUZZ_SECONDS) -timeout=10 \
	    -artifact_prefix=artifacts/$$t/ -print_final_stats=1 > target/smoke/$$t.log 2>&1); then \
	    tail -n 60 fuzz/target/smoke/$$t.log; echo "fuzz target $$t failed (log: fuzz/target/smoke/$$t.log)"; exit 1; \
	  fi; \
	  echo "fuzz $$t: $$(grep -E '^Done|stat::number_of_executed_units' fuzz/target/smoke/$$t.log | tr '\n' ' ')"; \
	done

## Long runs, release build, one target after another; new inputs go to fuzz/target/long/.
fuzz-long: $(CARGO_FUZZ)
	set -e; for t in $(FUZZ_TARGETS); do \
	  mkdir -p fuzz/target/long/$$t fuzz/artifacts/$$t; \
	  (cd fuzz && $(CARGO_FUZZ) fuzz run --sanitizer none $$t target/long/$$t corpus/$$t -- \
	    -max_total_time=$(FUZZ_LONG_SECONDS) -len_control=0 -timeout=10 \
	    -artifact_prefix=artifacts/$$t/ -print_final_stats=1); \
	done
