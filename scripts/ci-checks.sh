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
echo "== the servo must not link the planner's solver stack (ARCHITECTURE.md §2)"
if cargo tree -p sg-hfvc-executor -e normal --prefix none | grep -E '^(clarabel|sg-mechanics) ' ; then
  echo "sg-hfvc-executor depends on the solver stack (see above)" >&2
  exit 1
fi
echo "== cargo test --workspace (the README's test command)"
cargo test --workspace
