#!/usr/bin/env bash
# The full fault-injection suite: every case of tests/tests/fault_injection.rs with
# 20 seeded fault times each (SG_FAULT_RUNS), release build, one case at a time. Prints one line
# per run and a "[case] n/N completed within tolerance" line per case; the numbers go to
# docs/BENCHMARKS.md. CI runs the same tests with one run each.
#   scripts/fault-suite.sh [RUNS] [SEED]      (default 20 runs, the tests' own seeds)
set -euo pipefail
cd "$(dirname "$0")/.."
export SG_FAULT_RUNS="${1:-20}"
if [ -n "${2:-}" ]; then export SG_FAULT_SEED="$2"; fi
cargo build --release --bins
cargo test --release -p sg-system-tests --test fault_injection -- --test-threads=1 --nocapture 2>&1 \
  | grep -E '^\[|^test |test result'
