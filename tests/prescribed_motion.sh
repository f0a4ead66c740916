#!/usr/bin/env bash
# Prescribed particle motion from a scene (`motion = "prescribed"` with `velocity`
# and `angular_velocity`), on the J2 channel of scenes/validation/sphere_spin.toml
# (a sphere of a = 6 cells at the centre of a Couette channel), strain 0.5:
#   1. held fixed, the sphere feels the Stokes torque of simple shear,
#      T_z = 8 pi eta a^3 (Omega_inf - omega) = -4 pi eta a^3 gamma_dot; within
#      10 %, the gate of the rotating-sphere torque L5 (physics.md section 4);
#   2. prescribed to spin at the fluid's rotation -gamma_dot/2, it feels almost
#      none: the Stokes torque is linear in omega - Omega_inf, so |T_spin / T_fixed|
#      is the relative error of the torque-free spin, at most 2 % (J2's gate);
#   3. prescribed to move and spin, it keeps its velocity and angular velocity
#      exactly, its centre moves by v t and its orientation turns by |omega| t
#      about omega (to round-off: 1e-9 of a cell, 1e-9 rad).
# Usage: prescribed_motion.sh LBDEM SCENES_DIR
set -u
lbdem=$1; scenes=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
spin_scene="$scenes/validation/sphere_spin.toml"
P='center = [20e-6, 20e-6, 16e-6], r1 = 6e-6, r2 = 6e-6'  # the J2 sphere, with its motion below
declare -A motion=(
  [fixed]='motion = "fixed"'
  [spin]='motion = "prescribed", angular_velocity = [0.0, 0.0, -500.0]'
  [move]='motion = "prescribed", velocity = [2e-3, 0.0, 0.0], angular_velocity = [0.0, 300.0, -500.0]')
for n in fixed spin move; do
  "$lbdem" run "$spin_scene" --set 'validation.kind=""' --set "particles.list=[{$P, ${motion[$n]}}]" \
    --set run.strain=0.5 --set run.average_from=0.25 --set run.progress_interval=0 \
    -t 2 -o "$tmp/$n" > "$tmp/$n.log" 2>&1 || { echo "FAIL: $n run"; cat "$tmp/$n.log"; exit 1; }
done
/usr/bin/python3 - "$tmp" <<'PY'
import json, math, sys
import h5py
import numpy as np
tmp = sys.argv[1]
fails = 0
def load(n):
    with h5py.File(f"{tmp}/{n}/timeseries.h5") as f:
        d = {k: f[k][:] for k in ["/time/step", "/time/strain", "/particles/torque_Nm",
                                  "/particles/position_m", "/particles/velocity_m_s",
                                  "/particles/angular_velocity_1_s", "/particles/quaternion_wxyz"]}
    d["summary"] = json.load(open(f"{tmp}/{n}/summary.json"))
    return d
eta, a, rate = 1000.0 * 1e-6, 6e-6, 1000.0  # the J2 scene: rho nu, r1, flow.shear_rate
ref = -4 * math.pi * eta * a**3 * rate
fixed, spin, move = load("fixed"), load("spin"), load("move")
window = lambda d: d["/time/strain"].ravel() >= 0.25 - 1e-12
Tf = fixed["/particles/torque_Nm"][window(fixed), 2].mean()
Ts = spin["/particles/torque_Nm"][window(spin), 2].mean()
r = Tf / ref
print(f"fixed sphere: T_z = {Tf:.4e} N m, Stokes -4 pi eta a^3 gamma_dot = {ref:.4e}, ratio {r:.4f}")
if abs(r - 1) > 0.10:
    print("FAIL: the fixed sphere's torque is not within 10 % of the Stokes value"); fails += 1
q = abs(Ts / Tf)
print(f"sphere spinning at -gamma_dot/2: T_z = {Ts:.4e} N m, |T_spin / T_fixed| = {q:.4f}")
if q > 0.02:
    print("FAIL: the torque at the torque-free spin is above 2 % of the fixed sphere's"); fails += 1
dt = move["summary"]["lattice"]["dt"]
t = move["/time/step"].ravel()[-1] * dt
v = np.array([2e-3, 0.0, 0.0]); w = np.array([0.0, 300.0, -500.0])
x0 = np.array([20e-6, 20e-6, 16e-6])
dx = move["/particles/position_m"][-1] - x0
err_x = np.abs(dx - v * t).max() / 1e-6  # in cells
err_v = max(np.abs(move["/particles/velocity_m_s"] - v).max() / np.abs(v).max(),
            np.abs(move["/particles/angular_velocity_1_s"] - w).max() / np.abs(w).max())
qw, qx, qy, qz = move["/particles/quaternion_wxyz"][-1]  # start: axis along z, q = 1
angle = 2 * math.atan2(math.sqrt(qx * qx + qy * qy + qz * qz), qw)
axis = np.array([qx, qy, qz]) / max(1e-300, math.sqrt(qx * qx + qy * qy + qz * qz))
err_a = abs(angle - np.linalg.norm(w) * t)
err_axis = np.abs(axis - w / np.linalg.norm(w)).max()
print(f"prescribed motion over t = {t:.4e} s: centre off v t by {err_x:.2e} cells, velocities off by "
      f"{err_v:.2e} (relative), rotation angle off by {err_a:.2e} rad, axis by {err_axis:.2e}")
if err_x > 1e-9 or err_v > 1e-12 or err_a > 1e-9 or err_axis > 1e-9:
    print("FAIL: the prescribed particle did not follow its prescribed motion"); fails += 1
sys.exit(1 if fails else 0)
PY
