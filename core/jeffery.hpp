// Jeffery (1922) orbits of a spheroid's symmetry axis n in simple shear
// u = (gamma_dot y, 0, 0), aspect ratio r_e = r2/r1:
//   n' = W n + lambda (E n - (n.E.n) n),  lambda = (r_e^2 - 1)/(r_e^2 + 1),
// W, E the vorticity and strain-rate tensors. Period T gamma_dot = 2 pi (r_e + 1/r_e);
// orbit constant C = tan(theta) * sqrt(r_e^2 cos^2 phi + sin^2 phi) / r_e with theta the
// angle from the vorticity axis z and phi the azimuth from the gradient axis y in
// the x-y plane (n = (sin th sin ph, sin th cos ph, cos th)).
#pragma once

#include <Eigen/Dense>

namespace lbdem::jeffery {

inline Eigen::Vector3d rate(const Eigen::Vector3d& n, double re, double gd = 1.0) {
  Eigen::Matrix3d W = Eigen::Matrix3d::Zero(), E = Eigen::Matrix3d::Zero();
  W(0, 1) = 0.5 * gd; W(1, 0) = -0.5 * gd;  // antisymmetric part of grad u (du_x/dy = gd)
  E(0, 1) = E(1, 0) = 0.5 * gd;
  const double lam = (re * re - 1) / (re * re + 1);
  const Eigen::Vector3d En = E * n;
  return W * n + lam * (En - n.dot(En) * n);
}

inline double period(double re) { return 2 * M_PI * (re + 1 / re); }

inline double orbit_constant(const Eigen::Vector3d& n, double re) {
  const double th = std::acos(std::clamp(n.z(), -1.0, 1.0));
  const double ph = std::atan2(n.x(), n.y());
  return std::tan(th) * std::sqrt(re * re * std::cos(ph) * std::cos(ph) + std::sin(ph) * std::sin(ph)) / re;
}

// Classic RK4 step of the Jeffery equation (renormalised to the unit sphere).
inline Eigen::Vector3d rk4_step(const Eigen::Vector3d& n, double re, double dt) {
  const Eigen::Vector3d k1 = rate(n, re), k2 = rate(n + 0.5 * dt * k1, re),
                        k3 = rate(n + 0.5 * dt * k2, re), k4 = rate(n + dt * k3, re);
  return (n + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)).normalized();
}

}  // namespace lbdem::jeffery
