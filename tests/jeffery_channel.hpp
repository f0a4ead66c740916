// J1 helper: a free alpha = 0.4 spheroid at the centre of a Couette channel,
// started with its axis along the gradient (in the shear plane). n_x crosses zero
// every half period of the Jeffery orbit; returns the measured full period in
// units of strain (2 x the half period times gamma_dot).
#pragma once

#include <cmath>

#include "core/coupling.hpp"

inline double jeffery_channel_period(double r1, double r2, int nx, int ny, int nz, double gd,
                                     double tau = 1.0) {
  using namespace lbdem;
  Fluid<double> fl(couette_params(nx, ny, nz, tau, gd));
  fl.initialise([&](int, int y, int) { return couette_state(y, ny, gd); });
  Particles p;
  // body axis 3 -> lab y: rotate by -90 degrees about x
  p.add({nx / 2.0, ny / 2.0, nz / 2.0}, Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX())),
        r1, r2, 1.0);
  ParticleCoupling<double> c(fl, p);
  const long max_steps = long(2.0 * 2 * M_PI * (r2 / r1 + r1 / r2) / gd);
  double prev = p.axis(0).x();
  for (long t = 1; t < max_steps; ++t) {
    c.step();
    const double nxv = p.axis(0).x();
    if (t > 10 && ((prev < 0 && nxv >= 0) || (prev > 0 && nxv <= 0))) {
      const double tc = t - 1 + prev / (prev - nxv);
      return 2 * tc * gd;
    }
    prev = nxv;
  }
  return NAN;
}
