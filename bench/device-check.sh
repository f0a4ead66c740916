#!/usr/bin/env bash
# Device check (issue 6): on a machine with an NVIDIA GPU, build the offload-nvptx
# preset, run its test suite with kernels on the device, and print MLUPS for the
# fluid kernel and the coupled step. Meant to finish in under 8 minutes on a
# 16-core host; output also goes to results/device-check/ (log + JSON).
#   bench/device-check.sh
# Exit: 0 all passed; 1 a test failed; 2 no GPU or kernels did not run on it.
set -uo pipefail
cd "$(dirname "$0")/.."
out=results/device-check; mkdir -p "$out"
log=$out/log.txt; : > "$log"
say() { echo "$@" | tee -a "$log"; }
t0=$(date +%s)
stamp() { say "device-check: $1 at $(( $(date +%s) - t0 )) s"; }

if ! nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader 2>&1 | tee -a "$log"; then
  say "device-check: no NVIDIA GPU visible (nvidia-smi failed); nothing to check"; exit 2
fi
# gcc-12-offload-nvptx and the libraries (apt, when a mirror can be reached)
scripts/setup.sh offload-nvptx 2>&1 | tail -3 | tee -a "$log" || { say "device-check: build failed"; exit 1; }
stamp "built"

export OMP_TARGET_OFFLOAD=MANDATORY
bin=build/offload-nvptx/bin
# Where the kernels run (GCC ignores MANDATORY without a device: lbdem probes it).
where=$("$bin/lbdem" run scenes/couette.toml --set run.strain=0.002 --set run.progress_interval=0 \
        -o "$out/couette" 2>&1 | grep "kernels" || true)
say "$where"
if ! grep -q "run on the device" <<< "$where"; then
  say "device-check: kernels did not run on the GPU (see above)"; exit 2
fi

rc=0
ctest --preset offload-nvptx -j 4 --timeout 400 2>&1 | tail -25 | tee -a "$log" || rc=1
stamp "tests done (rc $rc)"

"$bin/lbdem-bench" --benchmark_filter='kernel_aa/(double|float)/paper300x100x100/threads:2' \
  --benchmark_min_time=0.3 --benchmark_out="$out/fluid.json" --benchmark_out_format=json 2>&1 | tee -a "$log"
"$bin/lbdem-bench-coupling" --benchmark_filter='coupled_step/alpha:(0.4|1.0)/phi:0.(1|4)' \
  --benchmark_min_time=0.5 --benchmark_out="$out/coupling.json" --benchmark_out_format=json 2>&1 | tee -a "$log"
stamp "benchmarks done"

python3 - "$out" <<'PY' | tee -a "$log"
import json, sys
d = sys.argv[1]
for f in ("fluid.json", "coupling.json"):
    try:
        for b in json.load(open(f"{d}/{f}"))["benchmarks"]:
            print(f'{b["name"]:70s} MLUPS {b.get("MLUPS", float("nan")):9.1f}')
    except (OSError, ValueError, KeyError) as e:
        print(f"{f}: no results ({e})")
PY
stamp "finished"
exit $rc
