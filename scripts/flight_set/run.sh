#!/usr/bin/env bash
# A fixed set of 28 flights for quick before/after comparisons (docs/results.md, "Where the
# time goes"): forest ρ 0.05 and 0.1 at 3 m/s, ρ 0.075 and 0.1 at 5 m/s (pairs 0-4, seed 1),
# and 8 disaster flights. Two at a time.
#   scripts/flight_set/run.sh build/arcnav OUT [PLANNER] [extra fly flags...]
#   python3 scripts/flight_set/summarize.py OUT_A OUT_B ...
set -euo pipefail
if (( $# < 2 )); then
  echo "usage: $0 ARCNAV OUT [PLANNER] [extra fly flags...]" >&2
  exit 2
fi
bin=$1; out=$2; planner=${3:-forward_arc}
shift $(( $# < 3 ? $# : 3 ))
mkdir -p "$out"
pids=()
fly() {
  local name=$1; shift
  "$bin" fly "$@" --planner "$planner" "${extra[@]}" --no-plot --no-replay --out "$out/$name" \
    > "$out/$name.log" 2>&1 &
  pids+=($!)
  if (( ${#pids[@]} == 2 )); then wait "${pids[@]}" || true; pids=(); fi
}
extra=("$@")
for d in 0.05 0.1; do for p in 0 1 2 3 4; do fly "f_d${d}_v3_p$p" --density $d --speed 3 --pair $p; done; done
for d in 0.075 0.1; do for p in 0 1 2 3 4; do fly "f_d${d}_v5_p$p" --density $d --speed 5 --pair $p; done; done
for c in "cave2 1 2" "sewer5 6 0" "sewer1 4 0" "industry2 5 2" "cave1 2 1" "sewer6 0 2" "mine 1 0" "sewer2 2 3"; do
  set -- $c
  fly "d_$1_$2_$3" --scene $1 --pair $2 --run $3
done
(( ${#pids[@]} == 0 )) || wait "${pids[@]}" || true
echo "flight set: $(ls "$out"/*/result.json | wc -l) of 28 flights -> $out"
