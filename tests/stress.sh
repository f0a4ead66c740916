#!/usr/bin/env bash
# Stability stress tests (label stress; `ctest -L stress`). Each case must end with
# its expected outcome and, when it fails, with a clear message (quantity, step,
# cell, what to change) and exit code 3, never a hang or a silent NaN.
#   1. channel at tau = 0.501 and wall Mach 0.3: completes 4000 steps;
#   2. suspension at tau = 0.501 and wall Mach 0.3: stops with exit 3, the density
#      message and an unstable summary.json;
#   3. phi = 0.45 spheres (the densest table request) sheared at the paper's rate:
#      packs and runs 240 steps without instability;
#   4. channel to strain 100: mass conserved to 1e-10 relative, eta_r without drift.
# Usage: stress.sh LBDEM SCENES_DIR
set -u
lbdem=$1; scenes=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3; [ -x "$py" ] || py=python3
fails=0
common=(--set run.average_from=0 --set run.checkpoint_interval=0 --set run.progress_interval=0)
# wall Mach 0.3 at tau = 0.501: gamma_dot = Ma/sqrt(3) dx / (h dt), dt = (tau - 1/2)/3 dx^2/nu
g1=$("$py" -c "dx=2.5e-6; dt=0.001/3*dx*dx/1e-6; print(0.2999/3**0.5*dx/(25e-6*dt))")
s1=$("$py" -c "dx=2.5e-6; dt=0.001/3*dx*dx/1e-6; print(4000*$g1*dt)")
if timeout 600 "$lbdem" run "$scenes/channel_demo.toml" --set fluid.tau=0.501 --set flow.shear_rate=$g1 --set run.strain=$s1 \
     --set run.sample_interval=$s1 "${common[@]}" -o "$tmp/c1" > "$tmp/c1.log" 2>&1; then echo "ok: channel tau 0.501, Ma 0.3";
else echo "FAIL: channel tau 0.501, Ma 0.3"; tail -3 "$tmp/c1.log"; fails=$((fails+1)); fi
g2=$("$py" -c "dx=0.5e-6; dt=0.001/3*dx*dx/1e-6; print(0.2999/3**0.5*dx/(12.5e-6*dt))")
s2=$("$py" -c "dx=0.5e-6; dt=0.001/3*dx*dx/1e-6; print(1000*$g2*dt)")
timeout 600 "$lbdem" run "$scenes/demo.toml" --set fluid.tau=0.501 --set flow.shear_rate=$g2 --set run.strain=$s2 \
  --set run.sample_interval=$s2 --set run.check_interval=50 "${common[@]}" -o "$tmp/c2" > "$tmp/c2.log" 2>&1
rc=$?
if [ $rc -eq 3 ] && grep -q "density left \[0.5, 1.5\]" "$tmp/c2.log" && grep -q "at step [0-9]* " "$tmp/c2.log" \
   && grep -q "in cell (" "$tmp/c2.log" && grep -q "Reduce flow.shear_rate" "$tmp/c2.log" \
   && grep -q '"status": "unstable"' "$tmp/c2/summary.json"; then echo "ok: suspension tau 0.501, Ma 0.3 stops with its message";
else echo "FAIL: suspension instability (rc $rc)"; tail -3 "$tmp/c2.log"; fails=$((fails+1)); fi
if timeout 900 "$lbdem" run "$scenes/paper.toml" --set particles.alpha=1.0 --set particles.phi=0.45 --set run.strain=0.01 \
     --set run.sample_interval=0.005 "${common[@]}" -o "$tmp/c3" > "$tmp/c3.log" 2>&1; then
  echo "ok: phi 0.45 spheres packed and sheared ($(grep -o 'packed .*' "$tmp/c3.log"))";
else echo "FAIL: phi 0.45 spheres"; tail -3 "$tmp/c3.log"; fails=$((fails+1)); fi
if timeout 900 "$lbdem" run "$scenes/channel_demo.toml" --set run.strain=100 --set run.sample_interval=1 \
     "${common[@]}" -o "$tmp/c4" > "$tmp/c4.log" 2>&1 && "$py" - "$tmp/c4/summary.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
ok = abs(j["mass_relative_change"]) < 1e-10 and abs(j["eta_r"] - 1) < 1e-10 and j["eta_r_err"] < 1e-10
print("strain 100: mass change {:.3g}, eta_r - 1 = {:.3g} +- {:.2g}".format(j["mass_relative_change"], j["eta_r"] - 1, j["eta_r_err"]))
sys.exit(0 if ok else 1)
PY
then echo "ok: strain 100 channel"; else echo "FAIL: strain 100 channel"; fails=$((fails+1)); fi
[ $fails -eq 0 ]
