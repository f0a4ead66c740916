#!/usr/bin/env bash
# Stability map over (tau, wall Mach number): the particle-free channel
# (scenes/channel_demo.toml, 60 x 20 x 20 cells) and the demo suspension
# (scenes/demo.toml), each run for a fixed number of steps; prints a markdown
# table of completed / unstable (with the step at which the run stopped).
#   scripts/stability_map.sh [LBDEM] > map.md
set -u
lbdem=${1:-build/release/bin/lbdem}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3; [ -x "$py" ] || py=python3
taus=(0.501 0.505 0.51 0.52 0.55 0.6 0.8 1.0 1.5 2.0)
machs=(0.05 0.1 0.2 0.3)
# shear rate for a wall Mach number: Ma = (gamma_dot h dt/dx) sqrt(3), dt = (tau - 1/2)/3 dx^2/nu
rate() { "$py" -c "import sys; tau,ma,dx,h=map(float,sys.argv[1:]); dt=(tau-0.5)/3*dx*dx/1e-6; print(min(ma, 0.2999)/3**0.5*dx/(h*dt))" "$@"; }
run_case() {  # scene dx h steps tau ma extra...
  local scene=$1 dx=$2 h=$3 steps=$4 tau=$5 ma=$6; shift 6
  local g; g=$(rate "$tau" "$ma" "$dx" "$h")
  local strain; strain=$("$py" -c "import sys; g,tau,dx,n=map(float,sys.argv[1:]); dt=(tau-0.5)/3*dx*dx/1e-6; print(n*g*dt)" "$g" "$tau" "$dx" "$steps")
  "$lbdem" run "$scene" --set fluid.tau=$tau --set flow.shear_rate=$g --set run.strain=$strain --set run.average_from=0 \
    --set run.sample_interval=$strain --set run.check_interval=50 --set run.checkpoint_interval=0 --set run.progress_interval=0 \
    --set output.timeseries=false "$@" -o "$tmp/o" > "$tmp/log" 2>&1
  local rc=$?
  if [ $rc -eq 0 ]; then echo -n "ok";
  elif [ $rc -eq 3 ]; then echo -n "unstable at step $(grep -o 'at step [0-9]*' "$tmp/log" | head -1 | cut -d' ' -f3)";
  else echo -n "error $rc: $(tail -1 "$tmp/log" | cut -c1-60)"; fi
}
for kind in channel suspension; do
  if [ $kind = channel ]; then scene=scenes/channel_demo.toml; dx=2.5e-6; h=25e-6; steps=4000;
  else scene=scenes/demo.toml; dx=0.5e-6; h=12.5e-6; steps=1000; fi
  echo "### $kind ($scene, $steps steps)"
  echo
  echo -n "| tau |"; for m in "${machs[@]}"; do echo -n " Ma $m |"; done; echo
  echo -n "| --- |"; for m in "${machs[@]}"; do echo -n " --- |"; done; echo
  for tau in "${taus[@]}"; do
    echo -n "| $tau |"
    for m in "${machs[@]}"; do echo -n " $(run_case $scene $dx $h $steps $tau $m) |"; done
    echo
  done
  echo
done
