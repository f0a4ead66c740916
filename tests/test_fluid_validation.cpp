// Pure-fluid validation, physics.md section 4: L1 Couette, L2 Poiseuille, L3 Taylor-Green.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/fluid.hpp"

using namespace lbdem;

namespace {

// Runs until the largest change of u over `chunk` steps falls below tol * umax.
template <class T>
void run_to_steady(Fluid<T>& fl, double tol, long max_steps, int chunk = 500) {
  Moments a, b;
  fl.moments(a, false);
  for (long t = 0; t < max_steps; t += chunk) {
    for (int k = 0; k < chunk; ++k) fl.step();
    fl.moments(b, false);
    double dmax = 0, umax = 1e-300;
    for (size_t i = 0; i < b.u[0].size(); ++i) {
      for (int d = 0; d < 3; ++d) dmax = std::fmax(dmax, std::fabs(b.u[d][i] - a.u[d][i]));
      umax = std::fmax(umax, std::fabs(b.u[0][i]));
    }
    if (dmax < tol * umax) return;
    std::swap(a, b);
  }
  FAIL() << "no steady state within " << max_steps << " steps";
}

struct CouetteResult { double profile_err, stress_err, wall_bottom_err, wall_top_err; };

CouetteResult couette(double tau, Scheme scheme) {
  const int ny = 16;
  const double U = 0.01;  // wall speed difference
  FluidParams p;
  p.nx = 4; p.ny = ny; p.nz = 2; p.tau = tau; p.scheme = scheme;
  p.u_bottom = {-U / 2, 0, 0}; p.u_top = {U / 2, 0, 0};
  const double gd = U / ny, nu = (tau - 0.5) / 3;
  auto exact = [&](int y) { return -U / 2 + gd * (y + 0.5); };  // walls at y = -1/2, ny - 1/2
  Fluid<double> fl(p);
  fl.initialise([&](int, int y, int) {
    CellState c;
    c.u[0] = exact(y);
    c.grad[3 * 1 + 0] = gd;  // du_x/dy
    return c;
  });
  run_to_steady(fl, 1e-14, 400000);
  Moments m;
  fl.moments(m);
  CouetteResult r{};
  for (int z = 0; z < p.nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < p.nx; ++x) {
        const size_t i = x + p.nx * (y + ny * z);
        r.profile_err = std::fmax(r.profile_err, std::fabs(m.u[0][i] - exact(y)) / (U / 2));
        r.stress_err = std::fmax(r.stress_err, std::fabs(m.sigma[3][i] / (nu * gd) - 1));
      }
  fl.take_wall_forces();
  const int n = 100;
  for (int k = 0; k < n; ++k) fl.step();
  const WallForceSum w = fl.take_wall_forces();
  const double area = p.nx * p.nz, sigma = nu * gd;  // rho0 = 1
  // Force of the fluid on the walls: +sigma A on the bottom, -sigma A on the top (in x).
  r.wall_bottom_err = std::fabs(w.bottom[0] / (n * area) / sigma - 1);
  r.wall_top_err = std::fabs(-w.top[0] / (n * area) / sigma - 1);
  return r;
}

}  // namespace

// L1: linear profile, sigma_xy from f_neq and the momentum-exchange wall force all
// equal rho nu gamma_dot to 1e-8 relative (physics.md 4, L1), tau in {0.6, 1, 1.5}.
class CouetteL1 : public ::testing::TestWithParam<double> {};
TEST_P(CouetteL1, ProfileStressAndWallForceExact) {
  for (Scheme sch : {Scheme::AA, Scheme::Pull}) {
    const CouetteResult r = couette(GetParam(), sch);
    EXPECT_LT(r.profile_err, 1e-8);
    EXPECT_LT(r.stress_err, 1e-8);
    EXPECT_LT(r.wall_bottom_err, 1e-8);
    EXPECT_LT(r.wall_top_err, 1e-8);
  }
}
INSTANTIATE_TEST_SUITE_P(Tau, CouetteL1, ::testing::Values(0.6, 1.0, 1.5));

namespace {
// Force-driven channel, stationary half-way walls: relative L2 error of u_x
// against u(y) = g/(2 nu) (y + 1/2)(H - y - 1/2).
double poiseuille_error(int H, double tau) {
  const double nu = (tau - 0.5) / 3, umax = 0.01;
  const double g = 8 * nu * umax / (H * H);
  FluidParams p;
  p.nx = 1; p.ny = H; p.nz = 1; p.tau = tau; p.force = {g, 0, 0};
  auto exact = [&](int y) { return g / (2 * nu) * (y + 0.5) * (H - y - 0.5); };
  Fluid<double> fl(p);
  fl.initialise([&](int, int y, int) {
    CellState c;
    c.u[0] = exact(y);
    c.grad[3 * 1 + 0] = g / (2 * nu) * (H - 2 * (y + 0.5));
    return c;
  });
  run_to_steady(fl, 1e-13, 2000000, 1000);
  Moments m;
  fl.moments(m, false);
  double num = 0, den = 0;
  for (int y = 0; y < H; ++y) {
    num += std::pow(m.u[0][y] - exact(y), 2);
    den += std::pow(exact(y), 2);
  }
  return std::sqrt(num / den);
}
}  // namespace

// L2: exact at tau = 1/2 + sqrt(3)/4 (1e-10); at tau = 1, H = 16 the relative L2
// error is 1.78e-3 (+-20 %) and second order in H (physics.md 4, L2).
TEST(PoiseuilleL2, ExactAtMagicTau) {
  EXPECT_LT(poiseuille_error(16, 0.5 + std::sqrt(3.0) / 4), 1e-10);
}
TEST(PoiseuilleL2, ErrorAtTau1AndSecondOrder) {
  const double e8 = poiseuille_error(8, 1.0), e16 = poiseuille_error(16, 1.0),
               e32 = poiseuille_error(32, 1.0);
  RecordProperty("err_H16", std::to_string(e16));
  EXPECT_NEAR(e16, 1.78e-3, 0.2 * 1.78e-3);
  const double order1 = std::log2(e8 / e16), order2 = std::log2(e16 / e32);
  EXPECT_NEAR(order1, 2.0, 0.15);
  EXPECT_NEAR(order2, 2.0, 0.15);
}

namespace {
// 2-D Taylor-Green vortex in the x-y plane of a periodic N x N x 1 box, diffusive
// scaling (U0 ~ 1/N, t ~ N^2). Returns the relative L2 velocity error at
// t = N^2/16 against u = u0(x, y) exp(-2 nu k^2 t).
template <class T>
double taylor_green_error(int N, double tau, Scheme scheme = Scheme::AA, Moments* out = nullptr) {
  const double nu = (tau - 0.5) / 3, k = 2 * std::numbers::pi / N, U0 = 0.02 * 32.0 / N;
  FluidParams p;
  p.nx = N; p.ny = N; p.nz = 1; p.tau = tau; p.walls = false; p.scheme = scheme;
  Fluid<T> fl(p);
  fl.initialise([&](int x, int y, int) {
    CellState c;
    const double sx = std::sin(k * x), cxk = std::cos(k * x), sy = std::sin(k * y), cyk = std::cos(k * y);
    c.u[0] = -U0 * cxk * sy;
    c.u[1] = U0 * sx * cyk;
    c.rho = 1 - 3 * U0 * U0 / 4 * (std::cos(2 * k * x) + std::cos(2 * k * y));
    c.grad[0] = U0 * k * sx * sy;       // du_x/dx
    c.grad[1] = U0 * k * cxk * cyk;     // du_y/dx
    c.grad[3] = -U0 * k * cxk * cyk;    // du_x/dy
    c.grad[4] = -U0 * k * sx * sy;      // du_y/dy
    return c;
  });
  const long steps = long(N) * N / 16;
  for (long t = 0; t < steps; ++t) fl.step();
  Moments m;
  fl.moments(m, false);
  if (out) *out = m;
  const double decay = std::exp(-2 * nu * k * k * steps);
  double num = 0, den = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      const double ux = -U0 * std::cos(k * x) * std::sin(k * y) * decay;
      const double uy = U0 * std::sin(k * x) * std::cos(k * y) * decay;
      const size_t i = x + N * y;
      num += std::pow(m.u[0][i] - ux, 2) + std::pow(m.u[1][i] - uy, 2);
      den += ux * ux + uy * uy;
    }
  return std::sqrt(num / den);
}
}  // namespace

// L3: decay exp(-2 nu k^2 t), observed order 2 +- 0.15 over N = 16, 32, 64,
// error < 1e-2 at N = 32, tau = 1 (physics.md 4, L3).
TEST(TaylorGreenL3, DecayRateAndSecondOrder) {
  const double e16 = taylor_green_error<double>(16, 1.0), e32 = taylor_green_error<double>(32, 1.0),
               e64 = taylor_green_error<double>(64, 1.0);
  EXPECT_LT(e32, 1e-2);
  // least-squares slope of log e against log N
  const double lx[3] = {std::log(16.0), std::log(32.0), std::log(64.0)};
  const double ly[3] = {std::log(e16), std::log(e32), std::log(e64)};
  const double mx = (lx[0] + lx[1] + lx[2]) / 3, my = (ly[0] + ly[1] + ly[2]) / 3;
  double sxy = 0, sxx = 0;
  for (int i = 0; i < 3; ++i) { sxy += (lx[i] - mx) * (ly[i] - my); sxx += (lx[i] - mx) * (lx[i] - mx); }
  const double order = -sxy / sxx;
  std::printf("Taylor-Green errors: N=16 %.3e, N=32 %.3e, N=64 %.3e, order %.3f\n", e16, e32, e64, order);
  EXPECT_NEAR(order, 2.0, 0.15);
}

// Float storage agrees with double to float precision: the difference of the two
// velocity fields is far below the discretisation error and of the order of
// eps_float * sqrt(steps) relative to U0 (eps_float = 6e-8; 64 steps -> ~5e-7).
TEST(Precision, FloatAgreesWithDouble) {
  Moments md, mf;
  taylor_green_error<double>(32, 0.8, Scheme::AA, &md);
  taylor_green_error<float>(32, 0.8, Scheme::AA, &mf);
  const double U0 = 0.02;
  double dmax = 0;
  for (size_t i = 0; i < md.u[0].size(); ++i)
    for (int d = 0; d < 2; ++d) dmax = std::fmax(dmax, std::fabs(md.u[d][i] - mf.u[d][i]));
  std::printf("max |u_float - u_double| / U0 = %.3e\n", dmax / U0);
  EXPECT_LT(dmax / U0, 2e-6);
}

// AA and pull implement the same update: their fields agree to round-off.
TEST(Schemes, AAAndPullAgree) {
  Moments ma, mp;
  taylor_green_error<double>(16, 0.7, Scheme::AA, &ma);
  taylor_green_error<double>(16, 0.7, Scheme::Pull, &mp);
  double dmax = 0;
  for (size_t i = 0; i < ma.u[0].size(); ++i)
    for (int d = 0; d < 2; ++d) dmax = std::fmax(dmax, std::fabs(ma.u[d][i] - mp.u[d][i]));
  EXPECT_LT(dmax, 1e-15);
}

// Fluid::initialise writes f = f_eq(rho, u) + f_neq(grad u); f_neq carries no mass
// and no momentum (sum_q w_q (c_qa c_qb - delta_ab / 3) = 0 and the odd moment
// vanishes by symmetry), so the moments right after it give back the field's rho
// and u at every cell, to round-off. nz = 37 spans several of the AA start's
// 16-plane blocks with a partial last one, so a plane placed at the wrong z shows.
// Moments read in place (moments_view) and the copy (moments) are the same numbers.
TEST(Initialise, MomentsGiveBackTheFieldInEveryPlane) {
  for (Scheme scheme : {Scheme::AA, Scheme::Pull}) {
    FluidParams p;
    p.nx = 12; p.ny = 6; p.nz = 37; p.tau = 0.8; p.scheme = scheme;
    p.u_bottom = {-0.01, 0, 0}; p.u_top = {0.01, 0, 0};
    Fluid<double> fl(p);
    auto rho_of = [](int x, int y, int z) { return 1.0 + 0.01 * std::sin(0.5 * x + 1.3 * y + 0.21 * z); };
    auto u_of = [](int x, int y, int z, int d) { return 0.01 * std::cos(0.7 * x + 0.4 * y * (d + 1) + 0.17 * z + d); };
    fl.initialise([&](int x, int y, int z) {
      CellState c;
      c.rho = rho_of(x, y, z);
      for (int d = 0; d < 3; ++d) c.u[d] = u_of(x, y, z, d);
      c.grad = {0, 1e-3, 0, 2e-4, 0, 0, 0, 0, -1e-4};
      return c;
    });
    Moments m;
    fl.moments(m, true);
    double err = 0;
    for (int z = 0; z < p.nz; ++z)
      for (int y = 0; y < p.ny; ++y)
        for (int x = 0; x < p.nx; ++x) {
          const long i = x + long(p.nx) * (y + long(p.ny) * z);
          err = std::fmax(err, std::fabs(m.rho[i] - rho_of(x, y, z)));
          for (int d = 0; d < 3; ++d) err = std::fmax(err, std::fabs(m.u[d][i] - u_of(x, y, z, d)));
        }
    EXPECT_LT(err, 1e-14) << (scheme == Scheme::AA ? "AA" : "pull");
    const MomentsView v = fl.moments_view(true);
    for (long i = 0; i < long(m.rho.size()); ++i) {
      ASSERT_EQ(v.rho[i], m.rho[i]);
      for (int d = 0; d < 3; ++d) ASSERT_EQ(v.u[d][i], m.u[d][i]);
      for (int k = 0; k < 6; ++k) ASSERT_EQ(v.sigma[k][i], m.sigma[k][i]);
    }
  }
}
