#!/usr/bin/env bash
# Restart and thread independence of a whole suspension run (scenes/demo.toml,
# shortened): equal state checksums (populations, particle positions,
# orientations and velocities; summary.json state_checksum) mean bitwise-equal runs.
#   1. 2N steps in one run = N steps + restart + N steps;
#   2. a run killed (SIGKILL) after its first checkpoint, restarted, = the full run;
#   3. the full run at 1 thread and at 3 threads = at 2 threads (same summary observables).
# Usage: restart.sh LBDEM SCENES_DIR
set -u
lbdem=$1; scenes=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
common=(--set run.average_from=0 --set run.checkpoint_interval=0.1 --set run.progress_interval=0)
sum() { /usr/bin/env python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(j['state_checksum'], j['eta_r'], j['N1'], j['R_c'], j['n_samples'])" "$1"; }
fails=0
"$lbdem" run "$scenes/demo.toml" --set run.strain=0.4 "${common[@]}" -t 2 -o "$tmp/full" > "$tmp/full.log" 2>&1 || { echo "FAIL: full run"; cat "$tmp/full.log"; exit 1; }
"$lbdem" run "$scenes/demo.toml" --set run.strain=0.2 "${common[@]}" -o "$tmp/half" > /dev/null 2>&1 || { echo "FAIL: half run"; exit 1; }
"$lbdem" run --restart "$tmp/half" --set run.strain=0.4 > "$tmp/restart.log" 2>&1 || { echo "FAIL: restart"; cat "$tmp/restart.log"; exit 1; }
ref=$(sum "$tmp/full/summary.json")
got=$(sum "$tmp/half/summary.json")
if [ "$ref" = "$got" ]; then echo "ok: N + restart + N = 2N ($ref)"; else echo "FAIL: restart differs: $ref vs $got"; fails=$((fails+1)); fi
# Kill after the first checkpoint, then restart.
"$lbdem" run "$scenes/demo.toml" --set run.strain=0.4 "${common[@]}" -o "$tmp/killed" > /dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do [ -e "$tmp/killed/checkpoint.h5" ] && break; sleep 0.1; done
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
if [ -e "$tmp/killed/summary.json" ]; then echo "note: the run finished before it could be killed"; fi
if [ ! -e "$tmp/killed/timeseries.h5.part" ] && [ ! -e "$tmp/killed/timeseries.h5" ]; then
  echo "FAIL: the killed run left no time series"; fails=$((fails+1)); fi
"$lbdem" run --restart "$tmp/killed" > "$tmp/killed.log" 2>&1 || { echo "FAIL: restart after kill"; cat "$tmp/killed.log"; exit 1; }
got=$(sum "$tmp/killed/summary.json")
if [ "$ref" = "$got" ]; then echo "ok: killed + restart = full"; else echo "FAIL: killed + restart differs: $ref vs $got"; fails=$((fails+1)); fi
# Remapping by distance (coupling.remap_interval/remap_distance): the checkpoint
# falls between maps, so the restart must rebuild the links of the saved map and
# carry the schedule state (steps and displacement since the last map).
rm=(--set coupling.remap_interval=1000 --set coupling.remap_distance=0.05)
"$lbdem" run "$scenes/demo.toml" --set run.strain=0.4 "${common[@]}" "${rm[@]}" -o "$tmp/rfull" > /dev/null 2>&1 || { echo "FAIL: remap full run"; exit 1; }
"$lbdem" run "$scenes/demo.toml" --set run.strain=0.2 "${common[@]}" "${rm[@]}" -o "$tmp/rhalf" > /dev/null 2>&1 || { echo "FAIL: remap half run"; exit 1; }
"$lbdem" run --restart "$tmp/rhalf" --set run.strain=0.4 > "$tmp/rrestart.log" 2>&1 || { echo "FAIL: remap restart"; cat "$tmp/rrestart.log"; exit 1; }
rref=$(sum "$tmp/rfull/summary.json"); rgot=$(sum "$tmp/rhalf/summary.json")
maps=$(/usr/bin/env python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(j['remaps'], j['steps'])" "$tmp/rfull/summary.json")
read -r nmaps nsteps <<< "$maps"
if [ "$nmaps" -le 1 ] || [ $((2 * nmaps)) -ge "$nsteps" ]; then
  echo "FAIL: the distance schedule was not exercised ($nmaps maps in $nsteps steps)"; fails=$((fails+1)); fi
if [ "$rref" = "$rgot" ]; then echo "ok: remap by distance, N + restart + N = 2N ($nmaps maps in $nsteps steps)";
else echo "FAIL: remap-by-distance restart differs: $rref vs $rgot"; fails=$((fails+1)); fi
# One thread.
"$lbdem" run "$scenes/demo.toml" --set run.strain=0.4 "${common[@]}" -t 1 -o "$tmp/one" > /dev/null 2>&1 || { echo "FAIL: 1-thread run"; exit 1; }
got=$(sum "$tmp/one/summary.json")
if [ "$ref" = "$got" ]; then echo "ok: 1 thread = 2 threads"; else echo "FAIL: 1 thread differs: $ref vs $got"; fails=$((fails+1)); fi
# Three threads: chunks of rows that split the planes unevenly, and more threads
# than this machine's cores (the thread hand-off waits).
"$lbdem" run "$scenes/demo.toml" --set run.strain=0.4 "${common[@]}" -t 3 -o "$tmp/three" > /dev/null 2>&1 || { echo "FAIL: 3-thread run"; exit 1; }
got=$(sum "$tmp/three/summary.json")
if [ "$ref" = "$got" ]; then echo "ok: 3 threads = 2 threads"; else echo "FAIL: 3 threads differ: $ref vs $got"; fails=$((fails+1)); fi
[ $fails -eq 0 ]
