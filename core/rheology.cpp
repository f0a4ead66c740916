#include "core/rheology.hpp"

#include <cmath>

namespace lbdem {

namespace {
constexpr int kA[6] = {0, 1, 2, 0, 0, 1}, kB[6] = {0, 1, 2, 1, 2, 2};
}

void rheology_sample(RheologySample& s, const Sym6& fluid_sum, const Particles& p,
                     const std::vector<ContactRecord>* contacts, double volume, double r_star) {
  for (int k = 0; k < 6; ++k) s.fluid[k] = fluid_sum[k] / volume;
  s.particle = {};
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < 6; ++k)
      s.particle[k] += 0.5 * (p.stresslet[i][3 * kA[k] + kB[k]] + p.stresslet[i][3 * kB[k] + kA[k]]) / volume;
  s.contact = {};
  double rd = 0;
  long pairs = 0, walls = 0;
  if (contacts)
    for (const ContactRecord& c : *contacts) {
      // -(r (x) F) for pairs (F on j, r = X_j - X_i); (x_c - X_i) (x) (-F) for walls,
      // where rij holds x_c - X_i.
      for (int k = 0; k < 6; ++k)
        s.contact[k] -= 0.5 * (c.rij[kA[k]] * c.force[kB[k]] + c.rij[kB[k]] * c.force[kA[k]]) / volume;
      if (c.j >= 0) {
        rd += c.rij.norm() / (2 * r_star);
        ++pairs;
      } else {
        ++walls;
      }
    }
  s.R_d = pairs ? rd / double(pairs) : NAN;
  s.R_c = p.size() ? 2.0 * double(pairs) / double(p.size()) : 0.0;
  s.wall_contacts = double(walls);
  for (int k = 0; k < 6; ++k) s.total[k] = s.fluid[k] + s.particle[k] + s.contact[k];
  s.order = {};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d n = p.axis(i);
    for (int k = 0; k < 6; ++k) s.order[k] += n[kA[k]] * n[kB[k]] / double(p.size());
  }
}

}  // namespace lbdem
