#!/bin/bash
cd "$(dirname "$0")/../.."
for k in $(seq 1 ${1:-20}); do
  c1=$(${CLK:-/tmp/clk})
  m=$(build/release/bin/lbdem-bench --benchmark_filter='ceiling_in_place/double/paper300x100x100/threads:2' --benchmark_min_time=0.3 2>&1 | grep -o 'MLUPS=[0-9.]*' | head -1)
  c2=$(${CLK:-/tmp/clk})
  echo "$(date +%H:%M:%S) $c1 | $m | $c2"
done
