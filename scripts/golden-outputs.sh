#!/usr/bin/env bash
# Golden outputs for refactors that must not change behaviour: records what every offline tool
# prints on every shipped scene, and the truth traces and summaries of the three simulated tasks
# in lockstep, then compares a later tree's outputs with them byte for byte.
#
#   scripts/golden-outputs.sh record DIR     write the outputs of this tree to DIR
#   scripts/golden-outputs.sh compare DIR    write them to a temporary folder, diff against DIR
#
# What is recorded, per scene in config/scenes/:
#   sg modes (both Φ_g variants), sg plan (JSON, table, --authors-compat), sg plot (SVG),
#   sg optimize (the planned or first candidate mode over hand0.x, 40 iterations, SVG),
#   sg sweep (that mode over hand0.x ± 2 cm, 64 seeded samples, JSON + SVG), each with its
#   exit status and stderr; plus the README's Fig. 8 and Fig. 9 runs.
# Per task (cube flip, Fig. 7 pivot, Fig. 7 slide): `sg launch --lockstep --until-done` with its
# truth trace (`--sim-trace`, compared byte for byte) and `--summary-json`. The summary also
# holds numbers sampled on the wall clock: the run's duration, the servo's period and latency,
# and what the launcher happened to see of the truth and planner topics as it polled them (the
# per-stage and per-mode tick counts, the modes list with its plan counts and min Ψ: a short
# first mode can be missed). Those fields are dropped before the comparison
# (`summary.stable.json`, see `stable_summary`): what stays is the outcome, the stages, the final
# truth and estimated poses and their errors, the faults and restarts. The raw summary is kept
# beside it for reading.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() {
  echo "usage: $0 record|compare DIR" >&2
  exit 2
}
[[ $# -eq 2 ]] || usage
action="$1"
golden="$2"
case "$action" in
  record) out="$golden"; mkdir -p "$out" ;;
  compare) [[ -d "$golden" ]] || { echo "no golden outputs in $golden" >&2; exit 2; }
           out="$(mktemp -d)"; trap 'rm -rf "$out"' EXIT ;;
  *) usage ;;
esac
command -v jq >/dev/null || { echo "jq is needed (apt-get install jq)" >&2; exit 1; }

cargo build --release -q --bins
sg=target/release/sg

# SVGs are written under a fixed relative path (the tools print the path they wrote) and then
# moved into the output folder.
svg=target/golden-svg
rm -rf "$svg"
mkdir -p "$svg"

# Runs a command, writing its stdout to $1.out, stderr to $1.err and exit status to $1.rc.
record() {
  local name="$1"
  shift
  set +e
  "$@" >"$out/$name.out" 2>"$out/$name.err"
  echo $? >"$out/$name.rc"
  set -e
  if compgen -G "$svg/*.svg" >/dev/null; then mv "$svg"/*.svg "$out/"; fi
}

# The summary without the fields sampled on the wall clock.
stable_summary() {
  jq -S 'del(.duration_s, .servo, .modes, .min_psi)
    | .stages.per_stage |= map({stage})' "$1"
}

for scene in config/scenes/*.json; do
  s="$(basename "$scene" .json)"
  record "$s.modes" "$sg" modes "$scene"
  record "$s.modes-paper" "$sg" modes "$scene" --phi-g paper
  record "$s.plan" "$sg" plan "$scene"
  record "$s.plan-table" "$sg" plan "$scene" --format table
  record "$s.plan-authors" "$sg" plan "$scene" --authors-compat
  record "$s.plot" "$sg" plot "$scene" --svg "$svg/$s.plot.svg"
  mode="$(jq -r '.selected.mode // empty' "$out/$s.plan.out")"
  [[ -n "$mode" ]] || mode="$(jq -r '.candidates[0] // empty' "$out/$s.modes.out")"
  if [[ -n "$mode" ]]; then
    record "$s.optimize" "$sg" optimize "$scene" --mode "$mode" --param hand0.x --iters 40 \
      --svg "$svg/$s.optimize.svg"
    record "$s.sweep" "$sg" sweep "$scene" --mode "$mode" --vary hand0.x=-0.02:0.02 \
      --samples 64 --seed 11 --svg "$svg/$s.sweep.svg"
  fi
done
record fig8.optimize "$sg" optimize config/scenes/finger_block_sff.json --mode sff \
  --param hand0.x --svg "$svg/fig8.optimize.svg"
record fig9.sweep "$sg" sweep config/scenes/fig9_step_crawling.json --mode llf \
  --vary env0.x=-0.2:0.2 --vary env1.x=-0.2:env0.x --samples 1000 --seed 7 \
  --svg "$svg/fig9.sweep.svg"
record fig9.sweep-grid-hfvc "$sg" sweep config/scenes/fig9_step_crawling.json --mode llf \
  --vary env0.x=-0.2:0.2 --tie env1.x=env0.x-0.1 --grid 21 --hfvc

for task in sim-cube-flip sim-finger-block sim-finger-block-slide; do
  record "$task.launch" "$sg" launch "config/$task.toml" --lockstep --until-done \
    --timeout-s 600 --iceoryx2-prefix "sg_gold_$$_${#task}_" \
    --sim-trace "$out/$task.truth.jsonl" --summary-json "$out/$task.summary.json"
  if [[ "$(cat "$out/$task.launch.rc")" != 0 ]]; then
    echo "sg launch $task failed:" >&2
    tail -20 "$out/$task.launch.err" >&2
    exit 1
  fi
  # The printed summary and the logs carry wall-clock numbers: keep only the status.
  rm -f "$out/$task.launch.out" "$out/$task.launch.err"
  stable_summary "$out/$task.summary.json" >"$out/$task.summary.stable.json"
done

if [[ "$action" == record ]]; then
  echo "recorded $(find "$out" -type f | wc -l) files in $out"
  exit 0
fi
# Compare everything but the raw summaries (wall-clock numbers, see above).
if diff -r -q -x '*.summary.json' "$golden" "$out"; then
  echo "identical: $(find "$out" -type f ! -name '*.summary.json' | wc -l) files match $golden"
else
  echo "the outputs differ from $golden (see above; diff -r $golden <new>)" >&2
  exit 1
fi
