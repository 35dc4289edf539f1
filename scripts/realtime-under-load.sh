#!/usr/bin/env bash
# A real-time Fig. 7 task (default the pivot, config/sim-finger-block.toml; SETUP overrides it,
# e.g. config/sim-finger-block-slide.toml), RUNS times in a row (default 20), while a second task runs
# beside it the whole time: the lockstep cube flip in a loop on its own iceoryx2 prefix (four
# processes, about one core of this 2-core machine). Prints one line per pivot and the count
# that completed within tolerance; the numbers go to docs/BENCHMARKS.md.
#   scripts/realtime-under-load.sh [RUNS] [SETUP]
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-20}"
setup="${2:-config/sim-finger-block.toml}"
cargo build --release --bins
bin=target/release
work=$(mktemp -d)
trap 'kill $load 2>/dev/null || true; wait 2>/dev/null; rm -rf "$work"' EXIT
( while true; do
    "$bin/sg" launch config/sim-cube-flip.toml --until-done --iceoryx2-prefix sg_load_ \
      >/dev/null 2>&1 || true
  done ) &
load=$!
sleep 2
ok=0
for i in $(seq 1 "$runs"); do
  json="$work/pivot$i.json"
  if "$bin/sg" launch "$setup" --realtime --until-done --summary-json "$json" \
      --iceoryx2-prefix "sg_rt${i}_" >/dev/null 2>"$work/pivot$i.err"; then
    ok=$((ok + 1))
  fi
  python3 - "$json" "$i" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
sv = s.get("servo") or {}
print(f"run {sys.argv[2]}: success {s['success']}, {s['end']}, final {s['final_position_error_m']*1e3:.2f} mm / "
      f"{s['final_angle_error_rad']*57.29578:.2f} deg, faults {s['faults']}, servo period max {sv.get('period_max_us', 0):.0f} us, "
      f"overruns {sv.get('overruns')}")
PY
done
echo "$ok/$runs real-time runs of $setup completed within tolerance with the lockstep cube flip looping beside them"
