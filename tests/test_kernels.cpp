// Kernel-level unit tests: lattice constants, equilibrium moments, exact
// streaming, collision invariants (mass, momentum; momentum gain = F with Guo).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "core/aligned_buffer.hpp"
#include "core/device_array.hpp"
#include "kernels/halo.hpp"
#include "kernels/stream_collide.hpp"
#include "bench/ceiling.hpp"

using namespace lbdem;
using namespace lbdem::d3q15;

// Lattice isotropy (any textbook, e.g. Kruger et al. 2017, sec. 3.4): sum w = 1,
// sum w c_a c_b = cs2 delta_ab, fourth moment cs2^2 (dd + dd + dd); odd moments 0.
TEST(D3Q15, WeightsAndIsotropy) {
  double s0 = 0, s2[3][3] = {}, s4xxxx = 0, s4xxyy = 0, s1 = 0, s3 = 0;
  for (int q = 0; q < Q; ++q) {
    const int c[3] = {cx[q], cy[q], cz[q]};
    s0 += w[q];
    s1 += w[q] * c[0];
    s3 += w[q] * c[0] * c[1] * c[1];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) s2[a][b] += w[q] * c[a] * c[b];
    s4xxxx += w[q] * c[0] * c[0] * c[0] * c[0];
    s4xxyy += w[q] * c[0] * c[0] * c[1] * c[1];
    EXPECT_EQ(cx[opposite(q)], -cx[q]);
    EXPECT_EQ(cy[opposite(q)], -cy[q]);
    EXPECT_EQ(cz[opposite(q)], -cz[q]);
  }
  EXPECT_NEAR(s0, 1.0, 1e-15);
  EXPECT_NEAR(s1, 0.0, 1e-15);
  EXPECT_NEAR(s3, 0.0, 1e-15);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(s2[a][b], a == b ? cs2 : 0.0, 1e-15);
  EXPECT_NEAR(s4xxxx, 3 * cs2 * cs2, 1e-15);
  EXPECT_NEAR(s4xxyy, cs2 * cs2, 1e-15);
}

// Equilibrium moments: sum feq = rho, sum feq c = rho u, sum feq c c = rho cs2 I + rho u u
// (exact for the second-order polynomial equilibrium on D3Q15).
TEST(D3Q15, EquilibriumMoments) {
  const double rho = 1.037, u[3] = {0.031, -0.017, 0.022};
  const double usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
  double m0 = 0, m1[3] = {}, m2[3][3] = {};
  for (int q = 0; q < Q; ++q) {
    const double f = equilibrium_shifted<double>(q, rho - 1.0, rho, u[0], u[1], u[2], usq) + w[q];
    const int c[3] = {cx[q], cy[q], cz[q]};
    m0 += f;
    for (int a = 0; a < 3; ++a) {
      m1[a] += f * c[a];
      for (int b = 0; b < 3; ++b) m2[a][b] += f * c[a] * c[b];
    }
  }
  EXPECT_NEAR(m0, rho, 1e-15);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(m1[a], rho * u[a], 1e-16);
    for (int b = 0; b < 3; ++b)
      EXPECT_NEAR(m2[a][b], rho * ((a == b ? cs2 : 0.0) + u[a] * u[b]), 1e-15);
  }
}

namespace {
template <class T>
void fill_random(T* f, const Shape& s, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-0.01, 0.01);
  for (int z = 0; z < s.nz; ++z)
    for (int y = 0; y < s.ny; ++y)
      for (int x = 0; x < s.nx; ++x)
        for (int q = 0; q < Q; ++q) f[q * s.cells + s.idx(x, y, z)] = T(w[q] * d(rng));
}
}  // namespace

// Streaming alone (omega = 0: f + 0 * (feq - f) == f exactly) on an L^3 periodic
// box moves every population by c_q per step, so after L steps each population
// is back where it started, bit for bit. Holds for AA (with ghost fill/fold) and pull.
TEST(Streaming, PeriodicBoxReturnsExactlyAfterLSteps) {
  const int L = 6;
  const Shape s = make_shape(L, L, L, 8);
  const Periodicity per{true, true, true};
  const Bgk<double> none{0.0, 0, 0, 0};
  AlignedBuffer<double> f(s.size()), init(s.size());
  fill_random(f.data(), s, 7);
  for (long i = 0; i < s.size(); ++i) init[i] = f[i];
  f.to_device();  // kernels run on the device copy in offload builds
  for (int t = 0; t < L; t += 2) {
    stream_collide_aa_even<double, false>(f.data(), s, none);
    fill_periodic_ghosts(f.data(), s, per);
    stream_collide_aa_odd<double, false>(f.data(), s, none);
    fold_periodic_ghosts(f.data(), s, per);
  }
  f.to_host();
  long mismatches = 0;
  for (int z = 0; z < L; ++z)
    for (int y = 0; y < L; ++y)
      for (int x = 0; x < L; ++x)
        for (int q = 0; q < Q; ++q) {
          const long i = q * s.cells + s.idx(x, y, z);
          mismatches += f[i] != init[i];
        }
  EXPECT_EQ(mismatches, 0);

  // One AA step pair moves population q by 2 c_q: check it cell by cell.
  stream_collide_aa_even<double, false>(f.data(), s, none);
  fill_periodic_ghosts(f.data(), s, per);
  stream_collide_aa_odd<double, false>(f.data(), s, none);
  fold_periodic_ghosts(f.data(), s, per);
  f.to_host();
  mismatches = 0;
  for (int z = 0; z < L; ++z)
    for (int y = 0; y < L; ++y)
      for (int x = 0; x < L; ++x)
        for (int q = 0; q < Q; ++q) {
          const int xs = ((x - 2 * cx[q]) % L + L) % L, ys = ((y - 2 * cy[q]) % L + L) % L,
                    zs = ((z - 2 * cz[q]) % L + L) % L;
          mismatches += f[q * s.cells + s.idx(x, y, z)] != init[q * s.cells + s.idx(xs, ys, zs)];
        }
  EXPECT_EQ(mismatches, 0);

  // Pull scheme: L steps, exact return.
  AlignedBuffer<double> g(s.size());
  for (long i = 0; i < s.size(); ++i) f[i] = init[i];
  f.to_device();
  for (int t = 0; t < L; ++t) {
    fill_periodic_ghosts(f.data(), s, per);
    stream_collide_pull<double, false>(f.data(), g.data(), s, none);
    f.swap(g);
  }
  f.to_host();
  mismatches = 0;
  for (int z = 0; z < L; ++z)
    for (int y = 0; y < L; ++y)
      for (int x = 0; x < L; ++x)
        for (int q = 0; q < Q; ++q) {
          const long i = q * s.cells + s.idx(x, y, z);
          mismatches += f[i] != init[i];
        }
  EXPECT_EQ(mismatches, 0);
}

// BGK conserves mass and momentum per cell (sum (feq - f) = 0, sum c (feq - f) = 0);
// with Guo forcing the momentum gains exactly F per step (sum S_q c_q + shift = F).
template <class T>
void check_collision(double tol, double omega) {
  const int n = 8;
  const Shape s = make_shape(n, n, n, 64 / sizeof(T));
  AlignedBuffer<T> f(s.size());
  fill_random(f.data(), s, 11);
  f.to_device();
  auto moments = [&](int x, int y, int z, double m[4]) {
    m[0] = m[1] = m[2] = m[3] = 0;
    for (int q = 0; q < Q; ++q) {
      const double v = double(f[q * s.cells + s.idx(x, y, z)]) + w[q];
      m[0] += v; m[1] += cx[q] * v; m[2] += cy[q] * v; m[3] += cz[q] * v;
    }
  };
  std::vector<double> before(4 * n * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) moments(x, y, z, &before[4 * (x + n * (y + n * z))]);
  const Bgk<T> p{T(omega), T(1e-4), T(-2e-4), T(3e-4)};
  collide_in_place<T, true>(f.data(), s, p);
  f.to_host();
  double err_mass = 0, err_mom = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        double m[4];
        moments(x, y, z, m);
        const double* b = &before[4 * (x + n * (y + n * z))];
        err_mass = std::fmax(err_mass, std::fabs(m[0] - b[0]));
        err_mom = std::fmax(err_mom, std::fabs(m[1] - b[1] - double(p.fx)));
        err_mom = std::fmax(err_mom, std::fabs(m[2] - b[2] - double(p.fy)));
        err_mom = std::fmax(err_mom, std::fabs(m[3] - b[3] - double(p.fz)));
      }
  EXPECT_LT(err_mass, tol);
  EXPECT_LT(err_mom, tol);
}
// Round-off bound: 15 terms of size ~1e-3 (shifted populations), eps_double ~1e-16.
// (omega = 1 runs the kernels' unit form, collide_bgk.hpp; 1.3 the general one)
TEST(Collision, ConservesMassAndMomentumDouble) {
  check_collision<double>(1e-15, 1.3);
  check_collision<double>(1e-15, 1.0);
}
// float: the same bound with eps_float = 6e-8 -> ~1e-8 on sums of 15 terms ~1e-3.
TEST(Collision, ConservesMassAndMomentumFloat) {
  check_collision<float>(1e-8, 1.3);
  check_collision<float>(1e-8, 1.0);
}

// With omega = 1 (tau = 1) and no force, BGK replaces f by its equilibrium
// (f + 1 (feq - f) = feq), so collide_bgk's pair form in the momentum j must
// reproduce d3q15::equilibrium_shifted (the textbook form in u, written
// separately) for any state: this checks every moment of the equilibrium the
// collision relaxes to, the second (viscous stress) included, which mass and
// momentum conservation alone do not. Random states: 15 populations in
// +/-0.005, so |drho| and |j| below 0.075; both forms evaluate the same
// polynomial with ~20 roundings of terms below 0.05 (w drho, w rho (c.u)^2, ...),
// so 64 ulp of 0.05 bounds the difference. Both forms of the update: the general
// f + omega (feq - f) and the unit form (feq directly, which the kernels use where
// omega is exactly 1).
template <class T, bool Unit>
void check_equilibrium_fixed_point() {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> U(-0.005, 0.005);
  const Bgk<T> p{T(1), T(0), T(0), T(0)};
  const double tol = 64 * double(std::numeric_limits<T>::epsilon()) * 0.05;
  double worst = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    T f[Q];
    for (int q = 0; q < Q; ++q) f[q] = T(U(rng));
    double drho = 0, j[3] = {0, 0, 0};
    for (int q = 0; q < Q; ++q) {
      drho += double(f[q]);
      j[0] += cx[q] * double(f[q]); j[1] += cy[q] * double(f[q]); j[2] += cz[q] * double(f[q]);
    }
    const double rho = 1 + drho, ux = j[0] / rho, uy = j[1] / rho, uz = j[2] / rho;
    const double usq = ux * ux + uy * uy + uz * uz;
    collide_bgk<T, false, Unit>(f, p);
    for (int q = 0; q < Q; ++q)
      worst = std::fmax(worst, std::fabs(double(f[q]) - equilibrium_shifted<double>(q, drho, rho, ux, uy, uz, usq)));
  }
  std::printf("omega = 1, %s form: largest |f - feq| %.3g (tolerance %.3g)\n", Unit ? "unit" : "general", worst, tol);
  EXPECT_LT(worst, tol);
}
TEST(Collision, OmegaOneGivesTheEquilibriumDouble) {
  check_equilibrium_fixed_point<double, false>();
  check_equilibrium_fixed_point<double, true>();
}
TEST(Collision, OmegaOneGivesTheEquilibriumFloat) {
  check_equilibrium_fixed_point<float, false>();
  check_equilibrium_fixed_point<float, true>();
}

// With a Guo force at omega = 1 the unit form differs from the general one only
// by the rounding of f + (feq - f) against feq: per population at most one
// rounding of each of |f| and |feq - f| (<= 0.02 here) and one of the result,
// so 4 eps of 0.05 bounds it.
template <class T>
void check_unit_form_forced() {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> U(-0.005, 0.005);
  const Bgk<T> p{T(1), T(1e-4), T(-2e-4), T(3e-4)};
  const double tol = 4 * double(std::numeric_limits<T>::epsilon()) * 0.05;
  double worst = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    T a[Q], b[Q];
    for (int q = 0; q < Q; ++q) a[q] = b[q] = T(U(rng));
    collide_bgk<T, true, false>(a, p);
    collide_bgk<T, true, true>(b, p);
    for (int q = 0; q < Q; ++q) worst = std::fmax(worst, std::fabs(double(a[q]) - double(b[q])));
  }
  std::printf("omega = 1 with force: largest |general - unit| %.3g (tolerance %.3g)\n", worst, tol);
  EXPECT_LT(worst, tol);
}
TEST(Collision, UnitFormEqualsGeneralFormForcedDouble) { check_unit_form_forced<double>(); }
TEST(Collision, UnitFormEqualsGeneralFormForcedFloat) { check_unit_form_forced<float>(); }

// The host AA odd step loads and stores whole aligned lines and does the one-cell
// x shift in registers (stream_collide.cpp, aa_odd_lines); the plain-loop form
// (stream_collide_aa_odd_loops, the device build's) does shifted accesses. Both
// compute the same arithmetic per cell, so the whole array, ghosts and padding
// included, must agree after a step to rounding (the two compilations may fuse
// multiply-adds differently): rows of 300 (not whole lines: the bulk sweeps
// [0, nxv)) and of 21 cells, with and without body force, double and float. A
// wrong shift or a lost edge cell would differ by a whole population (~1e-2).
// Except one set of locations, by design: the +x results of the padding cell
// x = nxv - 1 (nxv > nx), which the loops store into x = nxv and the lines do not
// (there x = nxv is the next row's x = 0, Shape::tail_alias, whose +x slots the
// x fold overwrites after the step).
namespace {
// x is periodic in every lbdem grid: the whole-line odd step takes x = -1 of the
// rows inside the y and z boundaries as its periodic image x = nx - 1 (halo.hpp,
// x_inner_row), so random inputs get that relation first (all rows, ghost rows
// included; where x = -1 is the previous row's padding cell, that cell changes
// with it).
template <class T>
void periodic_x_minus_ghosts(T* f, const Shape& s) {
  for (int q = 0; q < d3q15::Q; ++q)
    for (int z = -1; z <= s.nz; ++z)
      for (int y = -1; y <= s.ny; ++y) f[q * s.cells + s.idx(-1, y, z)] = f[q * s.cells + s.idx(s.nx - 1, y, z)];
}
template <class T, bool Forced>
void check_odd_lines(int nx, int ny, int nz) {
  const Shape s = make_shape(nx, ny, nz, 64 / int(sizeof(T)));
  AlignedBuffer<T> a(s.size()), b(s.size());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-0.01, 0.01);
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = b[i] = T(U(rng));
  periodic_x_minus_ghosts(a.data(), s);
  periodic_x_minus_ghosts(b.data(), s);
  a.to_device(); b.to_device();  // offload builds: kernels run on the device copies
  const Bgk<T> p{T(1 / 0.7), T(Forced ? 1e-5 : 0), T(Forced ? -2e-5 : 0), T(0)};
  stream_collide_aa_odd<T, Forced>(a.data(), s, p);
  stream_collide_aa_odd_loops<T, Forced>(b.data(), s, p);
  a.to_host(); b.to_host();
  long differ = 0, changed = 0;
  // Populations here stay below 0.02; the two forms may contract different
  // multiply-adds (measured: 4 ulp in double, 2 in float), so 8 ulp at 0.02.
  const double tol = 8 * double(std::numeric_limits<T>::epsilon()) * 0.02;
  double worst = 0;
  std::vector<char> skip(a.size(), 0);
  if (s.nxv > s.nx)
    for (int q = 0; q < d3q15::Q; ++q)
      if (d3q15::cx[q] == 1)
        for (int z = 0; z < nz; ++z)
          for (int y = 0; y < ny; ++y)
            skip[std::size_t(q * s.cells + s.idx(s.nxv, y + d3q15::cy[q], z + d3q15::cz[q]))] = 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (skip[i]) continue;
    const double d = std::abs(double(a[i]) - double(b[i]));
    worst = std::max(worst, d);
    differ += d > tol;
  }
  std::printf("AA odd lines vs loops %dx%dx%d: largest difference %.3g (tolerance %.3g)\n", nx, ny, nz, worst, tol);
  EXPECT_EQ(differ, 0) << nx << "x" << ny << "x" << nz;
  for (std::size_t i = 0; i < a.size(); i += 7) changed += a[i] != T(0);
  EXPECT_GT(changed, 0);
}
}  // namespace
TEST(Streaming, AaOddAlignedLinesEqualShiftedLoops) {
  check_odd_lines<double, false>(300, 7, 6);
  check_odd_lines<double, true>(21, 9, 5);
  check_odd_lines<float, false>(300, 7, 6);
  check_odd_lines<float, true>(21, 9, 5);
}

namespace {
// The fused kernels' view of a grid with 30 % of its interior cells covered at
// random and no link entries.
struct CoveredNoLinks {
  std::vector<CoverFlag> covered;
  std::vector<long> row_start;
  DeviceArray<CoverFlag> k_covered;  // kernel-side copies (device buffers in offload builds)
  DeviceArray<long> k_rows;
  FusedLinks links{};
  CoveredNoLinks(const Shape& s, std::mt19937& rng, bool periodic_y)
      : covered(std::size_t(s.nxv) * s.ny * s.nz, 0), row_start(std::size_t(s.ny) * s.nz + 1, 0) {
    std::uniform_real_distribution<double> U(-0.01, 0.01);
    for (int z = 0; z < s.nz; ++z)
      for (int y = 0; y < s.ny; ++y)
        for (int x = 0; x < s.nx; ++x) covered[x + std::size_t(s.nxv) * (y + std::size_t(s.ny) * z)] = U(rng) < -0.004;
    links = FusedLinks{k_covered.upload(covered), k_rows.upload(row_start), BoundaryView{}, RigidView{}, periodic_y,
                       true, false, nullptr, nullptr};
  }
};

// Two copies of the same random populations, plain kernel and fused: one stepped
// without and one with a kernel's row-wise ghost pass (step(f, fused, row) returns
// whether the kernel did it; hosts must), each followed by the global ghost pass
// told what was done (ghost(f, done)); check(a, b, fused) compares them.
template <class T, class Step, class Ghost, class Check>
void row_pass_pairs(const Shape& s, std::mt19937& rng, Step step, Ghost ghost, Check check) {
  std::uniform_real_distribution<double> U(-0.01, 0.01);
  for (int fused = 0; fused < 2; ++fused) {
    AlignedBuffer<T> a(s.size()), b(s.size());
    for (std::size_t i = 0; i < a.size(); ++i) a[i] = b[i] = T(U(rng));
    a.to_device(); b.to_device();
    step(a.data(), fused != 0, false);
    const bool done = step(b.data(), fused != 0, true);
    ghost(a.data(), false);
    ghost(b.data(), done);
    a.to_host(); b.to_host();
#if !defined(LBDEM_OFFLOAD)
    EXPECT_TRUE(done);  // the host forms do the row pass
#endif
    check(a, b, fused != 0);
  }
}
}  // namespace

// The host odd step can fold the x-periodic ghosts row by row (fold_x) instead of
// the global fold's x pass over every row; the fold then completes only the rows
// the y and z folds bring values into. The interior after the fold must be the
// same bits either way (both are copies of the same values; with walls, except
// the wall rows' slots from the wall, which the wall rule then sets): walls in y and fully
// periodic, rows of 300, 21 and 16 cells (whole lines), double and float, the plain
// and the fused odd step (30 % of the cells covered, no link entries).
namespace {
template <class T>
void check_row_fold(int nx, int ny, int nz, Periodicity per) {
  const Shape s = make_shape(nx, ny, nz, 64 / int(sizeof(T)));
  std::mt19937 rng(5);
  const CoveredNoLinks cov(s, rng, per.y);
  const Bgk<T> p{T(1 / 0.7), T(0), T(0), T(0)};
  row_pass_pairs<T>(
      s, rng,
      [&](T* f, bool fused, bool row) {
        return fused ? stream_collide_aa_odd_fused<T, false>(f, s, p, cov.links, row)
                     : stream_collide_aa_odd<T, false>(f, s, p, row);
      },
      [&](T* f, bool done) { fold_periodic_ghosts(f, s, per, done); },
      [&](const AlignedBuffer<T>& a, const AlignedBuffer<T>& b, bool fused) {
        long differ = 0;
        for (int q = 0; q < d3q15::Q; ++q)
          for (int z = 0; z < nz; ++z)
            for (int y = 0; y < ny; ++y)
              for (int x = 0; x < nx; ++x) {
                // with walls, the slots of the wall rows that come from the wall are
                // the wall rule's (it overwrites them after the fold, Fluid::step)
                if (!per.y && ((y == 0 && d3q15::cy[q] == 1) || (y == ny - 1 && d3q15::cy[q] == -1))) continue;
                const long i = q * s.cells + s.idx(x, y, z);
                differ += a[i] != b[i];
              }
        EXPECT_EQ(differ, 0) << nx << "x" << ny << "x" << nz << (per.y ? " periodic y" : " walls") << (fused ? " fused" : "");
      });
}
}  // namespace
TEST(Streaming, AaOddRowFoldEqualsGlobalFold) {
  for (const Periodicity per : {Periodicity{true, false, true}, Periodicity{true, true, true}}) {
    check_row_fold<double>(300, 7, 6, per);
    check_row_fold<double>(21, 9, 5, per);
    check_row_fold<float>(16, 5, 4, per);
    check_row_fold<float>(300, 7, 6, per);
  }
}

// With walls in y, the host even step can copy the rows of the planes z = 0 and
// nz - 1 into the opposite z ghost plane right after each row (fill_z) instead of
// the ghost fill's z pass: every interior slot and every slot of the two z ghost
// planes (rows inside the walls, x ghosts included) must be the same bits, plain and
// fused (30 % covered, no link entries), rows of 300 and 21, double and float, and
// a grid one plane deep (both ghost planes from the one plane).
namespace {
template <class T>
void check_row_fill(int nx, int ny, int nz) {
  const Shape s = make_shape(nx, ny, nz, 64 / int(sizeof(T)));
  const Periodicity per{true, false, true};
  std::mt19937 rng(6);
  const CoveredNoLinks cov(s, rng, false);
  const Bgk<T> p{T(1 / 0.7), T(0), T(0), T(0)};
  row_pass_pairs<T>(
      s, rng,
      [&](T* f, bool fused, bool row) {
        return fused ? stream_collide_aa_even_fused<T, false>(f, s, p, cov.links, row)
                     : stream_collide_aa_even<T, false>(f, s, p, row);
      },
      [&](T* f, bool done) { fill_periodic_ghosts(f, s, per, exec::kRowFusion, done); },
      [&](const AlignedBuffer<T>& a, const AlignedBuffer<T>& b, bool fused) {
        long differ = 0, ghost_slots = 0;
        for (int q = 0; q < d3q15::Q; ++q)
          for (int z = -1; z <= nz; ++z)
            for (int y = 0; y < ny; ++y)
              for (int x = -1; x <= nx; ++x) {
                const bool ghost_z = z < 0 || z >= nz;
                if (!ghost_z && (x < 0 || x >= nx)) continue;
                const long i = q * s.cells + s.idx(x, y, z);
                differ += a[i] != b[i];
                ghost_slots += ghost_z;
              }
        EXPECT_EQ(differ, 0) << nx << "x" << ny << "x" << nz << (fused ? " fused" : "");
        EXPECT_GT(ghost_slots, 0);
      });
}
}  // namespace
TEST(Streaming, AaEvenRowFillEqualsGhostFill) {
  check_row_fill<double>(300, 7, 6);
  check_row_fill<double>(21, 9, 1);
  check_row_fill<float>(300, 7, 6);
  check_row_fill<float>(21, 9, 5);
}

// The host AA steps keep no x = -1 ghost in the rows inside the y and z boundaries
// (halo.hpp, x_inner_row): the even step leaves it alone, and the odd step reads
// x = nx - 1 there and folds its first cell's -x result straight into x = nx - 1.
// Derivation: x is periodic, so x = -1 holds the image of x = nx - 1 whenever it
// is read. Check: one even + odd step of the host path (row ghost fill, row fold)
// against the reference with every ghost filled from the interior before the odd
// step (the global fill, x included) and the plain-loop odd step with the global
// fold. Every interior slot must agree to rounding (the loop and line forms may
// contract multiply-adds differently: 8 ulp at populations of 0.02, as above);
// periodic in y and z and with the y ghosts left as they are (walls), rows of 300
// and 21 cells, double and float.
namespace {
template <class T>
void check_inner_x_ghosts(int nx, int ny, int nz, Periodicity per) {
  const Shape s = make_shape(nx, ny, nz, 64 / int(sizeof(T)));
  AlignedBuffer<T> a(s.size()), b(s.size());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-0.01, 0.01);
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = b[i] = T(U(rng));
  const Bgk<T> p{T(1 / 0.7), T(0), T(0), T(0)};
  a.to_device(); b.to_device();
  // host path (what Fluid::step does for an aligned array)
  const bool z_done = stream_collide_aa_even<T, false>(a.data(), s, p, !per.y);
  fill_periodic_ghosts(a.data(), s, per, exec::kRowFusion, z_done);
  const bool x_done = stream_collide_aa_odd<T, false>(a.data(), s, p, true);
  fold_periodic_ghosts(a.data(), s, per, x_done);
  // reference: all ghosts from the interior, shifted loops, global fold
  stream_collide_aa_even<T, false>(b.data(), s, p);
  fill_periodic_ghosts(b.data(), s, per);
  stream_collide_aa_odd_loops<T, false>(b.data(), s, p);
  fold_periodic_ghosts(b.data(), s, per, false);
  a.to_host(); b.to_host();
  const double tol = 8 * double(std::numeric_limits<T>::epsilon()) * 0.02;
  long differ = 0, inner = 0;
  double worst = 0;
  for (int q = 0; q < d3q15::Q; ++q)
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y) {
        // with walls the wall rows' slots from the wall belong to the wall rule
        inner += x_inner_row(s, y, z);
        for (int x = 0; x < nx; ++x) {
          if (!per.y && ((y == 0 && d3q15::cy[q] == 1) || (y == ny - 1 && d3q15::cy[q] == -1))) continue;
          const long i = q * s.cells + s.idx(x, y, z);
          const double d = std::abs(double(a[i]) - double(b[i]));
          worst = std::max(worst, d);
          differ += d > tol;
        }
      }
  std::printf("AA step without inner x = -1 ghosts %dx%dx%d: largest difference %.3g (tolerance %.3g)\n", nx, ny, nz,
              worst, tol);
  EXPECT_EQ(differ, 0) << nx << "x" << ny << "x" << nz << (per.y ? " periodic y" : " walls");
  if (exec::kRowFusion && nx % (64 / int(sizeof(T))) != 0) {
    EXPECT_GT(inner, 0);  // the case is exercised
  }
}
}  // namespace
TEST(Streaming, AaStepWithoutInnerXGhostsEqualsFullGhostReference) {
  check_inner_x_ghosts<double>(300, 7, 6, {true, true, true});
  check_inner_x_ghosts<double>(21, 9, 5, {true, false, true});
  check_inner_x_ghosts<float>(300, 7, 6, {true, false, true});
  check_inner_x_ghosts<float>(21, 9, 5, {true, true, true});
}

// The fused AA odd step (particle links, stream_collide_aa_odd_fused) leaves every
// slot a covered cell writes exactly as it was (a covered cell stores back what it
// loaded), and fluid cells get the plain odd step's values (to rounding, as above).
// Random covered cells (30 %), no link entries, double and float, rows of 300 and 21.
namespace {
template <class T>
void check_odd_fused_covered(int nx, int ny, int nz) {
  using namespace d3q15;
  const Shape s = make_shape(nx, ny, nz, 64 / int(sizeof(T)));
  AlignedBuffer<T> a(s.size()), b(s.size()), before(s.size());
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> U(-0.01, 0.01);
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = b[i] = before[i] = T(U(rng));
  for (T* g : {a.data(), b.data(), before.data()}) periodic_x_minus_ghosts(g, s);  // (check_odd_lines)
  const Bgk<T> p{T(1 / 0.7), T(0), T(0), T(0)};
  std::vector<CoverFlag> covered(std::size_t(s.nxv) * ny * nz, 0);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) covered[x + std::size_t(s.nxv) * (y + std::size_t(ny) * z)] = U(rng) < -0.004;
  std::vector<long> row_start(std::size_t(ny) * nz + 1, 0);
  DeviceArray<CoverFlag> k_covered;  // kernel-side copies (device buffers in offload builds)
  DeviceArray<long> k_rows;
  const FusedLinks none{k_covered.upload(covered), k_rows.upload(row_start), BoundaryView{}, RigidView{}, false,
                        true, false, nullptr, nullptr};
  a.to_device(); b.to_device();
  stream_collide_aa_odd<T, false>(a.data(), s, p);
  stream_collide_aa_odd_fused<T, false>(b.data(), s, p, none);
  a.to_host(); b.to_host();
  const double tol = 8 * double(std::numeric_limits<T>::epsilon()) * 0.02;
  long kept = 0, moved = 0, bad = 0, ncov = 0;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const bool cov = covered[x + std::size_t(s.nxv) * (y + std::size_t(ny) * z)] != 0;
        ncov += cov;
        for (int q = 0; q < Q; ++q) {
          const long i = q * s.cells + s.idx(x, y, z) + s.off(q);  // slot q the cell writes
          if (cov) kept += b[i] == before[i];
          else { moved += std::abs(double(b[i]) - double(a[i])) <= tol; bad += std::abs(double(b[i]) - double(a[i])) > tol; }
        }
      }
  EXPECT_GT(ncov, 0);
  EXPECT_EQ(kept, ncov * Q);
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(moved, (long(nx) * ny * nz - ncov) * Q);
}
}  // namespace
TEST(Streaming, AaOddFusedCoveredCellsKeepTheirSlots) {
  check_odd_fused_covered<double>(300, 7, 6);
  check_odd_fused_covered<double>(21, 9, 5);
  check_odd_fused_covered<float>(300, 7, 6);
  check_odd_fused_covered<float>(21, 9, 5);
}

// The benchmark's same-pattern ceilings (bench/ceiling.hpp) are the reference of the
// fluid kernels' `roofline`; each must move all 15 arrays (2 Q S bytes per cell,
// performance.md). Each pass is a permutation of the values with no fixed point
// (array q's value goes to array ceiling_target(q)), so that no store writes back
// the value it loaded: such a store (the rest population's f[0] = f[0] under the
// pairing q -> opp(q)) was removed by the compiler, and the ceiling moved 14 arrays.
// On distinct values, every location of the pattern must hold a different value
// afterwards, namely the one the permutation assigns it; the inverse pass restores
// every value.
namespace {
template <class T>
void check_ceilings_move_every_array() {
  const Shape s = make_shape(37, 5, 4, 64 / int(sizeof(T)));
  const long n = (s.interior() / 16) * 16;
  std::vector<T> init(s.size());
  for (long i = 0; i < s.size(); ++i) init[i] = T(i % 4000000) + T(0.25);  // distinct (exact in float)
  for (int variant = 0; variant < 2; ++variant) {
    AlignedBuffer<T> f(s.size());
    std::copy(init.begin(), init.end(), f.data());
    if (variant == 0) bench::ceiling_in_place(f.data(), s.cells, n);
    else bench::ceiling_in_place_prefetch(f.data(), s.cells, n);
    long wrong = 0, same = 0;
    for (int q = 0; q < Q; ++q)
      for (long i = 0; i < n; ++i) {
        const T now = f[bench::ceiling_target(q) * s.cells + i];
        wrong += now != init[q * s.cells + i];
        same += now == init[bench::ceiling_target(q) * s.cells + i];
      }
    EXPECT_EQ(wrong, 0) << "variant " << variant;
    EXPECT_EQ(same, 0) << "variant " << variant;
    // the inverse pass puts every value back (the benchmark runs both on the kernel's
    // own populations between its iterations)
    if (variant == 0) bench::ceiling_in_place<T, true>(f.data(), s.cells, n);
    else bench::ceiling_in_place_prefetch<T, true>(f.data(), s.cells, n);
    long restored = 0;
    for (long i = 0; i < s.size(); ++i) restored += f[i] == init[i];
    EXPECT_EQ(restored, s.size()) << "variant " << variant;
  }
  // AA pattern: even pass E[t(q)](m) = O[q](m), odd pass F[t(q)](n + c_t(q)) = E[q](n + c_q);
  // for cells n whose neighbours are interior, F[t(q)](n + c_t(q)) = O[t^-1(q)](n + c_q).
  AlignedBuffer<T> f(s.size());
  std::copy(init.begin(), init.end(), f.data());
  bench::ceiling_aa_pattern(f.data(), s);
  long checked = 0, wrong = 0;
  for (int z = 1; z + 1 < s.nz; ++z)
    for (int y = 1; y + 1 < s.ny; ++y)
      for (int x = 1; x + 1 < s.nx; ++x) {
        const long c = s.idx(x, y, z);
        for (int q = 0; q < Q; ++q) {
          const int t = bench::ceiling_target(q), back = q == 0 ? Q - 1 : q - 1;
          const T now = f[t * s.cells + c + s.off(t)];
          wrong += now != init[back * s.cells + c + s.off(q)];
          wrong += now == init[t * s.cells + c + s.off(t)];
          ++checked;
        }
      }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(checked, long(Q) * (s.nx - 2) * (s.ny - 2) * (s.nz - 2));
  bench::ceiling_aa_pattern<T, true>(f.data(), s);
  long restored = 0;
  for (long i = 0; i < s.size(); ++i) restored += f[i] == init[i];
  EXPECT_EQ(restored, s.size());
}
}  // namespace
TEST(Ceiling, EveryPassMovesEveryArrayDouble) { check_ceilings_move_every_array<double>(); }
TEST(Ceiling, EveryPassMovesEveryArrayFloat) { check_ceilings_move_every_array<float>(); }
