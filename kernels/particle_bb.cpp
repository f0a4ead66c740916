#include "particle_bb.hpp"

#include <type_traits>

namespace lbdem {

namespace {
LBDEM_DECLARE_TARGET_BEGIN
// Per direction, as doubles: c, the products c_u c_v (xx, yy, zz, xy, xz, yz) and 6 w.
struct LinkDir { double c[3], cc[6], w6; };
constexpr LinkDir link_dir(int i) {
  using namespace d3q15;
  const double x = cx[i], y = cy[i], z = cz[i];
  return {{x, y, z}, {x * x, y * y, z * z, x * y, x * z, y * z}, 6.0 * w[i]};
}
constexpr LinkDir kDir[d3q15::Q] = {link_dir(0), link_dir(1), link_dir(2), link_dir(3), link_dir(4),
                                    link_dir(5), link_dir(6), link_dir(7), link_dir(8), link_dir(9),
                                    link_dir(10), link_dir(11), link_dir(12), link_dir(13), link_dir(14)};

// One entry: its links' bounce-back and the sums of their momentum exchange.
// With a = f*_i (outgoing), b = f_j(new) = a - 6 w_i (c_i . u_i) (bounced back),
// s = a + b, d = a - b and the link's surface velocity u_i = u0 + h x c_i
// (u0 at the cell centre, h = W / 2; c_i . u_i = c_i . u0 since c_i . (h x c_i) = 0),
// each link's force is F_i = (c_i - u_i) a - (c_j - u_i) b = c_i s - u_i d (classic:
// c_i s). Summed over the entry's links, with Cs = sum c s, D = sum d, Cd = sum c d,
// Q = sum d c (x) c and P = sum s c (x) c (all exact rewrites of the per-link sums):
//   sum F_i        = Cs - u0 D - h x Cd
//   sum c_i x F_i  = -Cd x u0 - h tr(Q) + Q h
//   sum c_i (x) F_i = P - Cd (x) u0 - K,  K_u. = h x Q_u.
// and, with r_i = r0 + c_i / 2, torque = r0 x sum F + (1/2) sum c x F and the
// stresslet part sum r_i (x) F_i = r0 (x) sum F + (1/2) sum c (x) F. P (6 of the
// 13 + 6 sums per link) is only needed for the stresslet, which is computed on
// request (sampling steps); force and torque take the same arithmetic either way.
template <class T, bool galilean, bool stresslet>
inline void boundary_entry(T* f, const Shape& s, double Ly, const BoundaryView& B, const RigidView& p,
                           const long* oo, const long* oi, int y, int z, long e, double* acc) {
  const int q = B.particle[e], x = B.x[e];
  const unsigned m = B.mask[e];
  const long n = s.base + x + s.sx * y + s.sxy * z;
  const double Lx = s.nx, Lz = s.nz;
  // r0: fluid cell centre - particle centre (minimum image)
  double rx0 = x + 0.5 - p.x[q], ry0 = y + 0.5 - p.y[q], rz0 = z + 0.5 - p.z[q];
  rx0 = rx0 > 0.5 * Lx ? rx0 - Lx : (rx0 < -0.5 * Lx ? rx0 + Lx : rx0);
  ry0 = ry0 > 0.5 * Ly ? ry0 - Ly : (ry0 < -0.5 * Ly ? ry0 + Ly : ry0);
  rz0 = rz0 > 0.5 * Lz ? rz0 - Lz : (rz0 < -0.5 * Lz ? rz0 + Lz : rz0);
  const double hx = 0.5 * p.wx[q], hy = 0.5 * p.wy[q], hz = 0.5 * p.wz[q];
  const double ux = p.vx[q] + 2.0 * (hy * rz0 - hz * ry0);
  const double uy = p.vy[q] + 2.0 * (hz * rx0 - hx * rz0);
  const double uz = p.vz[q] + 2.0 * (hx * ry0 - hy * rx0);
  double Cs[3] = {0, 0, 0}, Cd[3] = {0, 0, 0}, D = 0, Qd[6] = {}, P[6] = {};
  for (unsigned bits = m & ~kFirstInSlot; bits; bits &= bits - 1) {  // set directions, ascending
    const int i = __builtin_ctz(bits);
    const LinkDir& L = kDir[i];
    const double a = double(f[n + oo[i]]);
    const T fin = T(a - L.w6 * (L.c[0] * ux + L.c[1] * uy + L.c[2] * uz));
    f[n + oi[i]] = fin;
    const double b = double(fin), sa = a + b;
    for (int v = 0; v < 3; ++v) Cs[v] += L.c[v] * sa;
    if constexpr (stresslet)
      for (int k = 0; k < 6; ++k) P[k] += L.cc[k] * sa;
    if constexpr (galilean) {
      const double d = a - b;
      D += d;
      for (int v = 0; v < 3; ++v) Cd[v] += L.c[v] * d;
      for (int k = 0; k < 6; ++k) Qd[k] += L.cc[k] * d;
    }
  }
  double F[3], cF[3];  // sum F, sum c x F
  if constexpr (galilean) {
    F[0] = Cs[0] - ux * D - (hy * Cd[2] - hz * Cd[1]);
    F[1] = Cs[1] - uy * D - (hz * Cd[0] - hx * Cd[2]);
    F[2] = Cs[2] - uz * D - (hx * Cd[1] - hy * Cd[0]);
    const double tr = Qd[0] + Qd[1] + Qd[2];
    cF[0] = -(Cd[1] * uz - Cd[2] * uy) - hx * tr + (Qd[0] * hx + Qd[3] * hy + Qd[4] * hz);
    cF[1] = -(Cd[2] * ux - Cd[0] * uz) - hy * tr + (Qd[3] * hx + Qd[1] * hy + Qd[5] * hz);
    cF[2] = -(Cd[0] * uy - Cd[1] * ux) - hz * tr + (Qd[4] * hx + Qd[5] * hy + Qd[2] * hz);
  } else {
    for (int v = 0; v < 3; ++v) { F[v] = Cs[v]; cF[v] = 0.0; }
  }
  double a[kSlotWidth];
  for (int v = 0; v < 3; ++v) a[v] = F[v];
  a[3] = ry0 * F[2] - rz0 * F[1] + 0.5 * cF[0];
  a[4] = rz0 * F[0] - rx0 * F[2] + 0.5 * cF[1];
  a[5] = rx0 * F[1] - ry0 * F[0] + 0.5 * cF[2];
  if constexpr (stresslet) {
    // M = sum c (x) F = P - Cd (x) u0 - K, row u of K = h x (row u of Q) (K = 0 classic)
    const double Pm[9] = {P[0], P[3], P[4], P[3], P[1], P[5], P[4], P[5], P[2]};
    const double Qm[9] = {Qd[0], Qd[3], Qd[4], Qd[3], Qd[1], Qd[5], Qd[4], Qd[5], Qd[2]};
    const double r0[3] = {rx0, ry0, rz0}, u0[3] = {ux, uy, uz};
    for (int u = 0; u < 3; ++u) {
      const double* q = Qm + 3 * u;
      const double K[3] = {hy * q[2] - hz * q[1], hz * q[0] - hx * q[2], hx * q[1] - hy * q[0]};
      for (int v = 0; v < 3; ++v) {
        const double M = galilean ? Pm[3 * u + v] - Cd[u] * u0[v] - K[v] : Pm[3 * u + v];
        a[6 + 3 * u + v] = r0[u] * F[v] + 0.5 * M;
      }
    }
  }
  constexpr int width = stresslet ? kSlotWidth : 6;  // force and torque only otherwise
  double* dst = acc + long(kSlotWidth) * B.slot[e];
  if (m & kFirstInSlot)
    for (int k = 0; k < width; ++k) dst[k] = a[k];
  else
    for (int k = 0; k < width; ++k) dst[k] += a[k];
}
LBDEM_DECLARE_TARGET_END
}  // namespace

LBDEM_DECLARE_TARGET_BEGIN
template <class T>
LBDEM_ONE_COPY void apply_row_entries(T* f, const Shape& s, double Ly, Layout layout,
                                      const BoundaryView& B, const RigidView& p, bool galilean,
                                      bool stresslet, int y, int z, long e0, long e1, double* acc) {
  // Array offsets of f*_i (oo) and f_j (oi) from the fluid cell, per direction,
  // for this streaming layout (bounce_link.hpp, link_positions).
  long oo[d3q15::Q], oi[d3q15::Q];
  for (int i = 0; i < d3q15::Q; ++i) {
    const long ci = long(i) * s.cells, cj = long(d3q15::opposite(i)) * s.cells, o = s.off(i);
    switch (layout) {
      case Layout::AAEven: oo[i] = cj; oi[i] = ci + o; break;
      case Layout::AAOdd: oo[i] = ci + o; oi[i] = cj; break;
      default: oo[i] = ci; oi[i] = cj + o; break;
    }
  }
  // exchange form and stresslet as template arguments: no branches per link
  auto run = [&](auto gal, auto str) {
    for (long e = e0; e < e1; ++e)
      boundary_entry<T, decltype(gal)::value, decltype(str)::value>(f, s, Ly, B, p, oo, oi, y, z, e, acc);
  };
  using Y = std::true_type;
  using N = std::false_type;
  if (galilean) stresslet ? run(Y{}, Y{}) : run(Y{}, N{});
  else stresslet ? run(N{}, Y{}) : run(N{}, N{});
}
template void apply_row_entries<double>(double*, const Shape&, double, Layout, const BoundaryView&, const RigidView&, bool, bool, int, int, long, long, double*);
template void apply_row_entries<float>(float*, const Shape&, double, Layout, const BoundaryView&, const RigidView&, bool, bool, int, int, long, long, double*);
LBDEM_DECLARE_TARGET_END

template <class T>
void particle_bounce_back(T* __restrict f, const Shape& s, bool periodic_y, Layout layout,
                          BoundaryView B, RigidView p, double* __restrict acc, const long* row_start,
                          bool galilean, bool stresslet) {
  const double Ly = periodic_y ? s.ny : 1e300;
  const Shape sh = s;
  const int ny = s.ny, nz = s.nz;
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long r = y + long(ny) * z;
      if (row_start[r] < row_start[r + 1])
        apply_row_entries(f, sh, Ly, layout, B, p, galilean, stresslet, y, z, row_start[r], row_start[r + 1], acc);
    }
}

template void particle_bounce_back<double>(double*, const Shape&, bool, Layout, BoundaryView, RigidView, double*, const long*, bool, bool);
template void particle_bounce_back<float>(float*, const Shape&, bool, Layout, BoundaryView, RigidView, double*, const long*, bool, bool);

}  // namespace lbdem
