#!/usr/bin/env bash
# lbdem run on bad scenes: each must exit non-zero and name the key, the value
# and the allowed range (or allowed values). Also checks that a good run writes
# summary.json and timeseries.h5.  Usage: driver_errors.sh LBDEM SCENES_DIR
set -u
lbdem=$1; scenes=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fails=0; passes=0
expect_error() {  # expect_error "pattern1|pattern2..." args...
  local patterns=$1; shift
  local out rc
  out=$("$lbdem" run "$@" -o "$tmp/out" 2>&1); rc=$?
  if [ $rc -eq 0 ]; then echo "FAIL (exit 0): $*"; fails=$((fails+1)); return; fi
  IFS='|' read -ra pats <<< "$patterns"
  for p in "${pats[@]}"; do
    if ! grep -qF -- "$p" <<< "$out"; then
      echo "FAIL (message lacks '$p'): $*"; echo "  got: $out"; fails=$((fails+1)); return
    fi
  done
  passes=$((passes+1))
}
demo=$scenes/channel_demo.toml
expect_error "fluid.tau = 0.5|allowed range (0.5, 10]" "$demo" --set fluid.tau=0.5
expect_error "fluid.tau = -1|allowed range" "$demo" --set fluid.tau=-1
expect_error "fluid.tau|must be a number" "$demo" --set 'fluid.tau="fast"'
expect_error "unknown key run.strian|--set" "$demo" --set run.strian=1
expect_error "run.max_wall_time = -5|allowed range [0, inf] s" "$demo" --set run.max_wall_time=-5
expect_error "lattice.precision = \"half\"|allowed values: double, float" "$demo" --set lattice.precision=half
expect_error "lattice.temporal_blocking = \"yes\"|allowed values: auto, on, off" "$demo" --set lattice.temporal_blocking=yes
expect_error "flow.shear_rate = 1e+06|Mach|allowed range (0," "$demo" --set flow.shear_rate=1e6
expect_error "domain.dx = 7e-06|does not divide" "$demo" --set domain.dx=7e-6
expect_error "run.strain = 0|allowed range (0," "$demo" --set run.strain=0
expect_error "run.average_from = -1|allowed range [0, inf]" "$demo" --set run.average_from=-1
expect_error "domain.length|array of 3 numbers" "$demo" --set domain.length=1
expect_error "fluid.tau = 0.5|allowed range (0.5, 10]" "$demo" --check --set fluid.tau=0.5
# --check on a good scene: exit 0, the units printed, nothing written
out=$("$lbdem" run "$scenes/demo.toml" --check --set lattice.scheme=pull -o "$tmp/checked" 2>&1); rc=$?
if [ $rc -ne 0 ] || ! grep -q "scene OK" <<< "$out" || ! grep -q "two grids" <<< "$out" || \
   ! grep -q "24 spheroids" <<< "$out" || [ -e "$tmp/checked" ]; then
  echo "FAIL: run --check on a good scene (rc $rc, output dir written: $([ -e "$tmp/checked" ] && echo yes || echo no))"
  echo "  got: $out"; fails=$((fails+1))
else passes=$((passes+1)); fi
expect_error "cannot read scene file" "$tmp/missing.toml"
printf '[domain\nlength = 1\n' > "$tmp/bad.toml"
expect_error "TOML syntax error" "$tmp/bad.toml"
printf '[domain]\nlength = [1e-5, 1e-5, 1e-5]\ndx = 1e-6\n[run]\nstrain = 1\n' > "$tmp/nodrive.toml"
expect_error "missing key flow.shear_rate|allowed range (0, inf]" "$tmp/nodrive.toml"
spin=$scenes/validation/sphere_spin.toml
expect_error "touches a wall|allowed centre range" "$spin" --set 'particles.list=[{center=[20e-6,3e-6,16e-6], r1=6e-6, r2=6e-6}]'
expect_error "particles.list[0].motion = \"wobble\"|allowed values: free, fixed" "$spin" --set 'particles.list=[{center=[20e-6,20e-6,16e-6], r1=6e-6, r2=6e-6, motion="wobble"}]'
P='center=[20e-6,20e-6,16e-6], r1=6e-6, r2=6e-6'
expect_error "velocity is only for motion = \"prescribed\"|motion is \"free\"" "$spin" --set "particles.list=[{$P, velocity=[1e-3,0,0]}]"
expect_error "velocity[1] = 0.001|into a wall|allowed value 0" "$spin" --set 'validation.kind=""' --set "particles.list=[{$P, motion=\"prescribed\", velocity=[0,1e-3,0]}]"
expect_error "particles.list[0].angular_velocity|array of 3 numbers" "$spin" --set 'validation.kind=""' --set "particles.list=[{$P, motion=\"prescribed\", angular_velocity=5}]"
expect_error "surface speed|= 60 m/s|allowed range [0," "$spin" --set 'validation.kind=""' --set "particles.list=[{$P, motion=\"prescribed\", angular_velocity=[0,0,1e7]}]"
expect_error "validation.kind = \"sphere_spin\" measures a free particle|is \"prescribed\"" "$spin" --set "particles.list=[{$P, motion=\"prescribed\"}]"
expect_error "unknown key particles.list[0].radius" "$spin" --set 'particles.list=[{center=[20e-6,20e-6,16e-6], r1=6e-6, r2=6e-6, radius=1}]'
expect_error "particles.list[0].r2 = -1e-06|allowed range (0, inf]" "$spin" --set 'particles.list=[{center=[20e-6,20e-6,16e-6], r1=6e-6, r2=-1e-6}]'
paper=$scenes/paper.toml
expect_error "particles.phi = 0.6|allowed range [0, 0.45]" "$paper" --set particles.phi=0.6
expect_error "particles.alpha = 0.5|allowed values: 0.4, 0.6, 0.8, 1.0" "$paper" --set particles.alpha=0.5
expect_error "contact.poisson_ratio = 0.7|allowed range (-1, 0.5]" "$paper" --set contact.poisson_ratio=0.7
expect_error "contact.substeps = 0|allowed range [1, 1000]" "$paper" --set contact.substeps=0
expect_error "flow.speedup = 0.5|allowed range [1, 100]" "$demo" --set flow.speedup=0.5
expect_error "flow.speedup = 30|Mach|allowed range (0," "$demo" --set flow.speedup=30 --set flow.shear_rate=2e5
expect_error "coupling.refill = \"copy\"|allowed values: equilibrium, extrapolated" "$paper" --set coupling.refill=copy
expect_error "run.preset = \"turbo\"|allowed values: none, fast" "$paper" --set run.preset=turbo
expect_error "particles.phi and particles.file both given" "$paper" --set particles.file=x.h5
# A grid that does not fit in memory: stopped before anything is allocated, with the
# smallest dx that fits (LBDEM_MEMORY_AVAILABLE sets the memory to plan for)
LBDEM_MEMORY_AVAILABLE=0.5G expect_error "domain.dx = 5e-07 m gives 300 x 100 x 100 cells|0.5 GiB of memory is available|allowed range: domain.dx >= 6." "$paper" --check
LBDEM_MEMORY_AVAILABLE=0.5G expect_error "domain.dx = 5e-07|allowed range: domain.dx >=" "$paper" --set run.strain=0.001 --set run.sample_interval=0.001
if [ ! -e "$tmp/out" ]; then passes=$((passes+1)); else echo "FAIL: a run refused for memory wrote its output directory"; fails=$((fails+1)); fi
if LBDEM_MEMORY_AVAILABLE=0.5G LBDEM_MEMORY_CHECK=0 "$lbdem" run "$paper" --check > /dev/null 2>&1; then passes=$((passes+1));
else echo "FAIL: LBDEM_MEMORY_CHECK=0 did not turn the memory check off"; fails=$((fails+1)); fi
expect_error "cannot open HDF5 file|missing.h5" "$paper" --set particles.phi=0 --set particles.file=$tmp/missing.h5
# lbdem pack: needs a suspension; a good pack writes summary.json and packing.h5.
out=$("$lbdem" pack "$demo" -o "$tmp/p0" 2>&1); rc=$?
if [ $rc -ne 0 ] && grep -qF "lbdem pack needs a random suspension" <<< "$out"; then passes=$((passes+1));
else echo "FAIL: lbdem pack without particles.phi: rc=$rc $out"; fails=$((fails+1)); fi
if "$lbdem" pack "$paper" --set particles.phi=0.1 --set particles.alpha=1.0 -o "$tmp/pack" >/dev/null 2>&1 \
   && grep -q '"max_overlap": 0.0' "$tmp/pack/summary.json" && [ -s "$tmp/pack/packing.h5" ] \
   && [ ! -e "$tmp/pack/packing.h5.tmp" ]; then passes=$((passes+1));
else echo "FAIL: lbdem pack did not write summary.json and packing.h5"; fails=$((fails+1)); fi
# A good run writes its results and no temporary files.
if "$lbdem" run "$demo" --set run.strain=0.2 --set run.average_from=0 -o "$tmp/good" >/dev/null 2>&1 \
   && [ -s "$tmp/good/summary.json" ] && [ -s "$tmp/good/timeseries.h5" ] \
   && [ ! -e "$tmp/good/timeseries.h5.part" ] && [ ! -e "$tmp/good/summary.json.tmp" ]; then
  passes=$((passes+1))
else
  echo "FAIL: good run did not write summary.json and timeseries.h5"; fails=$((fails+1))
fi
# A suspension run with ParaView output: fields.xmf (well-formed XML) and one snapshot per interval.
if "$lbdem" run "$scenes/demo.toml" --set run.strain=0.1 --set run.average_from=0 --set output.fields_interval=0.04 \
     -o "$tmp/xdmf" >/dev/null 2>&1 && [ "$(ls "$tmp/xdmf/fields" | grep -c '^snap_.*\.h5$')" = 2 ] \
   && /usr/bin/env python3 -c "import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])" "$tmp/xdmf/fields.xmf"; then
  passes=$((passes+1))
else
  echo "FAIL: suspension run did not write fields.xmf and two snapshots"; fails=$((fails+1))
fi
# lbdem --version: exit 0 with the build's provenance (commit, compiler, build type, host or offload)
out=$("$lbdem" --version 2>&1); rc=$?
if [ $rc -eq 0 ] && grep -Eq "^lbdem ([0-9a-f]{7,}|unknown)" <<< "$out" && grep -q "^  compiler " <<< "$out" && grep -q "^  kernels  " <<< "$out"; then
  passes=$((passes+1))
else echo "FAIL: lbdem --version: rc=$rc $out"; fails=$((fails+1)); fi
echo "$passes passed, $fails failed"
[ $fails -eq 0 ]
