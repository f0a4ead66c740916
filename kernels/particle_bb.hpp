// Bounce-back on particle links (fluid cell -> covered cell) with the particle's
// surface velocity u_b = U + Omega x (x_b - X) at the link midpoint x_b = x_f + c_i/2,
// and per-link momentum exchange written to scratch (each link writes only its
// own entries; per-particle sums are formed afterwards in link order).
#pragma once

#include "bounce_link.hpp"
#include "shape.hpp"

namespace lbdem {

struct LinkView {
  long n;                 // number of links
  const long* cell;       // padded index of the fluid cell
  const int* xyz;         // fluid cell coordinates (3 per link)
  const int* dir;         // direction i into the particle
  const int* particle;
};

struct RigidView {        // lattice units
  const double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz;
};

// out[6*k ..]: force (3) of the fluid on the particle through link k, and the lever
// arm x_b - X (3, minimum image along the periodic axes).
template <class T>
void particle_bounce_back(T* f, const Shape& s, bool periodic_y, Layout layout, LinkView links,
                          RigidView p, double* out, bool galilean = true);

}  // namespace lbdem
