// Suspension stress and microstructure on sampling steps (physics.md section 2).
// Stress components are stored as (11, 22, 33, 12, 13, 23) in lattice units
// (1 = x flow, 2 = y gradient, 3 = z vorticity).
//   Wall route:   Sigma12, Sigma22 from the wall forces (Fluid::take_wall_forces).
//   Volume route: Sigma = <sigma_visc>_fluid + (1/V) sum_p S_p + Sigma^c, with the
//     BGK viscous stress summed over fluid cells only (cells inside particles carry
//     no fluid), S_p the symmetric part of sum_links (x_b - X_p) (x) F_link, and
//     Sigma^c = (1/V) sum_i sum_c (x_c - X_i) (x) F_c(on i) = -(1/V) sum_pairs r_ij (x) F_ij
//     (walls: the particle side only). The isotropic pressure is left out: it
//     cancels in Sigma12, N1 and N2.
#pragma once

#include <array>
#include <vector>

#include "core/dem.hpp"
#include "core/particles.hpp"

namespace lbdem {

using Sym6 = std::array<double, 6>;

struct RheologySample {
  double strain = 0;
  double sigma12_wall = 0, sigma22_wall = 0;
  Sym6 fluid{}, particle{}, contact{}, total{};  // volume route parts
  double R_d = 0;            // mean centre distance / (2 r*) over particle-particle contacts (NaN if none)
  double R_c = 0;            // particle-particle contacts per particle
  double wall_contacts = 0;  // particle-wall contacts
  Sym6 order{};              // <n n> of the symmetry axes
  double mass = 0;
};

// Fills fluid/particle/contact/total, R_d, R_c, wall_contacts and order.
// fluid_sum: sum over fluid cells of the viscous stress (6 components);
// volume: the channel volume (cells); r_star: volume-equivalent radius.
void rheology_sample(RheologySample& s, const Sym6& fluid_sum, const Particles& p,
                     const std::vector<ContactRecord>* contacts, double volume, double r_star);

}  // namespace lbdem
