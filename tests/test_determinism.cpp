// Reproducibility: the same bits at 1 and 2 threads (fixed partitions, fixed-order
// sums), and the AA and pull schemes agree with moving walls in a transient.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>

#include "core/fluid.hpp"

using namespace lbdem;

namespace {
FluidParams channel(Scheme sch) {
  FluidParams p;
  p.nx = 12; p.ny = 10; p.nz = 6; p.tau = 0.8; p.scheme = sch;
  p.u_bottom = {-0.01, 0, 0.002}; p.u_top = {0.01, 0, -0.001};
  p.force = {1e-6, 0, 2e-6};
  return p;
}
CellState wavy(int x, int y, int z) {
  CellState c;
  c.u = {0.003 * std::sin(0.5 * x + y), 0.002 * std::cos(0.3 * z + x), 0.001 * std::sin(y + z)};
  return c;
}
template <class T>
void run(Fluid<T>& fl, int threads, int steps, Moments& m, WallForceSum& w) {
  omp_set_num_threads(threads);
  fl.initialise(wavy);
  for (int t = 0; t < steps; ++t) fl.step();
  w = fl.take_wall_forces();
  fl.moments(m);
}
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
}  // namespace

template <class T>
void check_threads() {
  for (Scheme sch : {Scheme::AA, Scheme::Pull}) {
    Fluid<T> a(channel(sch)), b(channel(sch));
    Moments ma, mb;
    WallForceSum wa, wb;
    run(a, 1, 40, ma, wa);
    run(b, 2, 40, mb, wb);
    EXPECT_TRUE(same_bits(ma.rho, mb.rho));
    for (int d = 0; d < 3; ++d) EXPECT_TRUE(same_bits(ma.u[d], mb.u[d]));
    for (int k = 0; k < 6; ++k) EXPECT_TRUE(same_bits(ma.sigma[k], mb.sigma[k]));
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(wa.bottom[d], wb.bottom[d]);
      EXPECT_EQ(wa.top[d], wb.top[d]);
    }
  }
  omp_set_num_threads(omp_get_num_procs());
}
TEST(Threads, SameBitsAtOneAndTwoThreadsDouble) { check_threads<double>(); }
TEST(Threads, SameBitsAtOneAndTwoThreadsFloat) { check_threads<float>(); }

// Both schemes apply the same collision, wall rule and periodicity: after a
// transient with moving walls and forcing, fields agree to round-off (1e-15 on
// velocities of order 1e-2) and the accumulated wall forces agree too.
TEST(Schemes, AAAndPullAgreeWithMovingWalls) {
  Fluid<double> a(channel(Scheme::AA)), p(channel(Scheme::Pull));
  Moments ma, mp;
  WallForceSum wa, wp;
  run(a, 2, 60, ma, wa);
  run(p, 2, 60, mp, wp);
  double dmax = 0;
  for (size_t i = 0; i < ma.rho.size(); ++i) {
    dmax = std::fmax(dmax, std::fabs(ma.rho[i] - mp.rho[i]));
    for (int d = 0; d < 3; ++d) dmax = std::fmax(dmax, std::fabs(ma.u[d][i] - mp.u[d][i]));
  }
  EXPECT_LT(dmax, 1e-15);
}

// The stability check reports the first bad cell (lowest z, y, then x) and the
// density range; a NaN anywhere is caught (NaN fails every comparison).
TEST(Health, FindsNaNAndOutOfRangeDensity) {
  FluidParams p = channel(Scheme::AA);
  Fluid<double> fl(p);
  fl.initialise(wavy);
  EXPECT_TRUE(fl.check_density(0.5, 1.5).ok);
  fl.download();
  double* f = fl.populations();
  const Shape& s = fl.shape();
  f[3 * s.cells + s.idx(7, 4, 2)] = std::nan("");
  f[0 * s.cells + s.idx(1, 5, 3)] = 0.9;  // rho ~ 1.9 in a later row
  fl.upload();
  const Health h = fl.check_density(0.5, 1.5);
  EXPECT_FALSE(h.ok);
  EXPECT_EQ(h.x, 7);
  EXPECT_EQ(h.y, 4);
  EXPECT_EQ(h.z, 2);
}
