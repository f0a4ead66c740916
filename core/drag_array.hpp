// L4 / L5 reference problem (physics.md 4): one sphere of radius a at the centre of
// a periodic L^3 box, i.e. a simple cubic array. Fixed sphere driven by a body
// force g on the fluid (drag coefficient K = F / (6 pi eta a u_mean), against the
// Sangani & Acrivos series), or a sphere rotating at Omega (torque coefficient).
// Shared by the unit tests and the accuracy-versus-cost harness.
#pragma once

#include <cmath>

#include "core/coupling.hpp"

namespace lbdem {

// Sangani & Acrivos (1982), simple cubic array: K = sum_s q_s chi^s, chi = 2a/L.
inline double sangani_acrivos_K(double chi) {
  static const double q[] = {1.000000, 1.418649, 2.012564, 2.331523, 2.564809, 2.584787, 2.873609,
                             3.340163, 3.536763, 3.504092, 3.253622, 2.689757, 2.037769, 1.809341,
                             1.877347, 1.534685, 0.9034708, 0.2857896, -0.5512626, -1.278724,
                             1.013350, 5.492491, 4.615388, -0.5736023, -2.865924, -4.709215,
                             -6.870076, 0.1455304, 12.51891, 9.742811, -5.566269};
  double K = 0, p = 1;
  for (double c : q) { K += c * p; p *= chi; }
  return K;
}

struct ArrayResult {
  double K = 0, torque_ratio = 0, force_balance = 0;
  long steps = 0, cells = 0;
  double mean_speed = 0;  // superficial velocity (drag) in lattice units
};

// Runs to steady state (force or torque changes by < 1e-7 relative over 500 steps).
// g: body force per cell on the fluid (drag); Omega: spin rate (rotation).
template <class T = double>
ArrayResult sphere_in_array(int L, double a, double tau, bool rotate, double g = 2e-6,
                            double Omega = 2e-4, long max_steps = 40000) {
  FluidParams fp;
  fp.nx = fp.ny = fp.nz = L; fp.tau = tau; fp.walls = false;
  const double nu = (tau - 0.5) / 3;
  if (!rotate) fp.force = {g, 0, 0};
  Fluid<T> fl(fp);
  fl.initialise([](int, int, int) { return CellState{}; });
  Particles p;
  p.add({L / 2.0, L / 2.0, L / 2.0}, Eigen::Quaterniond::Identity(), a, a, 1.0,
        rotate ? Motion::Prescribed : Motion::Fixed);
  if (rotate) p.wz[0] = Omega;
  ParticleCoupling<T> c(fl, p);
  ArrayResult r{};
  r.cells = long(L) * L * L;
  double last = 0;
  long t = 0;
  for (; t < max_steps; t += 2) {
    c.step(); c.step();
    const double now = rotate ? p.tz[0] : p.fx[0];
    if (t > 2000 && t % 500 == 0) {
      if (std::fabs(now - last) < 1e-7 * std::fabs(now)) break;
      last = now;
    }
  }
  r.steps = t + 2;
  if (rotate) {
    // The fluid's torque opposes the rotation: T = -8 pi eta a^3 Omega K_rot.
    r.torque_ratio = -p.tz[0] / (8 * M_PI * nu * a * a * a * Omega);
    return r;
  }
  Moments m;
  fl.moments(m, false);
  double usum = 0;
  long fluid = 0;
  for (size_t i = 0; i < m.u[0].size(); ++i)
    if (c.owner()[i] < 0) { usum += m.u[0][i]; ++fluid; }
  const double ubar = usum / double(L) / L / L;  // superficial velocity (u = 0 in the solid)
  r.mean_speed = ubar;
  r.K = p.fx[0] / (6 * M_PI * nu * a * ubar);
  r.force_balance = p.fx[0] / (g * fluid);
  return r;
}

}  // namespace lbdem
