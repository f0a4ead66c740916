#!/usr/bin/env bash
# Sets up everything on a fresh Debian 12 machine, builds the release preset and
# runs the main job on the default scene.
#   ./run-demo.sh [SCENE.toml] [lbdem run options]
set -euo pipefail
cd "$(dirname "$0")"
scripts/setup.sh release
scene=${1:-scenes/demo.toml}; shift || true
out=results/demo
build/release/bin/lbdem run "$scene" -o "$out" "$@"
echo
# Debian's python3 (with python3-h5py and python3-matplotlib from the setup).
py=/usr/bin/python3; [ -x "$py" ] || py=python3
"$py" - "$out/summary.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
keys = ["status", "phi", "alpha", "n_particles", "eta_r", "eta_r_err", "eta_r_wall", "eta_r_volume",
        "N1", "N1_err", "N2", "N2_err", "eta_p_fraction", "R_c", "R_d", "strain_window", "seconds"]
print("summary:")
for k in keys:
    if k in j:
        print("  {:16s} {}".format(k, j[k]))
PY
"$py" scripts/plot_run.py "$out"
echo "results: $out/summary.json (summary), $out/timeseries.h5 (time series), $out/packing.h5, $out/plots/"
