// Rigid spheroids, structure of arrays, in lattice units (cell centres at
// integer + 1/2; walls at y = 0 and y = ny). Body axis 3 is the symmetry axis:
// n = R(q) e_z. Semi-axes r1 (two equatorial) and r2 (along n).
#pragma once

#include <Eigen/Dense>

#include <array>
#include <vector>

namespace lbdem {

enum class Motion : int { Free = 0, Fixed = 1, Prescribed = 2 };

struct Particles {
  std::vector<double> x, y, z;           // centre
  std::vector<double> qw, qx, qy, qz;    // unit quaternion, body -> lab
  std::vector<double> vx, vy, vz;        // velocity
  std::vector<double> wx, wy, wz;        // angular velocity (lab frame)
  std::vector<double> r1, r2;            // semi-axes
  std::vector<double> mass, I1, I3;      // I1 = I2 = m (r1^2 + r2^2)/5, I3 = 2 m r1^2 / 5
  std::vector<double> fx, fy, fz;        // hydrodynamic force, averaged over the last two steps
  std::vector<double> tx, ty, tz;        // hydrodynamic torque, same
  std::vector<std::array<double, 9>> stresslet;  // sum (x_b - X) (x) F_link
  std::vector<double> ext_fx, ext_fy, ext_fz;    // external force (tests, contacts)
  std::vector<double> ext_tx, ext_ty, ext_tz;
  std::vector<double> cfx, cfy, cfz;             // contact force (DEM)
  std::vector<double> ctx, cty, ctz;             // contact torque (DEM)
  std::vector<int> motion;

  std::size_t size() const { return x.size(); }
  // density: particle mass density in lattice units (rho_p / rho_f).
  std::size_t add(const Eigen::Vector3d& pos, const Eigen::Quaterniond& q, double r1, double r2,
                  double density, Motion m = Motion::Free);
  Eigen::Quaterniond orientation(std::size_t i) const { return {qw[i], qx[i], qy[i], qz[i]}; }
  Eigen::Vector3d axis(std::size_t i) const { return orientation(i) * Eigen::Vector3d::UnitZ(); }
  Eigen::Vector3d position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Eigen::Vector3d velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  Eigen::Vector3d omega(std::size_t i) const { return {wx[i], wy[i], wz[i]}; }
  double bounding_radius(std::size_t i) const { return r1[i] > r2[i] ? r1[i] : r2[i]; }
};

// One rigid-body step of length dt for free particles: translation with
// v += F/m dt, x += v dt; rotation as a torque kick of the angular momentum
// followed by the exact torque-free motion of a symmetric top (I1 = I2).
// Forces are hydrodynamic + external + contact. x and z wrap periodically into [0, L).
void integrate_rigid_bodies(Particles& p, double dt, const std::array<double, 3>& box,
                            const std::array<bool, 3>& periodic);

}  // namespace lbdem
