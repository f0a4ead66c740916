#!/usr/bin/env bash
# Graceful stop (core/stop.hpp): a run asked to stop by SIGTERM stops at its
# next sample step, and one with run.max_wall_time at a sample step, with a
# checkpoint and exit code 4, and `lbdem run --restart` then ends in the same
# state bit for bit as a run that was never stopped (equal summary.json state_checksum: populations and
# particles). A second signal ends the run at once (exit 128 + 15). A sweep passes
# SIGTERM on to its running case, exits 4, and on its next start resumes that case
# from the checkpoint, again to the same bits as an uninterrupted run of the case;
# with --max-wall-time it gives its cases the time left.
# Usage: stop.sh LBDEM SCENES_DIR
set -u
lbdem=$1; scenes=$(cd "$2" && pwd)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3; [ -x $py ] || py=python3
get() { $py -c "import json,sys; j=json.load(open(sys.argv[1])); print(j.get(sys.argv[2]))" "$1" "$2"; }
fails=0
fail() { echo "FAIL: $*"; fails=$((fails+1)); }
# wait_for FILE PATTERN: until FILE holds PATTERN (at most 60 s)
wait_for() { for _ in $(seq 1 600); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done; return 1; }
scene=(--set run.strain=2 --set run.checkpoint_interval=0 --set run.sample_interval=0.02)

"$lbdem" run "$scenes/demo.toml" "${scene[@]}" --set run.progress_interval=0 -o "$tmp/ref" > "$tmp/ref.log" 2>&1 ||
  { echo "FAIL: reference run"; cat "$tmp/ref.log"; exit 1; }
ref=$(get "$tmp/ref/summary.json" state_checksum)
total=$(get "$tmp/ref/summary.json" steps)
# steps per sample: run.sample_interval (0.02) x steps per strain
ss=$($py -c "import json,sys; print(round(0.02 * json.load(open(sys.argv[1]))['lattice']['steps_per_strain']))" "$tmp/ref/summary.json")

# 1. SIGTERM once the run is stepping: exit 4, status "stopped" at a sample step, a checkpoint.
"$lbdem" run "$scenes/demo.toml" "${scene[@]}" --set run.progress_interval=0.2 -o "$tmp/term" > "$tmp/term.log" 2>&1 &
pid=$!
wait_for "$tmp/term.log" "^  step " || fail "no progress line from the run"
kill -TERM $pid; wait $pid; rc=$?
steps=$(get "$tmp/term/summary.json" steps)
if [ $rc -ne 4 ]; then fail "SIGTERM: exit code $rc, expected 4"; cat "$tmp/term.log"
elif [ "$(get "$tmp/term/summary.json" status)" != stopped ] || [ "$(get "$tmp/term/summary.json" stop_reason)" != SIGTERM ]; then
  fail "SIGTERM: summary status/stop_reason not stopped/SIGTERM"
elif [ ! -e "$tmp/term/checkpoint.h5" ] || [ ! -e "$tmp/term/timeseries.h5" ]; then fail "SIGTERM: no checkpoint or time series"
elif [ "$steps" -ge "$total" ] || [ $((steps % ss)) -ne 0 ]; then fail "SIGTERM: stopped at step $steps (of $total), not at a sample step (multiples of $ss)"
else echo "ok: SIGTERM stopped the run at step $steps of $total (exit 4, checkpoint written)"; fi
"$lbdem" run --restart "$tmp/term" > "$tmp/term2.log" 2>&1 || { fail "restart after SIGTERM"; cat "$tmp/term2.log"; }
got=$(get "$tmp/term/summary.json" state_checksum)
if [ "$got" = "$ref" ]; then echo "ok: stopped + restart = uninterrupted run ($ref)"; else fail "stopped + restart $got vs $ref"; fi

# 2. run.max_wall_time: the same, by the clock; the restart lifts the limit.
"$lbdem" run "$scenes/demo.toml" "${scene[@]}" --set run.max_wall_time=1 --set run.progress_interval=0 -o "$tmp/wall" > "$tmp/wall.log" 2>&1
rc=$?
reason=$(get "$tmp/wall/summary.json" stop_reason)
if [ $rc -ne 4 ] || [ "${reason#run.max_wall_time}" = "$reason" ]; then fail "max_wall_time: exit $rc, stop_reason '$reason'"; cat "$tmp/wall.log"
else echo "ok: run.max_wall_time = 1 s stopped the run at step $(get "$tmp/wall/summary.json" steps) (exit 4)"; fi
"$lbdem" run --restart "$tmp/wall" --set run.max_wall_time=0 > "$tmp/wall2.log" 2>&1 || { fail "restart after max_wall_time"; cat "$tmp/wall2.log"; }
got=$(get "$tmp/wall/summary.json" state_checksum)
if [ "$got" = "$ref" ]; then echo "ok: wall-time stop + restart = uninterrupted run"; else fail "wall-time stop + restart $got vs $ref"; fi

# 3. Two signals in turn (signal_twice NAME SIG; sets rc): samples far apart, so
# that the first stop is still under way when the second signal comes (a signal
# sent while the same one is pending would merge with it).
signal_twice() {
  "$lbdem" run "$scenes/demo.toml" "${scene[@]}" --set run.sample_interval=1 --set run.progress_interval=0.2 \
    -o "$tmp/$1" > "$tmp/$1.log" 2>&1 &
  local pid=$!
  wait_for "$tmp/$1.log" "^  step " || fail "$1: no progress line from the run"
  kill -"$2" $pid; wait_for "$tmp/$1.log" "^  stop " || fail "$1: the first $2 was not seen"
  kill -"$2" $pid; wait $pid; rc=$?
}
# A second SIGTERM: the run ends at once, by the signal.
signal_twice twice TERM
if [ $rc -eq 143 ] && [ ! -e "$tmp/twice/summary.json" ]; then echo "ok: a second SIGTERM ends the run at once (exit 143)"
else fail "second SIGTERM: exit $rc (expected 143), summary.json $( [ -e "$tmp/twice/summary.json" ] && echo written || echo absent)"; fi
# SIGUSR1 (what a sweep passes on) asks for the same stop, and twice is still a stop.
signal_twice usr1 USR1
if [ $rc -eq 4 ] && [ "$(get "$tmp/usr1/summary.json" stop_reason)" = SIGUSR1 ]; then echo "ok: SIGUSR1 twice stops the run (exit 4)"
else fail "SIGUSR1 twice: exit $rc (expected 4)"; cat "$tmp/usr1.log"; fi

# 4. A sweep: SIGTERM to the sweep goes on to the running case; the next sweep
# resumes it, and Ctrl-C (SIGINT to the whole process group: the sweep passes it
# on, and the case gets it too, which must not count as a second signal) stops
# it again; the third sweep ends it, bit for bit as its uninterrupted run.
sed -e "s|^scene = .*|scene = \"$scenes/demo.toml\"|" -e "s|^output = .*|output = \"$tmp/sw\"|" \
    -e 's|"run.strain" = 1.0|"run.strain" = 2.0|' "$scenes/demo-sweep.toml" > "$tmp/sweep.toml"
"$lbdem" sweep "$tmp/sweep.toml" > "$tmp/sw.log" 2>&1 &
pid=$!
wait_for "$tmp/sw.log" "phi0.1 started" || fail "the sweep's first case did not start"
sleep 1
kill -TERM $pid; wait $pid; rc=$?
name=$(sed -n 's/.*\] \(phi[0-9.]*\) stopped (resumes.*/\1/p' "$tmp/sw.log")
if [ $rc -eq 4 ] && [ -n "$name" ] && [ "$(get "$tmp/sw/$name/summary.json" status)" = stopped ]; then
  echo "ok: SIGTERM stopped the sweep (exit 4) and its running case $name"
else fail "sweep SIGTERM: exit $rc"; cat "$tmp/sw.log"; name=phi0.1; fi
setsid "$lbdem" sweep "$tmp/sweep.toml" > "$tmp/sw2.log" 2>&1 &
pid=$!
wait_for "$tmp/sw2.log" "$name resumed from its checkpoint" || fail "the stopped case $name was not resumed"
sleep 0.5
kill -INT -- -$pid; wait $pid; rc=$?
if [ $rc -eq 4 ] && grep -q "$name stopped (resumes" "$tmp/sw2.log"; then echo "ok: Ctrl-C (SIGINT to the group) stopped the sweep and $name (exit 4)"
elif grep -q "$name completed" "$tmp/sw2.log"; then echo "note: $name finished before the SIGINT"
else fail "sweep SIGINT to the group: exit $rc"; cat "$tmp/sw2.log"; fi
"$lbdem" sweep "$tmp/sweep.toml" > "$tmp/sw3.log" 2>&1 || { fail "sweep after the stops"; cat "$tmp/sw3.log"; }
"$lbdem" run "$scenes/demo.toml" --set run.strain=2 --set run.average_from=0.3 --set run.checkpoint_interval=0.2 \
  --set particles.phi=${name#phi} --set run.progress_interval=0 -o "$tmp/case" > /dev/null 2>&1 || fail "straight run of the case"
a=$(get "$tmp/sw/$name/summary.json" state_checksum); b=$(get "$tmp/case/summary.json" state_checksum)
if [ "$a" = "$b" ]; then echo "ok: the stopped and resumed case = its uninterrupted run ($a)"; else fail "resumed case $a vs $b"; fi
# 5. A sweep's --max-wall-time: each case gets the time left as its
# --max-wall-time, and the sweep exits 4; a negative limit is refused with the
# allowed range.
sed -e "s|^output = .*|output = \"$tmp/swl\"|" "$tmp/sweep.toml" > "$tmp/sweep_wall.toml"
"$lbdem" sweep "$tmp/sweep_wall.toml" --max-wall-time 2 > "$tmp/swl.log" 2>&1; rc=$?
reason=$(get "$tmp/swl/phi0.1/summary.json" stop_reason)
if [ $rc -eq 4 ] && [ "${reason#--max-wall-time}" != "$reason" ]; then echo "ok: sweep --max-wall-time 2 stopped the sweep (exit 4; $reason)"
else fail "sweep --max-wall-time: exit $rc, stop_reason '$reason'"; cat "$tmp/swl.log"; fi
# the limit belongs to that process only: a restart of the case by hand runs to its end
"$lbdem" run --restart "$tmp/swl/phi0.1" > "$tmp/swl_restart.log" 2>&1; rc=$?
if [ $rc -eq 0 ] && [ "$(get "$tmp/swl/phi0.1/summary.json" status)" = completed ]; then echo "ok: the case's restart by hand ran to its end"
else fail "restart of the wall-stopped case: exit $rc"; cat "$tmp/swl_restart.log"; fi
out=$("$lbdem" sweep "$tmp/sweep_wall.toml" --max-wall-time -1 2>&1); rc=$?
if [ $rc -ne 0 ] && grep -qF -- "--max-wall-time = -1" <<< "$out" && grep -qF "allowed range [0, inf)" <<< "$out"; then
  echo "ok: sweep --max-wall-time -1 is refused (exit $rc)"; else fail "sweep --max-wall-time -1: exit $rc: $out"; fi
[ $fails -eq 0 ]
