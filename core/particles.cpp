#include "core/particles.hpp"

#include <cmath>

namespace lbdem {

std::size_t Particles::add(const Eigen::Vector3d& pos, const Eigen::Quaterniond& q0, double a,
                           double c, double density, Motion m) {
  const Eigen::Quaterniond q = q0.normalized();
  x.push_back(pos.x()); y.push_back(pos.y()); z.push_back(pos.z());
  qw.push_back(q.w()); qx.push_back(q.x()); qy.push_back(q.y()); qz.push_back(q.z());
  for (auto* v : {&vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &ext_fx, &ext_fy,
                  &ext_fz, &ext_tx, &ext_ty, &ext_tz, &cfx, &cfy, &cfz, &ctx, &cty, &ctz})
    v->push_back(0.0);
  r1.push_back(a); r2.push_back(c);
  const double mass_i = density * 4.0 / 3.0 * M_PI * a * a * c;
  mass.push_back(mass_i);
  I1.push_back(mass_i * (a * a + c * c) / 5.0);
  I3.push_back(2.0 * mass_i * a * a / 5.0);
  stresslet.push_back({});
  motion.push_back(int(m));
  return x.size() - 1;
}

void integrate_rigid_bodies(Particles& p, double dt, const std::array<double, 3>& box,
                            const std::array<bool, 3>& periodic) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (p.motion[i] == int(Motion::Fixed)) continue;
    if (p.motion[i] == int(Motion::Free)) {
      const double m = p.mass[i];
      p.vx[i] += (p.fx[i] + p.ext_fx[i] + p.cfx[i]) / m * dt;
      p.vy[i] += (p.fy[i] + p.ext_fy[i] + p.cfy[i]) / m * dt;
      p.vz[i] += (p.fz[i] + p.ext_fz[i] + p.cfz[i]) / m * dt;
      // Rotation: kick the lab angular momentum, L += T dt, then move the torque-free
      // symmetric top (I1 = I2) exactly: R <- Rot(L dt / I1) R Rot_e3((1/I3 - 1/I1) L3 dt),
      // L3 = L . n. This conserves L and the energy of free rotation to round-off.
      const Eigen::Quaterniond q = p.orientation(i);
      const Eigen::Vector3d T(p.tx[i] + p.ext_tx[i] + p.ctx[i], p.ty[i] + p.ext_ty[i] + p.cty[i],
                            p.tz[i] + p.ext_tz[i] + p.ctz[i]);
      const Eigen::Vector3d Ib(p.I1[i], p.I1[i], p.I3[i]);
      Eigen::Vector3d L = q * Ib.cwiseProduct(q.conjugate() * p.omega(i));
      L += T * dt;
      const double L3 = L.dot(q * Eigen::Vector3d::UnitZ());
      const double a_lab = L.norm() / p.I1[i] * dt;
      const double a_body = (1.0 / p.I3[i] - 1.0 / p.I1[i]) * L3 * dt;
      Eigen::Quaterniond qn = q;
      if (a_lab > 0) qn = Eigen::Quaterniond(Eigen::AngleAxisd(a_lab, L.normalized())) * qn;
      qn = (qn * Eigen::Quaterniond(Eigen::AngleAxisd(a_body, Eigen::Vector3d::UnitZ()))).normalized();
      const Eigen::Vector3d w = qn * (qn.conjugate() * L).cwiseQuotient(Ib);
      p.wx[i] = w.x(); p.wy[i] = w.y(); p.wz[i] = w.z();
      p.qw[i] = qn.w(); p.qx[i] = qn.x(); p.qy[i] = qn.y(); p.qz[i] = qn.z();
    } else {
      // Prescribed: orientation follows the given angular velocity.
      const Eigen::Quaterniond q = p.orientation(i);
      const Eigen::Vector3d w = p.omega(i);
      if (w.norm() > 0) {
        const Eigen::Quaterniond qn =
            (Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * dt, w.normalized())) * q).normalized();
        p.qw[i] = qn.w(); p.qx[i] = qn.x(); p.qy[i] = qn.y(); p.qz[i] = qn.z();
      }
    }
    p.x[i] += p.vx[i] * dt;
    p.y[i] += p.vy[i] * dt;
    p.z[i] += p.vz[i] * dt;
    double* c[3] = {&p.x[i], &p.y[i], &p.z[i]};
    for (int d = 0; d < 3; ++d)
      if (periodic[d]) *c[d] -= box[d] * std::floor(*c[d] / box[d]);
  }
}

}  // namespace lbdem
