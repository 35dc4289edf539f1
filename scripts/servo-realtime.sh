#!/usr/bin/env bash
# Real-time run of the servo half on the simulator: sg-sim (real-time 2 ms loop), a fixed
# "press and hold" action (config/actions/finger_block_press.json) and sg-hfvc-executor, for
# DURATION seconds (default 60). At the end the executor and the simulator print their loop
# statistics (period and state-to-command latency p50/p99/max, overruns); docs/BENCHMARKS.md
# records them. No timing is asserted anywhere: these machines are shared and noisy.
#
#   scripts/servo-realtime.sh [DURATION_S]
set -euo pipefail
cd "$(dirname "$0")/.."
duration="${1:-60}"
prefix="sg_rt_$$_"
setup=config/sim-finger-block.toml

cargo build --release -q -p sg-sim -p sg-hfvc-executor -p sg
bin=target/release
log="$(mktemp -d)"
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$log"; rm -f /dev/shm/${prefix}* 2>/dev/null || true' EXIT

"$bin/sg-sim" --setup "$setup" --realtime --iceoryx2-prefix "$prefix" 2>"$log/sim.txt" &
sim=$!
sleep 1
"$bin/sg" action publish config/actions/finger_block_press.json --valid-for-s $((duration + 30)) \
  --iceoryx2-prefix "$prefix" 2>"$log/action.txt" &
action=$!
sleep 0.5
"$bin/sg-hfvc-executor" --setup "$setup" --arm --iceoryx2-prefix "$prefix" 2>"$log/executor.txt" &
executor=$!

sleep "$duration"
kill -INT "$executor"; wait "$executor" || true
kill -INT "$sim"; wait "$sim" || true
kill -INT "$action"; wait "$action" || true
echo "== executor ($duration s, 500 Hz)"; cat "$log/executor.txt"
echo "== simulator"; cat "$log/sim.txt"
