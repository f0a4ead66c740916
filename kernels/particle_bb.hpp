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

LBDEM_DECLARE_TARGET_BEGIN
// One particle link k: surface velocity at the link midpoint, bounce-back, and the
// momentum exchange into out[6k..6k+5] (force of the fluid on the particle, lever arm).
template <class T>
inline void particle_link(T* f, long cells, long sx, long sxy, double Lx, double Ly, double Lz,
                          Layout layout, const LinkView& L, const RigidView& p, bool galilean,
                          long k, double* out);
LBDEM_DECLARE_TARGET_END

// Links of the fused pass, grouped by (y, z) row of their fluid cell: row r owns
// links [row_start[r], row_start[r+1]). The bulk kernels leave covered cells
// unchanged (they store back what they loaded) and apply each row's links right
// after the row, while its data is in cache. Links whose fluid cell lies on a periodic boundary plane are not in
// the rows: they need the ghost fill / fold first and go through
// particle_bounce_back afterwards.
struct FusedLinks {
  const int* covered;      // per row of Shape::nxv cells: nonzero where a particle covers the cell
  const long* row_start;   // ny*nz + 1
  LinkView links;
  RigidView rigid;
  bool periodic_y, galilean;
  double* out;
  // Per (row, chunk of 64 bytes of cells, i.e. 8 double / 16 float cells): nonzero
  // when every cell of the chunk is covered; host kernels skip such chunks (their
  // loads and stores would be a no-op). Null: no skip (and in device builds).
  const unsigned char* full = nullptr;
};

// out[6*k ..]: force (3) of the fluid on the particle through link k, and the lever
// arm x_b - X (3, minimum image along the periodic axes).
// Applies links [k0, k1) of `links`.
template <class T>
void particle_bounce_back(T* f, const Shape& s, bool periodic_y, Layout layout, LinkView links,
                          RigidView p, double* out, bool galilean = true, long k0 = 0, long k1 = -1);

template <class T>
inline void particle_link(T* f, long cells, long sx, long sxy, double Lx, double Ly, double Lz,
                          Layout layout, const LinkView& L, const RigidView& p, bool galilean,
                          long k, double* out) {
  using namespace d3q15;
  const int i = L.dir[k], q = L.particle[k];
  const double hx = 0.5 * cx[i], hy = 0.5 * cy[i], hz = 0.5 * cz[i];
  double rx = L.xyz[3 * k] + 0.5 + hx - p.x[q];
  double ry = L.xyz[3 * k + 1] + 0.5 + hy - p.y[q];
  double rz = L.xyz[3 * k + 2] + 0.5 + hz - p.z[q];
  rx = rx > 0.5 * Lx ? rx - Lx : (rx < -0.5 * Lx ? rx + Lx : rx);
  ry = ry > 0.5 * Ly ? ry - Ly : (ry < -0.5 * Ly ? ry + Ly : ry);
  rz = rz > 0.5 * Lz ? rz - Lz : (rz < -0.5 * Lz ? rz + Lz : rz);
  const double ux = p.vx[q] + p.wy[q] * rz - p.wz[q] * ry;
  const double uy = p.vy[q] + p.wz[q] * rx - p.wx[q] * rz;
  const double uz = p.vz[q] + p.wx[q] * ry - p.wy[q] * rx;
  long o, in;
  link_positions(layout, cells, L.cell[k], i, cx[i] + sx * cy[i] + sxy * cz[i], o, in);
  double Fx, Fy, Fz;
  bounce_link(f, o, in, i, ux, uy, uz, Fx, Fy, Fz, galilean);
  double* r = out + 6 * k;
  r[0] = Fx; r[1] = Fy; r[2] = Fz; r[3] = rx; r[4] = ry; r[5] = rz;
}

}  // namespace lbdem
