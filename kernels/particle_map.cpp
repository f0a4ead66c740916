#include "particle_map.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#if defined(__AVX512F__) && !defined(LBDEM_OFFLOAD)
#include <immintrin.h>
#endif

namespace lbdem {

LBDEM_DECLARE_TARGET_BEGIN
LBDEM_ONE_COPY bool cell_inside(const SpheroidView& p, int i, double dx, double dy, double dz) {
  if (dx * dx + dy * dy + dz * dz >= p.rmax_sq[i]) return false;
  const double* r = p.R + 9 * i;  // body coordinates: R^T d
  const double bx = r[0] * dx + r[3] * dy + r[6] * dz;
  const double by = r[1] * dx + r[4] * dy + r[7] * dz;
  const double bz = r[2] * dx + r[5] * dy + r[8] * dz;
  return (bx * bx + by * by) * p.inv_r1sq[i] + bz * bz * p.inv_r2sq[i] < 1.0;
}
LBDEM_DECLARE_TARGET_END

namespace {
LBDEM_DECLARE_TARGET_BEGIN
// Row (y, z) of the map into o[0, nx).
inline void map_row(int* __restrict o, int nx, int y, int z, double Lx, double Ly, double Lz, const SpheroidView& p,
                    const ColumnView& c) {
  for (int x = 0; x < nx; ++x) o[x] = -1;
  const int col = y / c.bin + c.nby * (z / c.bin);
  // Candidates in chunks: first each one's row quadratic and its x interval, as
  // vectors (independent: no branch between the long chains of square root and
  // rounding); then, in ascending order (a cell keeps the lowest index that
  // contains it), the exact tests at the interval's ends and the fill.
  constexpr int kChunk = 32;
  constexpr int kRejected = -(1 << 30);
  // Q(t) - 1 at the cell centre decides where it is far from 0 (its rounding is
  // ~1e-15; inside, |d|^2 <= rmax^2 Q, so the bounding-sphere test of
  // cell_inside passes too); within kTie of the surface the exact test decides,
  // so the map is the per-cell gather's (test Mapping.RowIntervalsEqualPerCellGather)
  constexpr double kTie = 1e-9;
  for (int k0 = c.start[col], kend = c.start[col + 1]; k0 < kend; k0 += kChunk) {
    const int m = kend - k0 < kChunk ? kend - k0 : kChunk;
    int cxa[kChunk], cxb[kChunk];
    double ch[kChunk], cg[kChunk], cdy[kChunk], cdz[kChunk];
    LBDEM_SIMD
    for (int j = 0; j < m; ++j) {
      const int i = c.list[k0 + j];
      const double dy = min_image(y + 0.5 - p.y[i], Ly), dz = min_image(z + 0.5 - p.z[i], Lz);
      // body coordinates b_k = u_k t + v_k along the row (t = x + 0.5 - X_i);
      // Q(t) = sum_k D_k b_k^2 = a t^2 + 2 h t + g, inside where Q < 1, with the
      // particle's coefficients (SpheroidView::row)
      const int b = kRowCoeffs * i;  // gathers: element indices
      const double a = p.row[b], inv_a = p.row[b + 1];
      const double h = p.row[b + 2] * dy + p.row[b + 3] * dz,
                   g1 = (p.row[b + 4] * dy + 2.0 * p.row[b + 5] * dz) * dy + p.row[b + 6] * dz * dz - 1.0;
      // min over t of Q - 1 is -disc / a: above kTie no cell is inside or a tie
      const double disc = h * h - a * g1;
      const bool far = (dy * dy + dz * dz >= p.rmax_sq[i]) | (disc < -kTie * a);
      const double sq = std::sqrt(disc > 0 ? disc : 0.0), t1 = (-h - sq) * inv_a, t2 = (-h + sq) * inv_a;
      // unwrapped cells X with X + 0.5 - X_i in [t1, t2], one more on each side
      const double px = p.x[i];
      // floor and ceil through truncation (vectorises without -fno-trapping-math;
      // exact for |v| < 2^31, far beyond any grid)
      const double va = px + t1 - 0.5, vb = px + t2 - 0.5;
      const int ta = int(va), tb = int(vb);
      const int xa = ta - int(va < double(ta)), xb = tb + int(vb > double(tb));
      cxa[j] = far ? kRejected : xa;
      cxb[j] = xb < xa + nx ? xb : xa + nx;
      ch[j] = h;
      cg[j] = g1;
      cdy[j] = dy;
      cdz[j] = dz;
    }
    for (int j = 0; j < m; ++j) {
      if (cxa[j] == kRejected) continue;
      const int i = c.list[k0 + j];
      const double a = p.row[kRowCoeffs * i], h = ch[j], g1 = cg[j], dy = cdy[j], dz = cdz[j];
      const double px = p.x[i];
      const int xa = cxa[j], xb = cxb[j];
      // the exact test at the two cells of either end
      auto test = [&](int X) {
        // periodic wrap without a division (|X| < 2 nx: particles are smaller than the box)
        const int x = X < 0 ? X + nx : (X >= nx ? X - nx : X);
        if (o[x] >= 0) return;
        const double t = X + 0.5 - px, q1 = (a * t + 2.0 * h) * t + g1;
        const bool inside = q1 < -kTie || (q1 <= kTie && cell_inside(p, i, min_image(x + 0.5 - px, Lx), dy, dz));
        if (inside) o[x] = i;
      };
      if (xb - xa < 4) {
        for (int X = xa; X <= xb; ++X) test(X);
        continue;
      }
      test(xa);
      test(xa + 1);
      // cells X in [xa + 2, xb - 2] lie more than a cell inside [t1, t2]
      // (t(xa) > t1 - 1, t(xb) < t2 + 1), where Q - 1 = a (t - t1)(t - t2) < -a,
      // far below -kTie: inside without the test (the cells a lower index did not take)
      auto fill = [&](int x0, int x1) {  // wrapped, x0 <= x1
#if defined(__AVX512F__) && !defined(LBDEM_OFFLOAD)
        // masked vectors of 16 cells: the run is ~10 cells, whose scalar loop
        // ended in a mispredicted exit (perf: 7 % of this kernel's samples)
        const __m512i vi = _mm512_set1_epi32(i);
        for (int x = x0; x <= x1; x += 16) {
          const int left = x1 - x + 1;
          const __mmask16 m = left >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << left) - 1u);
          const __m512i v = _mm512_maskz_loadu_epi32(m, o + x);
          _mm512_mask_storeu_epi32(o + x, _mm512_mask_cmplt_epi32_mask(m, v, _mm512_setzero_si512()), vi);
        }
#else
        for (int x = x0; x <= x1; ++x) o[x] = o[x] < 0 ? i : o[x];
#endif
      };
      const int X0 = xa + 2, X1 = xb - 2;
      if (X0 < 0) fill(X0 + nx, std::min(X1, -1) + nx);
      if (X1 >= 0 && X0 < nx) fill(std::max(X0, 0), std::min(X1, nx - 1));
      if (X1 >= nx) fill(std::max(X0, nx) - nx, X1 - nx);
      test(xb - 1);
      test(xb);
    }
  }
}
LBDEM_DECLARE_TARGET_END
}  // namespace

void map_particles_rows(int* __restrict owner, int nx_shared, int ny, int nz, bool periodic_y,
                        SpheroidView p, ColumnView c) {
  const double Lz = nz, Ly = periodic_y ? ny : 1e300, Lx = nx_shared;
  const exec::Raw<int> own{owner};  // a kernel address
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      // the row's length as a local: the shared nx could alias the int stores
      // below (it was reloaded per cell, and the loops stayed scalar)
      const int nx = nx_shared;
      map_row(own.p + long(nx) * (y + long(ny) * z), nx, y, z, Lx, Ly, Lz, p, c);
    }
}

#if !defined(LBDEM_OFFLOAD)
void map_particles_rows_update(int* __restrict owner, int nx, int ny, int nz, bool periodic_y, SpheroidView p,
                               ColumnView c, std::vector<long>* changed) {
  const double Lz = nz, Ly = periodic_y ? ny : 1e300, Lx = nx;
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      thread_local std::vector<int> buf;
      if (buf.size() < std::size_t(nx)) buf.resize(std::size_t(nx));
      int* __restrict o = buf.data();
      map_row(o, nx, y, z, Lx, Ly, Lz, p, c);
      const long r = y + long(ny) * z;
      int* __restrict old = owner + long(nx) * r;
      std::vector<long>& ch = changed[r];
      ch.clear();
      // blocks of 16 cells compared as vectors; the few that differ cell by cell
      constexpr int kB = 16;
      for (int x0 = 0; x0 < nx; x0 += kB) {
        const int x1 = x0 + kB < nx ? x0 + kB : nx;
        int any = 0;
        for (int x = x0; x < x1; ++x) any |= o[x] ^ old[x];
        if (!any) continue;
        for (int x = x0; x < x1; ++x)
          if (o[x] != old[x]) {
            ch.push_back(x + long(nx) * r);
            old[x] = o[x];
          }
      }
    }
}
#endif

void map_particles_to_cells(int* __restrict owner, int nx, int ny, int nz, bool periodic_y,
                            SpheroidView p, BinView b) {
  const double Lx = nx, Lz = nz, Ly = periodic_y ? ny : 1e300;
  const int bin = b.bin, nbx = b.nbx, nby = b.nby;
  const BinView bins = b;            // kernel addresses as members
  const exec::Raw<int> out{owner};
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long row = long(nx) * (y + long(ny) * z);
      const int byz = (y / bin) * nbx + (z / bin) * nbx * nby;
      for (int x = 0; x < nx; ++x) {
        const int bidx = x / bin + byz;
        int own = -1;
        for (int k = bins.start[bidx]; k < bins.start[bidx + 1] && own < 0; ++k) {
          const int i = bins.list[k];  // ascending: the first hit is the lowest index
          if (cell_inside(p, i, min_image(x + 0.5 - p.x[i], Lx), min_image(y + 0.5 - p.y[i], Ly),
                          min_image(z + 0.5 - p.z[i], Lz)))
            own = i;
        }
        out.p[row + x] = own;
      }
    }
}

}  // namespace lbdem
