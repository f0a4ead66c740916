#!/usr/bin/env bash
# lattice.temporal_blocking (core/step_chooser.hpp): a particle-free channel run
# gives bitwise the same final state (summary.json state_checksum) whether every
# pair of steps runs in one sweep (on), as two sweeps (off), or as the timed
# choice between them (auto), at 1 and 2 threads; and each mode takes the steps
# it says (on: all pair places as pairs; off: none; auto: at least two trials in
# a run of 4800 steps, i.e. a trial, a 4000-step period and a second trial).
# Usage: temporal_blocking.sh LBDEM SCENES_DIR
set -u
lbdem=$1; scenes=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
common=(--set run.strain=5 --set run.progress_interval=0 --set run.checkpoint_interval=0)
fails=0
get() { /usr/bin/env python3 -c "import json,sys; j=json.load(open(sys.argv[1])); t=j['temporal_blocking']; print(j['state_checksum'], t['pair_steps'], t['single_steps'], t['trials'], int(t['available']))" "$1"; }
for m in off on auto; do
  for th in 1 2; do
    "$lbdem" run "$scenes/channel_demo.toml" "${common[@]}" --set lattice.temporal_blocking=$m -t $th -o "$tmp/$m$th" > "$tmp/$m$th.log" 2>&1 \
      || { echo "FAIL: run $m at $th threads"; cat "$tmp/$m$th.log"; exit 1; }
  done
done
read -r ref _ _ _ _ <<< "$(get "$tmp/off1/summary.json")"
for r in off1 off2 on1 on2 auto1 auto2; do
  read -r sum pairs singles trials avail <<< "$(get "$tmp/$r/summary.json")"
  if [ "$sum" != "$ref" ]; then echo "FAIL: $r state_checksum $sum != $ref (off, 1 thread)"; fails=$((fails+1)); fi
  if [ "$avail" -eq 0 ]; then  # a build without the one-sweep pair (offload): every step single
    [ "$pairs" -eq 0 ] || { echo "FAIL: $r took pairs without the pair sweep"; fails=$((fails+1)); }
    echo "$r: checksum $sum (no pair sweep in this build)"; continue
  fi
  case $r in
    off*) [ "$pairs" -eq 0 ] && [ "$singles" -gt 0 ] || { echo "FAIL: $r took $pairs steps in pairs"; fails=$((fails+1)); } ;;
    on*) [ "$pairs" -gt 0 ] && [ "$singles" -eq 0 ] || { echo "FAIL: $r took $singles single steps at pair places"; fails=$((fails+1)); } ;;
    auto*) [ "$trials" -ge 2 ] || { echo "FAIL: $r ran $trials trials (expected >= 2 in 4800 steps)"; fails=$((fails+1)); } ;;
  esac
  echo "$r: checksum $sum, $pairs steps in pairs, $singles single, $trials trials"
done
[ $fails -eq 0 ] && echo "ok: on, off and auto give the same bits at 1 and 2 threads"
[ $fails -eq 0 ]
