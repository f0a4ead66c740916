#include "particle_bb.hpp"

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

// The per-link sums as short vectors (GCC vector extensions; plain lanes on a
// device): lanes of kA = (c_x, c_y, c_z, 1, xx, yy, zz, xy) and kB = (xz, yz, 0, 0)
// of the products c_u c_v, so that one multiply-add per vector sums a link's
// s = a + b or d = a - b into all of its direction moments at once.
typedef double V8 __attribute__((vector_size(64)));
typedef double V4 __attribute__((vector_size(32)));
struct LinkVec { V8 a; V4 b; };
constexpr LinkVec link_vec(int i) {
  const LinkDir L = link_dir(i);
  return {V8{L.c[0], L.c[1], L.c[2], 1.0, L.cc[0], L.cc[1], L.cc[2], L.cc[3]}, V4{L.cc[4], L.cc[5], 0.0, 0.0}};
}
constexpr LinkVec kVec[d3q15::Q] = {link_vec(0), link_vec(1), link_vec(2), link_vec(3), link_vec(4),
                                    link_vec(5), link_vec(6), link_vec(7), link_vec(8), link_vec(9),
                                    link_vec(10), link_vec(11), link_vec(12), link_vec(13), link_vec(14)};

// A slot: the entries of one particle in one row (contiguous, x order, the first
// flagged kFirstInSlot), whose links' momentum exchange is summed in one run.
// Per link, with a = f*_i (outgoing), b = f_j(new) = a - 6 w_i (c_i . u_i) (bounced
// back), s = a + b, d = a - b and the link's surface velocity u_i = u0 + h x c_i
// (u0 at the fluid cell centre, h = W / 2; c_i . u_i = c_i . u0 as c_i . (h x c_i) = 0),
// the force is F_i = (c_i - u_i) a - (c_j - u_i) b = c_i s - u_i d (classic: c_i s).
// Per entry the sums Cs = sum c s, D = sum d, Cd = sum c d, Q = sum d c (x) c and
// P = sum s c (x) c give (exact rewrites of the per-link sums)
//   sum F_i        = Cs - u0 D - h x Cd
//   sum c_i x F_i  = -Cd x u0 - h tr(Q) + Q h
//   sum c_i (x) F_i = P - Cd (x) u0 - K,  K_u. = h x Q_u.
// Along the row, an entry has r0 = R0 + dx e_x (cell centre minus particle centre at
// minimum image, R0 at the slot's first entry) and u0 = U + dx G
// with U = V + W x R0, G = W x e_x; so the slot needs, besides the plain sums of
// Cs, D, Cd, Q (and P), only dx Cs, dx D, dx Cd and dx^2 D:
//   sum_e u0 D      = U D + G (dx D),   sum_e dx u0 D = U (dx D) + G (dx^2 D)
//   sum_e Cd x u0   = Cd x U + (dx Cd) x G,   likewise Cd (x) u0
//   torque = R0 x sum F + e_x x sum dx F + (1/2) sum c x F
//   stresslet = sum r_i (x) F_i = R0 (x) sum F + e_x (x) sum dx F + (1/2) sum c (x) F
// P (6 of the sums) is only needed for the stresslet, which a read-back pass sums on
// request (sampling steps); the bounce-back pass is the same code either way.
struct SlotSums {
  double Cs[3], Cd[3], xCs[3], xCd[3], Qd[6], P[6], D, xD, xxD;
  double r0[3], U[3], h[3];  // lever arm and surface velocity at the first cell, W / 2
};

// Store targets of the next row's entries, fetched for writing while this row's
// entries run (one next-row entry per entry here): the bounced populations go to
// lines that this row's sweep did not touch (covered neighbours' slots in the even
// step, the fluid cell's incoming slots in the odd step), and without the fetch
// each of those stores waits for its line (perf-reports/2026-12-16-link-stores.md).
// A direction already fetched for the previous entry in the same group of a
// line's cells is skipped (its target is most likely the same line).
struct NextRow {
  long e, end;  // next row's entries still to fetch for
  long row;     // next row's first cell index
  bool loads;   // also the outgoing populations (post pass: the sweep is long gone)
  int group = -1;        // line group (x / cells per line) of the previous fetched entry
  unsigned fetched = 0;  // its directions
};
template <class T>
inline void fetch_next(T* f, const BoundaryView& B, const long* oo, const long* oi, NextRow& nr) {
#if !defined(LBDEM_OFFLOAD)
  if (nr.e < nr.end) {
    const int x = B.x[nr.e];
    const long n = nr.row + x;
    const unsigned m = B.mask[nr.e] & ~kFirstInSlot;
    const int group = x / int(64 / sizeof(T));
    const unsigned todo = group == nr.group ? m & ~nr.fetched : m;
    nr.group = group;
    nr.fetched = m;
    for (unsigned bits = todo; bits; bits &= bits - 1) {
      const int i = __builtin_ctz(bits);
      __builtin_prefetch(f + n + oi[i], 1, 3);
      if (nr.loads) __builtin_prefetch(f + n + oo[i], 0, 3);
    }
    ++nr.e;
  }
#else
  (void)f; (void)B; (void)oo; (void)oi; (void)nr;
#endif
}

// The links of the slot's entries [e, end) and the slot's sums; returns end.
// bounce: do the bounce-back (b = f_j(new) computed and stored); otherwise read
// a and b back after it (links read and write disjoint slots: fluid cells on one
// side, covered cells on the other) and also sum P, for the stresslet.
// A link through the x-periodic boundary (cells x = 0 and nx - 1) stores b also
// nx cells over, where the step's periodic copies take it from: in the even
// layout b goes to an x ghost, which the row's ghost fill overwrites from the
// interior image; in the odd layout b goes to the fluid cell itself, which the
// fold overwrites from the x ghost on the other side. Writing both, b survives
// whether that copy has run already (the post pass, rows swept earlier) or runs
// later (the fused rows). The second location is read by no interior cell (only
// by the copy, or by the garbage cell x = nx), and b is read back from the first.
template <class T, bool galilean, bool bounce>
inline long slot_sums(T* f, const Shape& s, double Ly, const BoundaryView& B, const RigidView& p,
                      const long* oo, const long* oi, int y, int z, long e, long e1, SlotSums& S,
                      NextRow& nr) {
  const int q = B.particle[e];
  const double px = p.x[q];
  const long row = s.base + s.sx * y + s.sxy * z;
  const double Lx = s.nx, Lz = s.nz;
  // R0: first fluid cell centre - particle centre (minimum image)
  double rx0 = B.x[e] + 0.5 - px, ry0 = y + 0.5 - p.y[q], rz0 = z + 0.5 - p.z[q];
  rx0 = rx0 > 0.5 * Lx ? rx0 - Lx : (rx0 < -0.5 * Lx ? rx0 + Lx : rx0);
  ry0 = ry0 > 0.5 * Ly ? ry0 - Ly : (ry0 < -0.5 * Ly ? ry0 + Ly : ry0);
  rz0 = rz0 > 0.5 * Lz ? rz0 - Lz : (rz0 < -0.5 * Lz ? rz0 + Lz : rz0);
  const double hx = 0.5 * p.wx[q], hy = 0.5 * p.wy[q], hz = 0.5 * p.wz[q];
  const double Ux = p.vx[q] + 2.0 * (hy * rz0 - hz * ry0);
  const double Uy = p.vy[q] + 2.0 * (hz * rx0 - hx * rz0);
  const double Uz = p.vz[q] + 2.0 * (hx * ry0 - hy * rx0);
  const double Gy = 2.0 * hz, Gz = -2.0 * hy;  // W x e_x = (0, W_z, -W_y)
  // slot sums: Sa = sum s kA (Cs, -, P part), Sb = sum s kB (P part), Da = sum d kA
  // (Cd, D, Qd part), Db = sum d kB (Qd part); XSa, XDa, XXDa their dx and dx^2 moments
  const V8 z8 = {0, 0, 0, 0, 0, 0, 0, 0};
  const V4 z4 = {0, 0, 0, 0};
  V8 Sa = z8, Da = z8, XSa = z8, XDa = z8, XXDa = z8;
  V4 Sb = z4, Db = z4;
  do {
    // this cell's lever arm along x at minimum image, as an offset from the first
    // (a slot can be longer than half the box: a sphere of half the box's width)
    double rx = B.x[e] + 0.5 - px;
    rx = rx > 0.5 * Lx ? rx - Lx : (rx < -0.5 * Lx ? rx + Lx : rx);
    const double dx = rx - rx0;
    const double ux = Ux, uy = Uy + dx * Gy, uz = Uz + dx * Gz;
    const long n = row + B.x[e];
    const bool x_edge = B.x[e] == 0 || B.x[e] == s.nx - 1;
    if constexpr (bounce) fetch_next(f, B, oo, oi, nr);
    V8 sa = z8, da = z8;
    V4 sb = z4, db = z4;
    for (unsigned bits = B.mask[e] & ~kFirstInSlot; bits; bits &= bits - 1) {  // set directions, ascending
      const int i = __builtin_ctz(bits);
      const LinkDir& L = kDir[i];
      const LinkVec& K = kVec[i];
      const double a = double(f[n + oo[i]]);
      double b;
      if constexpr (bounce) {
        const T fin = T(a - L.w6 * (L.c[0] * ux + L.c[1] * uy + L.c[2] * uz));
        f[n + oi[i]] = fin;
        if (x_edge) {
          const int xt = B.x[e] + d3q15::cx[i];  // the covered neighbour's x
          if (xt < 0) f[n + oi[i] + s.nx] = fin;
          else if (xt >= s.nx) f[n + oi[i] - s.nx] = fin;
        }
        b = double(fin);
      } else {
        b = double(f[n + oi[i]]);
      }
      const double s_ = a + b;
      sa += s_ * K.a;
      if constexpr (!bounce) sb += s_ * K.b;
      if constexpr (galilean) {
        const double d = a - b;
        da += d * K.a;
        db += d * K.b;
      }
    }
    Sa += sa;
    XSa += dx * sa;
    if constexpr (!bounce) Sb += sb;
    if constexpr (galilean) {
      Da += da; Db += db;
      XDa += dx * da;
      XXDa += (dx * dx) * da;
    }
    ++e;
  } while (e < e1 && !(B.mask[e] & kFirstInSlot));
  S = SlotSums{{Sa[0], Sa[1], Sa[2]}, {Da[0], Da[1], Da[2]}, {XSa[0], XSa[1], XSa[2]},
               {XDa[0], XDa[1], XDa[2]}, {Da[4], Da[5], Da[6], Da[7], Db[0], Db[1]},
               {Sa[4], Sa[5], Sa[6], Sa[7], Sb[0], Sb[1]}, Da[3], XDa[3], XXDa[3], {rx0, ry0, rz0}, {Ux, Uy, Uz}, {hx, hy, hz}};
  return e;
}

// A slot's force, sum dx F (F, xF) and torque (T) from its sums.
template <bool galilean>
inline void slot_force_torque(const SlotSums& S, double* F, double* xF, double* T) {
  double cF[3];  // sum c x F
  const double* h = S.h;
  const double G[3] = {0.0, 2.0 * h[2], -2.0 * h[1]};  // W x e_x
  if constexpr (galilean) {
    for (int v = 0; v < 3; ++v) {
      const int v1 = (v + 1) % 3, v2 = (v + 2) % 3;
      F[v] = S.Cs[v] - (S.U[v] * S.D + G[v] * S.xD) - (h[v1] * S.Cd[v2] - h[v2] * S.Cd[v1]);
      xF[v] = S.xCs[v] - (S.U[v] * S.xD + G[v] * S.xxD) - (h[v1] * S.xCd[v2] - h[v2] * S.xCd[v1]);
    }
    const double* Q = S.Qd;
    const double tr = Q[0] + Q[1] + Q[2];
    const double Qh[3] = {Q[0] * h[0] + Q[3] * h[1] + Q[4] * h[2], Q[3] * h[0] + Q[1] * h[1] + Q[5] * h[2],
                          Q[4] * h[0] + Q[5] * h[1] + Q[2] * h[2]};
    for (int v = 0; v < 3; ++v) {
      const int v1 = (v + 1) % 3, v2 = (v + 2) % 3;
      // sum_e Cd x u0 = Cd x U + (dx Cd) x G
      const double CxU = S.Cd[v1] * S.U[v2] - S.Cd[v2] * S.U[v1] + (S.xCd[v1] * G[v2] - S.xCd[v2] * G[v1]);
      cF[v] = -CxU - h[v] * tr + Qh[v];
    }
  } else {
    for (int v = 0; v < 3; ++v) { F[v] = S.Cs[v]; xF[v] = S.xCs[v]; cF[v] = 0.0; }
  }
  const double* r = S.r0;
  // torque = R0 x F + e_x x (dx F) + (1/2) sum c x F,  e_x x w = (0, -w_z, w_y)
  T[0] = r[1] * F[2] - r[2] * F[1] + 0.5 * cF[0];
  T[1] = r[2] * F[0] - r[0] * F[2] - xF[2] + 0.5 * cF[1];
  T[2] = r[0] * F[1] - r[1] * F[0] + xF[1] + 0.5 * cF[2];
}

// Bounce-back of the row's slots, force and torque into acc (kForceWidth per slot).
template <class T, bool galilean>
inline void row_bounce(T* f, const Shape& s, double Ly, const BoundaryView& B, const RigidView& p,
                       const long* oo, const long* oi, int y, int z, long e0, long e1, double* acc,
                       NextRow& nr) {
  for (long e = e0; e < e1;) {
#if !defined(LBDEM_OFFLOAD)
    // The entry arrays kAheadEntries ahead (host). particle and slot are read once
    // per slot, a sparse stream the hardware prefetchers did not pick up beside the
    // sweep's 15-30 streams: their loads were about 30 % of this function's
    // samples, and the fused sweep ran 1.13-1.26x faster with these fetches
    // (perf-reports/2026-12-20-session21-entry-prefetch.md).
    constexpr long kAheadEntries = 64;
    __builtin_prefetch(B.particle + e + kAheadEntries);
    __builtin_prefetch(B.slot + e + kAheadEntries);
    __builtin_prefetch(B.x + e + kAheadEntries);
    __builtin_prefetch(B.mask + e + kAheadEntries);
#endif
    SlotSums S;
    const long end = slot_sums<T, galilean, true>(f, s, Ly, B, p, oo, oi, y, z, e, e1, S, nr);
    double* dst = acc + long(kForceWidth) * B.slot[e];
    double xF[3];
    slot_force_torque<galilean>(S, dst, xF, dst + 3);
    e = end;
  }
}

// Stresslet of the row's slots after their bounce-back (kStressWidth per slot): the
// sums again from the links' a and b, with P; sum r_i (x) F_i = R0 (x) F +
// e_x (x) sum dx F + (1/2) sum c (x) F, sum c (x) F = P - (Cd (x) U + (dx Cd) (x) G) - K,
// row u of K = h x (row u of Q). A pass of its own, so that the bounce-back pass is
// the same code with or without it (force and torque keep their bits).
template <class T, bool galilean>
inline void row_stresslet(T* f, const Shape& s, double Ly, const BoundaryView& B, const RigidView& p,
                          const long* oo, const long* oi, int y, int z, long e0, long e1, double* acc_s) {
  NextRow none{0, 0, 0, false};
  for (long e = e0; e < e1;) {
    SlotSums S;
    const long end = slot_sums<T, galilean, false>(f, s, Ly, B, p, oo, oi, y, z, e, e1, S, none);
    double F[3], xF[3], Tq[3];
    slot_force_torque<galilean>(S, F, xF, Tq);
    double* dst = acc_s + long(kStressWidth) * B.slot[e];
    const double* P = S.P;
    const double Pm[9] = {P[0], P[3], P[4], P[3], P[1], P[5], P[4], P[5], P[2]};
    const double* Qd = S.Qd;
    const double Qm[9] = {Qd[0], Qd[3], Qd[4], Qd[3], Qd[1], Qd[5], Qd[4], Qd[5], Qd[2]};
    const double* h = S.h;
    const double G[3] = {0.0, 2.0 * h[2], -2.0 * h[1]};
    for (int u = 0; u < 3; ++u) {
      const double* qr = Qm + 3 * u;
      const double K[3] = {h[1] * qr[2] - h[2] * qr[1], h[2] * qr[0] - h[0] * qr[2], h[0] * qr[1] - h[1] * qr[0]};
      for (int v = 0; v < 3; ++v) {
        const double M = galilean ? Pm[3 * u + v] - (S.Cd[u] * S.U[v] + S.xCd[u] * G[v]) - K[v] : Pm[3 * u + v];
        dst[3 * u + v] = S.r0[u] * F[v] + (u == 0 ? xF[v] : 0.0) + 0.5 * M;
      }
    }
    e = end;
  }
}
LBDEM_DECLARE_TARGET_END
}  // namespace

LBDEM_DECLARE_TARGET_BEGIN
template <class T>
LBDEM_ONE_COPY void apply_row_entries(T* f, const Shape& s, double Ly, Layout layout,
                                      const BoundaryView& B, const RigidView& p, bool galilean,
                                      bool stresslet, int y, int z, long e0, long e1, double* acc,
                                      double* acc_s, long next_end, bool fetch_loads, long next_begin) {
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
  // the next row (y + 1, or y = 0 of the next plane) owns entries [e1, next_end)
  NextRow nr{next_begin < 0 ? e1 : next_begin, next_end, y + 1 < s.ny ? s.base + s.sx * (y + 1) + s.sxy * z : s.base + s.sxy * (z + 1),
             fetch_loads};
  // exchange form as a template argument (no branches per link); the bounce-back
  // pass is the same code whether or not the stresslet pass follows
  if (galilean) row_bounce<T, true>(f, s, Ly, B, p, oo, oi, y, z, e0, e1, acc, nr);
  else row_bounce<T, false>(f, s, Ly, B, p, oo, oi, y, z, e0, e1, acc, nr);
  while (nr.e < nr.end) fetch_next(f, B, oo, oi, nr);  // a next row with more entries than this one
  if (stresslet) {
    if (galilean) row_stresslet<T, true>(f, s, Ly, B, p, oo, oi, y, z, e0, e1, acc_s);
    else row_stresslet<T, false>(f, s, Ly, B, p, oo, oi, y, z, e0, e1, acc_s);
  }
}
template void apply_row_entries<double>(double*, const Shape&, double, Layout, const BoundaryView&, const RigidView&, bool, bool, int, int, long, long, double*, double*, long, bool, long);
template void apply_row_entries<float>(float*, const Shape&, double, Layout, const BoundaryView&, const RigidView&, bool, bool, int, int, long, long, double*, double*, long, bool, long);
LBDEM_DECLARE_TARGET_END

template <class T>
void particle_bounce_back(T* __restrict f, const Shape& s, bool periodic_y, Layout layout,
                          BoundaryView B, RigidView p, double* __restrict acc, double* __restrict acc_s,
                          const long* row_start,
                          bool galilean, bool stresslet, bool fetch_next, const long* row_end) {
  const double Ly = periodic_y ? s.ny : 1e300;
  const Shape sh = s;
  const int ny = s.ny, nz = s.nz;
  // kernel addresses (device buffers in offload builds), captured as they are
  const exec::Raw<const long> rs{row_start}, re{row_end ? row_end : row_start + 1};  // re.p[r]: row r's end
  const exec::Raw<double> ac{acc}, as{acc_s};
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long r = y + long(ny) * z;
      // host: the next row's link lines (loads and stores) fetched meanwhile
      const bool fetch_row = fetch_next && r + 1 < long(ny) * nz;
      if (rs.p[r] < re.p[r])
        apply_row_entries(f, sh, Ly, layout, B, p, galilean, stresslet, y, z, rs.p[r], re.p[r], ac.p, as.p,
                          fetch_row ? re.p[r + 1] : 0, true, fetch_row ? rs.p[r + 1] : -1);
    }
}

void reduce_slots(const SlotLists& L, int n, int width, double* out) {
  constexpr int W = kSlotWidth, WF = kForceWidth, WS = kStressWidth;
  const SlotLists l = L;
  const bool with_s = width > WF;
  const exec::Raw<double> o{out};
  LBDEM_FOR
  for (int i = 0; i < n; ++i) {
    double sum[W] = {};
    const long k1 = l.start[i + 1];
    for (long k = l.start[i]; k < k1; ++k) {
#if !defined(LBDEM_OFFLOAD)
      // a particle's slots lie in many rows: fetch ahead (measured 1.8-2.1 -> 1.2-1.3 ms
      // per step when slots were last stored in row order, perf-reports 2026-12-15;
      // 48 slots ahead instead of 16: 0.78-0.85 -> 0.53-0.61 ms, 96: 0.61-0.79,
      // perf-reports/2026-12-20-session21-entry-prefetch.md)
      if (k + 48 < k1) {  // (both lines of a slot that straddles two)
        const double* ahead = l.acc + std::size_t(WF) * l.order[k + 48];
        __builtin_prefetch(ahead);
        __builtin_prefetch(ahead + WF - 1);
      }
#endif
      const std::size_t slot = std::size_t(l.order[k]);
      const double* a = l.acc + WF * slot;
      for (int w = 0; w < WF; ++w) sum[w] += a[w];
      if (with_s) {
        const double* b = l.acc_s + WS * slot;
        for (int w = 0; w < WS; ++w) sum[WF + w] += b[w];
      }
    }
    for (int w = 0; w < W; ++w) o.p[std::size_t(W) * i + w] = sum[w];
  }
}

template void particle_bounce_back<double>(double*, const Shape&, bool, Layout, BoundaryView, RigidView, double*, double*, const long*, bool, bool, bool, const long*);
template void particle_bounce_back<float>(float*, const Shape&, bool, Layout, BoundaryView, RigidView, double*, double*, const long*, bool, bool, bool, const long*);

}  // namespace lbdem
