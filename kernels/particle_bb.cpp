#include "particle_bb.hpp"

#include <type_traits>

namespace lbdem {

namespace {
LBDEM_DECLARE_TARGET_BEGIN
template <class T, Layout layout, bool galilean>
inline void boundary_entry(T* f, const Shape& s, double Ly, const BoundaryView& B, const RigidView& p,
                           int y, int z, long e, double* acc) {
  using namespace d3q15;
  const int q = B.particle[e], x = B.x[e];
  const unsigned m = B.mask[e];
  const long n = s.base + x + s.sx * y + s.sxy * z;
  const double Lx = s.nx, Lz = s.nz;
  double rx0 = x + 0.5 - p.x[q], ry0 = y + 0.5 - p.y[q], rz0 = z + 0.5 - p.z[q];
  rx0 = rx0 > 0.5 * Lx ? rx0 - Lx : (rx0 < -0.5 * Lx ? rx0 + Lx : rx0);
  ry0 = ry0 > 0.5 * Ly ? ry0 - Ly : (ry0 < -0.5 * Ly ? ry0 + Ly : ry0);
  rz0 = rz0 > 0.5 * Lz ? rz0 - Lz : (rz0 < -0.5 * Lz ? rz0 + Lz : rz0);
  const double vx = p.vx[q], vy = p.vy[q], vz = p.vz[q], wx = p.wx[q], wy = p.wy[q], wz = p.wz[q];
  double a[kSlotWidth] = {};
  for (unsigned bits = m & ~kFirstInSlot; bits; bits &= bits - 1) {  // set directions, ascending
    const int i = __builtin_ctz(bits);
    const double rx = rx0 + 0.5 * cx[i], ry = ry0 + 0.5 * cy[i], rz = rz0 + 0.5 * cz[i];
    const double ux = vx + wy * rz - wz * ry;
    const double uy = vy + wz * rx - wx * rz;
    const double uz = vz + wx * ry - wy * rx;
    long o, in;
    link_positions(layout, s.cells, n, i, cx[i] + s.sx * cy[i] + s.sxy * cz[i], o, in);
    double Fx, Fy, Fz;
    bounce_link(f, o, in, i, ux, uy, uz, Fx, Fy, Fz, galilean);
    a[0] += Fx; a[1] += Fy; a[2] += Fz;
    a[3] += ry * Fz - rz * Fy;
    a[4] += rz * Fx - rx * Fz;
    a[5] += rx * Fy - ry * Fx;
    a[6] += rx * Fx; a[7] += rx * Fy; a[8] += rx * Fz;
    a[9] += ry * Fx; a[10] += ry * Fy; a[11] += ry * Fz;
    a[12] += rz * Fx; a[13] += rz * Fy; a[14] += rz * Fz;
  }
  double* d = acc + long(kSlotWidth) * B.slot[e];
  if (m & kFirstInSlot)
    for (int k = 0; k < kSlotWidth; ++k) d[k] = a[k];
  else
    for (int k = 0; k < kSlotWidth; ++k) d[k] += a[k];
}
LBDEM_DECLARE_TARGET_END
}  // namespace

LBDEM_DECLARE_TARGET_BEGIN
template <class T>
LBDEM_ONE_COPY void apply_row_entries(T* f, const Shape& s, double Ly, Layout layout,
                                      const BoundaryView& B, const RigidView& p, bool galilean,
                                      int y, int z, long e0, long e1, double* acc) {
  // layout and exchange form as template arguments: no branches per link
  auto run = [&](auto lay, auto gal) {
    for (long e = e0; e < e1; ++e)
      boundary_entry<T, decltype(lay)::value, decltype(gal)::value>(f, s, Ly, B, p, y, z, e, acc);
  };
  using E = std::integral_constant<Layout, Layout::AAEven>;
  using O = std::integral_constant<Layout, Layout::AAOdd>;
  using P = std::integral_constant<Layout, Layout::Pull>;
  using G = std::true_type;
  using C = std::false_type;
  switch (layout) {
    case Layout::AAEven: galilean ? run(E{}, G{}) : run(E{}, C{}); break;
    case Layout::AAOdd: galilean ? run(O{}, G{}) : run(O{}, C{}); break;
    default: galilean ? run(P{}, G{}) : run(P{}, C{}); break;
  }
}
template void apply_row_entries<double>(double*, const Shape&, double, Layout, const BoundaryView&, const RigidView&, bool, int, int, long, long, double*);
template void apply_row_entries<float>(float*, const Shape&, double, Layout, const BoundaryView&, const RigidView&, bool, int, int, long, long, double*);
LBDEM_DECLARE_TARGET_END

template <class T>
void particle_bounce_back(T* __restrict f, const Shape& s, bool periodic_y, Layout layout,
                          BoundaryView B, RigidView p, double* __restrict acc, const long* row_start,
                          bool galilean) {
  const double Ly = periodic_y ? s.ny : 1e300;
  const Shape sh = s;
  const int ny = s.ny, nz = s.nz;
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long r = y + long(ny) * z;
      if (row_start[r] < row_start[r + 1])
        apply_row_entries(f, sh, Ly, layout, B, p, galilean, y, z, row_start[r], row_start[r + 1], acc);
    }
}

template void particle_bounce_back<double>(double*, const Shape&, bool, Layout, BoundaryView, RigidView, double*, const long*, bool);
template void particle_bounce_back<float>(float*, const Shape&, bool, Layout, BoundaryView, RigidView, double*, const long*, bool);

}  // namespace lbdem
