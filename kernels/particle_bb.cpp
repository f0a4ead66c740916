#include "particle_bb.hpp"

#include <type_traits>

namespace lbdem {

namespace {
LBDEM_DECLARE_TARGET_BEGIN
template <class T, Layout layout, bool galilean>
inline void boundary_entry(T* f, const Shape& s, double Ly, const BoundaryView& B, const RigidView& p,
                           const long* off, int y, int z, long e, double* acc) {
  using namespace d3q15;
  const int q = B.particle[e], x = B.x[e];
  const unsigned m = B.mask[e];
  const long n = s.base + x + s.sx * y + s.sxy * z;
  const double Lx = s.nx, Lz = s.nz;
  // r0: fluid cell centre - particle centre (minimum image); a link's midpoint is
  // at r = r0 + c_i / 2, and its surface velocity u_b = U + W x r0 + W x c_i / 2.
  double rx0 = x + 0.5 - p.x[q], ry0 = y + 0.5 - p.y[q], rz0 = z + 0.5 - p.z[q];
  rx0 = rx0 > 0.5 * Lx ? rx0 - Lx : (rx0 < -0.5 * Lx ? rx0 + Lx : rx0);
  ry0 = ry0 > 0.5 * Ly ? ry0 - Ly : (ry0 < -0.5 * Ly ? ry0 + Ly : ry0);
  rz0 = rz0 > 0.5 * Lz ? rz0 - Lz : (rz0 < -0.5 * Lz ? rz0 + Lz : rz0);
  const double wx = p.wx[q], wy = p.wy[q], wz = p.wz[q];
  const double ux0 = p.vx[q] + wy * rz0 - wz * ry0;
  const double uy0 = p.vy[q] + wz * rx0 - wx * rz0;
  const double uz0 = p.vz[q] + wx * ry0 - wy * rx0;
  // Sums over the entry's links: F, and M_uv = sum c_u F_v. Then
  // sum r_u F_v = r0_u F_v + M_uv / 2 (stresslet part) and torque = its axial vector.
  double Fs[3] = {0, 0, 0}, M[9] = {};
  for (unsigned bits = m & ~kFirstInSlot; bits; bits &= bits - 1) {  // set directions, ascending
    const int i = __builtin_ctz(bits);
    const double c[3] = {double(cx[i]), double(cy[i]), double(cz[i])};
    const double ux = ux0 + 0.5 * (wy * c[2] - wz * c[1]);
    const double uy = uy0 + 0.5 * (wz * c[0] - wx * c[2]);
    const double uz = uz0 + 0.5 * (wx * c[1] - wy * c[0]);
    long o, in;
    link_positions(layout, s.cells, n, i, off[i], o, in);
    double F[3];
    bounce_link(f, o, in, i, ux, uy, uz, F[0], F[1], F[2], galilean);
    for (int v = 0; v < 3; ++v) Fs[v] += F[v];
    for (int u = 0; u < 3; ++u)
      for (int v = 0; v < 3; ++v) M[3 * u + v] += c[u] * F[v];
  }
  const double r0[3] = {rx0, ry0, rz0};
  double a[kSlotWidth];
  for (int v = 0; v < 3; ++v) a[v] = Fs[v];
  for (int u = 0; u < 3; ++u)
    for (int v = 0; v < 3; ++v) a[6 + 3 * u + v] = r0[u] * Fs[v] + 0.5 * M[3 * u + v];
  a[3] = a[6 + 5] - a[6 + 7];  // S_yz - S_zy
  a[4] = a[6 + 6] - a[6 + 2];  // S_zx - S_xz
  a[5] = a[6 + 1] - a[6 + 3];  // S_xy - S_yx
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
  long off[d3q15::Q];
  for (int i = 0; i < d3q15::Q; ++i) off[i] = s.off(i);
  auto run = [&](auto lay, auto gal) {
    for (long e = e0; e < e1; ++e)
      boundary_entry<T, decltype(lay)::value, decltype(gal)::value>(f, s, Ly, B, p, off, y, z, e, acc);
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
