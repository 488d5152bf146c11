#!/usr/bin/env bash
# The habits CI keeps, before the tests: formatting, clippy with warnings denied, the docs
# with warnings denied, and the benchmarks compiling (they are run by hand, never timed in CI).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { echo "== $*"; "$@"; }
step cargo fmt --all --check
step cargo clippy --workspace --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" step cargo doc --workspace --no-deps
# The bench profile would build the whole dependency tree again; the test profile's build
# (opt-level 3, already made by the tests) checks the same code.
step cargo bench --no-run --profile test
