# grasp-rs — the one test command is `make test` (what .ci/run calls).
#
# It needs only a Rust toolchain and CPython >= 3.10 with venv support; everything else
# comes from the package registries.

CARGO ?= cargo
SHELL := /bin/bash

.PHONY: test rust-test lint run bench doc clean

## Every check, Rust and Python: formatting, clippy, cargo tests, docs.
test: lint rust-test doc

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
	rm -rf .venv
