#!/usr/bin/env bash
# What CI runs (.ci/run calls this): formatting, clippy with warnings denied, and the test
# command from the README. Installs the rustfmt/clippy components if a machine lacks them.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v cargo >/dev/null 2>&1; then
  echo "cargo is not installed: install Rust (rustup) first" >&2
  exit 1
fi
for component in rustfmt clippy; do
  if ! cargo "${component/rustfmt/fmt}" --version >/dev/null 2>&1; then
    rustup component add "$component"
  fi
done

# Property tests draw random cases; CI replays one fixed seed so that its result is
# reproducible (set PROPTEST_RNG_SEED to something else, or unset it, to explore).
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20200712}"

echo "== cargo fmt --all --check"
cargo fmt --all --check
echo "== cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings
echo "== the toolchain: the workspace declares the rust-version it is tested with"
declared="$(sed -n 's/^rust-version = "\(.*\)"/\1/p' Cargo.toml)"
actual="$(rustc --version | sed 's/^rustc \([0-9]*\.[0-9]*\).*/\1/')"
echo "declared rust-version $declared, testing with rustc $(rustc --version)"
if [[ "$actual" != "$declared" ]]; then
  echo "rustc $actual is not the declared rust-version $declared: test with $declared, or" \
    "declare the toolchain this CI tests with (Cargo.toml [workspace.package])" >&2
  exit 1
fi
echo "== the servo half must not link the planning stack (ARCHITECTURE.md, the two halves)"
# The servo half: the executor, the simulator (the driver's stand-in), the real-robot driver
# and the plumbing they share. None of them may depend on the planning stack: the mechanics
# library, the task and analysis crates, plotters, or clarabel -- except the simulator, whose
# quasi-static physics step is itself a QP solved by clarabel (the world, not the planner).
planning='^(sg-mechanics|sg-task|sg-analysis|plotters|clarabel) '
for crate in sg-hfvc-executor sg-sim sg-arm-driver sg-msgs sg-ipc sg-config; do
  forbidden="$planning"
  [[ "$crate" == sg-sim ]] && forbidden='^(sg-mechanics|sg-task|sg-analysis|plotters) '
  if cargo tree -p "$crate" -e normal --prefix none | grep -E "$forbidden"; then
    echo "$crate (servo half) depends on the planning stack (see above)" >&2
    exit 1
  fi
done
echo "== RUSTDOCFLAGS=-D warnings cargo doc --workspace --no-deps"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
echo "== cargo test --workspace (the README's test command)"
cargo test --workspace
