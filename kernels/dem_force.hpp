// Contact forces: Hertz normal force, viscous normal damping, Coulomb friction with
// a Cundall-Strack tangential spring. Lattice units throughout.
//
// Normal (n from body A to body B, overlap delta > 0, v = velocity of B relative
// to A at the contact point, v_n = v . n < 0 when approaching):
//   F_H   = (4/3) E* sqrt(R) delta^(3/2),         Hertz (R = Johnson's R_e)
//   k_n   = dF_H/d delta = 2 E* sqrt(R delta),    tangent stiffness
//   F_n   = max(0, F_H - 2 c_n sqrt(m* k_n) v_n)  on B along n (never attractive)
// so c_n is the damping ratio of the contact against the critical damping of its
// tangent stiffness (the Tsuji et al. 1992 / LIGGGHTS form with c_n in place of
// sqrt(5/6) beta). With the delta^(1/4) scaling of this damping, the coefficient
// of restitution depends on c_n alone, not on the impact speed; the function
// restitution_coefficient(c_n) below gives it by integrating the dimensionless
// collision x'' = -max(0, x^(3/2) + 2 sqrt(3/2) c_n x^(1/4) x') to convergence.
// Tangential: xi accumulates the relative tangential displacement, first rotated
// into the current tangent plane (projected, length kept), then
//   F_t = -k_t xi,  k_t = 8 G* sqrt(R delta)      (Mindlin)
// and if |F_t| > mu F_n the spring is cut back so that |F_t| = mu F_n exactly
// (sliding). 1/E* = (1 - nu_A^2)/E_A + (1 - nu_B^2)/E_B,
// 1/G* = 2 (2 - nu_A)(1 + nu_A)/E_A + 2 (2 - nu_B)(1 + nu_B)/E_B.
#pragma once

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace lbdem::dem {

struct PairMaterial {
  double E_star = 0, G_star = 0, mu = 0, cn = 0;
};

inline PairMaterial pair_material(double EA, double nuA, double EB, double nuB, double mu, double cn) {
  PairMaterial m;
  m.E_star = 1.0 / ((1 - nuA * nuA) / EA + (1 - nuB * nuB) / EB);
  m.G_star = 1.0 / (2 * (2 - nuA) * (1 + nuA) / EA + 2 * (2 - nuB) * (1 + nuB) / EB);
  m.mu = mu;
  m.cn = cn;
  return m;
}

struct ContactForce {
  Eigen::Vector3d F = Eigen::Vector3d::Zero();  // on B (A gets -F)
  double Fn = 0;       // normal part (>= 0)
  bool sliding = false;
};

// xi: the pair's tangential spring (history), updated in place.
inline ContactForce contact_force(const Eigen::Vector3d& n, double delta, double R, const Eigen::Vector3d& v,
                                  double m_eff, double dt, const PairMaterial& mat, Eigen::Vector3d& xi) {
  ContactForce out;
  const double sRd = std::sqrt(R * delta);
  const double FH = 4.0 / 3.0 * mat.E_star * sRd * delta;
  const double kn = 2 * mat.E_star * sRd;
  const double vn = v.dot(n);
  out.Fn = std::max(0.0, FH - 2 * mat.cn * std::sqrt(m_eff * kn) * vn);
  out.F = out.Fn * n;
  if (mat.mu > 0) {
    // Rotate the history into the current tangent plane, keeping its length.
    const double len = xi.norm();
    xi -= xi.dot(n) * n;
    const double len2 = xi.norm();
    if (len2 > 0) xi *= len / len2;
    xi += (v - vn * n) * dt;
    const double kt = 8 * mat.G_star * sRd;
    Eigen::Vector3d Ft = -kt * xi;
    const double Ftn = Ft.norm(), cap = mat.mu * out.Fn;
    if (Ftn > cap) {
      Ft *= cap / Ftn;
      xi = kt > 0 ? Eigen::Vector3d(-Ft / kt) : Eigen::Vector3d::Zero();
      out.sliding = true;
    }
    out.F += Ft;
  }
  return out;
}

// Restitution of a normal collision with damping ratio c_n (reference for tests
// and documentation): RK4 on the dimensionless collision, x(0) = 0, x'(0) = 1.
inline double restitution_coefficient(double cn, int steps_per_unit = 20000) {
  auto acc = [cn](double x, double v) {
    const double xp = std::max(x, 0.0);
    return -std::max(0.0, std::pow(xp, 1.5) + 2 * std::sqrt(1.5) * cn * std::pow(xp, 0.25) * v);
  };
  double x = 0, v = 1;
  const double h = 1.0 / steps_per_unit;
  for (long s = 0; s < 100L * steps_per_unit; ++s) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (xn < 0 && s > 0) {  // left the contact: interpolate the exit speed
      const double f = x / (x - xn);
      return -(v + f * (vn - v));
    }
    x = xn;
    v = vn;
  }
  return 0;  // never separated (fully damped)
}

}  // namespace lbdem::dem
