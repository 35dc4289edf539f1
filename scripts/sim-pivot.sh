#!/usr/bin/env bash
# The servo half on the built-in simulator, as separate processes over iceoryx2: Algorithm 1
# plans the Fig. 7 pivot ("sff") at the start pose (`sg plan`), `sg action publish` holds that
# one action, `sg-hfvc-executor` servos at 500 Hz and `sg-sim` (lockstep: deterministic) plays
# the finger, the block and the table. Prints the plan, then what the simulator's ground truth
# says happened.
#
#   scripts/sim-pivot.sh [TICKS]      (default 1100 ticks = 2.2 s of simulated time)
set -euo pipefail
cd "$(dirname "$0")/.."
ticks="${1:-1100}"
setup=config/sim-finger-block.toml
scene=config/scenes/finger_block_sff.json
prefix="sg_pivot_$$_"

cargo build --release -q -p sg-sim -p sg-hfvc-executor -p sg
bin=target/release
work="$(mktemp -d)"
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"; rm -f /dev/shm/${prefix}* 2>/dev/null || true' EXIT

echo "== sg plan $scene"
"$bin/sg" plan "$scene" --format table
"$bin/sg" plan "$scene" > "$work/plan.json"

"$bin/sg-sim" --setup "$setup" --lockstep --max-ticks "$ticks" --trace "$work/truth.jsonl" \
  --iceoryx2-prefix "$prefix" 2>"$work/sim.txt" &
sim=$!
"$bin/sg" action publish "$work/plan.json" --valid-for-s 3600 --iceoryx2-prefix "$prefix" \
  >/dev/null 2>"$work/action.txt" &
action=$!
"$bin/sg-hfvc-executor" --setup "$setup" --clock driver --arm --wait-for-action \
  --iceoryx2-prefix "$prefix" 2>"$work/executor.txt" &
executor=$!

wait "$sim"
kill -TERM "$executor" "$action"
wait "$executor" "$action" || true
echo
echo "== simulated $ticks ticks of 2 ms (lockstep)"
grep -h "sg-sim: stopped\|faults" "$work/sim.txt" "$work/executor.txt" || cat "$work/sim.txt" "$work/executor.txt"
echo "modes the simulator's truth saw, ticks per mode (contacts in order: left corner on the table,"
echo "right corner on the table while within 5 mm of it, finger; the plan's \"sff\" lists the right"
echo "corner first):"
grep -o '"mode":"[a-z]*"' "$work/truth.jsonl" | sort | uniq -c | sort -rn | head -5
