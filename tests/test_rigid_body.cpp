// Rigid bodies without fluid: Jeffery orbits (J0) and torque-free motion.
#include <gtest/gtest.h>

#include <cmath>

#include "core/jeffery.hpp"
#include "core/particles.hpp"

using namespace lbdem;

// J0 (physics.md 4): the Jeffery ODE gives T gamma_dot = 2 pi (r_e + 1/r_e) to 1e-6
// and conserves the orbit constant; reference values 18.2212 (0.4), 13.983 (0.625),
// 12.886 (0.798), 4 pi (sphere).
TEST(JefferyJ0, PeriodAndOrbitConstant) {
  const double res[] = {0.4, 0.625, 0.798, 1.0};
  const double ref[] = {18.2212, 13.983, 12.886, 4 * M_PI};
  for (int k = 0; k < 4; ++k) {
    const double re = res[k];
    EXPECT_NEAR(jeffery::period(re), ref[k], 1e-3 * ref[k]);  // the table's rounding
    Eigen::Vector3d n = Eigen::Vector3d(0.3, 0.8, 0.5).normalized();
    const double C0 = jeffery::orbit_constant(n, re);
    const double dt = 1e-3;
    double t = 0, last_cross = -1, period = 0, cmax = 0;
    int crossings = 0;
    while (crossings < 3 && t < 200) {
      const Eigen::Vector3d m = jeffery::rk4_step(n, re, dt);
      if (n.x() < 0 && m.x() >= 0) {  // upward zero crossing of n_x, once per period
        const double tc = t + dt * (-n.x()) / (m.x() - n.x());
        if (last_cross >= 0) period = tc - last_cross;
        last_cross = tc;
        ++crossings;
      }
      n = m;
      t += dt;
      cmax = std::fmax(cmax, std::fabs(jeffery::orbit_constant(n, re) / C0 - 1));
    }
    EXPECT_NEAR(period / jeffery::period(re), 1.0, 1e-6) << "r_e = " << re;
    EXPECT_LT(cmax, 1e-6) << "orbit constant drift, r_e = " << re;
  }
}

// Torque-free spheroid: angular momentum (lab frame) and rotational energy are
// conserved; the symmetric-top update is exact, so only round-off remains.
TEST(RigidBody, TorqueFreeSpheroidConservesAngularMomentumAndEnergy) {
  Particles p;
  p.add({5, 5, 5}, Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 0.5).normalized())),
        10, 4, 1.2);
  p.wx[0] = 3e-3; p.wy[0] = -2e-3; p.wz[0] = 1e-3;
  auto L_and_E = [&](Eigen::Vector3d& L, double& E) {
    const Eigen::Matrix3d R = p.orientation(0).toRotationMatrix();
    const Eigen::Vector3d wb = R.transpose() * p.omega(0);
    const Eigen::Vector3d I(p.I1[0], p.I1[0], p.I3[0]);
    L = R * I.cwiseProduct(wb);
    E = 0.5 * wb.dot(I.cwiseProduct(wb));
  };
  Eigen::Vector3d L0, L;
  double E0, E;
  L_and_E(L0, E0);
  for (int t = 0; t < 100000; ++t) integrate_rigid_bodies(p, 1.0, {100, 100, 100}, {true, false, true});
  L_and_E(L, E);
  EXPECT_LT((L - L0).norm() / L0.norm(), 1e-10);
  EXPECT_LT(std::fabs(E / E0 - 1), 1e-10);
}

// Constant force and torque-free translation: x(t) = x0 + v0 t + F t^2 / (2m) up
// to the first-order splitting (v updated before x): exact x_n = x0 + v0 n + F n(n+1)/(2m).
TEST(RigidBody, ConstantForceTrajectory) {
  Particles p;
  p.add({10, 20, 30}, Eigen::Quaterniond::Identity(), 3, 3, 1.0);
  p.vx[0] = 1e-3;
  p.ext_fy[0] = 0.02;
  const int n = 500;
  for (int t = 0; t < n; ++t) integrate_rigid_bodies(p, 1.0, {1e6, 1e6, 1e6}, {false, false, false});
  EXPECT_NEAR(p.x[0], 10 + 1e-3 * n, 1e-12);
  EXPECT_NEAR(p.y[0], 20 + 0.02 / p.mass[0] * n * (n + 1) / 2.0, 1e-10);
}
