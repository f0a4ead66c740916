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
echo "results: $out/summary.json (summary), $out/timeseries.h5 (time series)"
