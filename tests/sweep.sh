#!/usr/bin/env bash
# A two-case sweep (scenes/demo-sweep.toml) runs, resumes after a kill, and fits:
#   1. start the sweep, SIGKILL it (and its case process) after the first case's first
#      checkpoint; 2. run the sweep again: the first case resumes from its checkpoint
#      and ends bit for bit like an uninterrupted run of the same case (state
#      checksum), the second runs; 3. a third call skips both; 4. lbdem fit on the
#      table gives the Maron-Pierce and Batchelor-Green fits. `lbdem sweep --check`
#      after the kill lists case 1 as resuming and case 2 as to run, after the
#      sweep both as done, and writes nothing.
# Usage: sweep.sh LBDEM SCENES_DIR
set -u
lbdem=$1; scenes=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
fails=0
setsid "$lbdem" sweep "$scenes/demo-sweep.toml" -t 2 > first.log 2>&1 &
pid=$!
for _ in $(seq 1 900); do [ -e results/demo-sweep/phi0.1/checkpoint.h5 ] && break; sleep 0.1; done
kill -9 -- -$pid 2>/dev/null; wait $pid 2>/dev/null
[ -e results/demo-sweep/phi0.1/summary.json ] && echo "note: case 1 finished before the kill"
# --check after the kill: case 1 resumes, case 2 is to run, nothing is written
before=$(find results -type f | sort | xargs md5sum 2>/dev/null)
"$lbdem" sweep "$scenes/demo-sweep.toml" --check > check.log 2>&1 || { echo "FAIL: sweep --check"; cat check.log; fails=$((fails+1)); }
if [ ! -e results/demo-sweep/phi0.1/summary.json ]; then
  grep -q "phi0.1 .* resumes from its checkpoint" check.log && grep -q "phi0.2 .* to run" check.log \
    || { echo "FAIL: sweep --check does not list the cases' state"; cat check.log; fails=$((fails+1)); }
  # the work left is sum over cases of cells x (steps - the step its checkpoint holds)
  /usr/bin/python3 - check.log results/demo-sweep/phi0.1/checkpoint.h5 <<'PY' || fails=$((fails+1))
import re, sys, h5py
log = open(sys.argv[1]).read()
a = h5py.File(sys.argv[2], "r").attrs["step"]
step = int(a.decode() if isinstance(a, bytes) else a)
at = int(re.search(r"phi0.1 +(\d+) steps .* at step (\d+)", log).group(2))
steps = int(re.search(r"phi0.1 +(\d+) steps", log).group(1))
cells = float(re.search(r"phi0.1 +\d+ steps on ([0-9.e+]+) M cells", log).group(1)) * 1e6
todo = float(re.search(r"to do: ([0-9.e+]+) G", log).group(1)) * 1e9
expect = cells * ((steps - step) + steps)
ok = at == step and abs(todo / expect - 1) < 1e-3
print(("ok" if ok else "FAIL") + ": --check: case 1 resumes at step %d (checkpoint: %d); to do %.4g, expected %.4g cell updates" % (at, step, todo, expect))
sys.exit(0 if ok else 1)
PY
fi
[ "$before" = "$(find results -type f | sort | xargs md5sum 2>/dev/null)" ] || { echo "FAIL: sweep --check wrote files"; fails=$((fails+1)); }
"$lbdem" sweep "$scenes/demo-sweep.toml" -t 2 > second.log 2>&1 || { echo "FAIL: second sweep"; cat second.log; exit 1; }
grep -q "phi0.1 resumed from its checkpoint" second.log || { echo "FAIL: case 1 was not resumed"; cat second.log; fails=$((fails+1)); }
# the progress lines count the cell updates run; after the last case, all of them
tail -n 3 second.log | grep -q "progress .* (100.0 %)" || { echo "FAIL: the last progress line is not at 100 %"; cat second.log; fails=$((fails+1)); }
"$lbdem" sweep "$scenes/demo-sweep.toml" -t 2 > third.log 2>&1
[ "$(grep -c 'done before, skipped' third.log)" = 2 ] || { echo "FAIL: finished cases were not skipped"; cat third.log; fails=$((fails+1)); }
"$lbdem" sweep "$scenes/demo-sweep.toml" --check > check2.log 2>&1
[ "$(grep -c 'done (skipped)' check2.log)" = 2 ] && grep -q "to do: 0 G cell updates" check2.log \
  || { echo "FAIL: sweep --check after the sweep"; cat check2.log; fails=$((fails+1)); }
# The same case without interruption.
"$lbdem" run "$scenes/demo.toml" --set run.strain=1.0 --set run.average_from=0.3 --set run.checkpoint_interval=0.2 \
  --set particles.phi=0.1 --set run.progress_interval=60 -t 2 -o direct > direct.log 2>&1 || { echo "FAIL: direct run"; exit 1; }
ck() { /usr/bin/env python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['state_checksum'])" "$1"; }
if [ "$(ck direct/summary.json)" = "$(ck results/demo-sweep/phi0.1/summary.json)" ]; then echo "ok: resumed case = uninterrupted run";
else echo "FAIL: resumed case differs from the uninterrupted run"; fails=$((fails+1)); fi
[ "$(grep -c ',completed,' results/demo-sweep/table.csv)" = 2 ] || { echo "FAIL: table"; cat results/demo-sweep/table.csv; fails=$((fails+1)); }
[ -s results/demo-sweep/table.h5 ] || { echo "FAIL: no table.h5"; fails=$((fails+1)); }
"$lbdem" fit results/demo-sweep/table.csv -o fits.json > fit.log 2>&1 || { echo "FAIL: fit"; cat fit.log; fails=$((fails+1)); }
grep -q '"model": "Maron-Pierce"' fits.json && grep -q '"model": "Batchelor-Green"' fits.json \
  || { echo "FAIL: fits.json lacks the fits"; fails=$((fails+1)); }
cat fit.log
# Cases at once must fit in memory beside each other: two demo cases (0.1 GiB each)
# with 0.15 GiB to plan for are refused before any runs, naming sweep.parallel and its range.
sed -e "s|^scene = .*|scene = \"$scenes/demo.toml\"|" -e 's|^parallel = .*|parallel = 2|' \
    -e 's|^output = .*|output = "mem-sweep"|' "$scenes/demo-sweep.toml" > mem-sweep.toml
out=$(LBDEM_MEMORY_AVAILABLE=0.15G "$lbdem" sweep mem-sweep.toml -t 2 2>&1); rc=$?
if [ $rc -eq 2 ] && grep -qF "sweep.parallel = 2" <<< "$out" && grep -qF "allowed range [1, 1]" <<< "$out" && [ ! -e mem-sweep ]; then
  echo "ok: sweep.parallel beyond the memory refused"
else echo "FAIL: sweep.parallel beyond the memory (rc $rc): $out"; fails=$((fails+1)); fi
[ $fails -eq 0 ]
