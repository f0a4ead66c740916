#!/usr/bin/env bash
# Long validation (label long): the demo suspension (scenes/demo.toml: 24 oblate
# spheroids, alpha = 0.4, phi = 0.2, strain 15, statistics over 3-15) checked against
#   S1: Sigma12 by the wall route and by the volume route agree within 2 %;
#   S2: the contact stress has a negative trace (repulsive contacts);
#   G1: R_d within [r2/r*, r1/r*];
#   pure-fluid sanity: the run completed and its mass changed by < 1e-3.
# Usage: suspension_long.sh LBDEM SCENES_DIR
set -u
lbdem=$1; scenes=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
"$lbdem" run "$scenes/demo.toml" --set run.progress_interval=60 -o "$tmp/run" > "$tmp/log" 2>&1 || { echo "FAIL: run"; cat "$tmp/log"; exit 1; }
/usr/bin/env python3 - "$tmp/run/summary.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
w, v = j["eta_r_wall"], j["eta_r_volume"]
rs = (5.0 * 5.0 * 2.0) ** (1 / 3)  # r* of the (5, 5, 2) um shape, any unit
ok = True
def check(name, cond, text):
    global ok
    print(("ok  " if cond else "FAIL") + " " + name + ": " + text)
    ok = ok and cond
check("S1", abs(v / w - 1) < 0.02, "eta_r wall {:.4f} +- {:.4f}, volume {:.4f} +- {:.4f}, ratio {:.4f}".format(
      w, j["eta_r_wall_err"], v, j["eta_r_volume_err"], v / w))
check("S2", j["contact_stress_trace"] < 0, "tr Sigma^c = {:.4g} Pa".format(j["contact_stress_trace"]))
check("G1", j["R_d"] is not None and 2.0 / rs <= j["R_d"] <= 5.0 / rs, "R_d = {} in [{:.3f}, {:.3f}]".format(j["R_d"], 2 / rs, 5 / rs))
check("mass", abs(j["mass_relative_change"]) < 1e-3, "relative mass change {:.3g}".format(j["mass_relative_change"]))
print("N1* {:.4f} +- {:.4f}, N2* {:.4f} +- {:.4f}, contact share {:.4f}, R_c {:.3f}".format(
      j["N1"], j["N1_err"], j["N2"], j["N2_err"], j["eta_p_fraction"], j["R_c"]))
sys.exit(0 if ok else 1)
PY
