// Particles in fluid (physics.md 4): L4 drag of a fixed sphere in a simple cubic
// array, L5 torque on a rotating sphere in the same array, momentum balance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <cstdio>

#include "core/coupling.hpp"
#include "core/drag_array.hpp"

using namespace lbdem;


TEST(CouplingL4, SphereDragInSimpleCubicArray) {
  const double Kref = sangani_acrivos_K(0.5);
  EXPECT_NEAR(Kref, 2.84202, 1e-5);  // the series reproduces physics.md's value
  const ArrayResult r = sphere_in_array(32, 8.0, 1.0, false);
  std::printf("L4: K = %.5f (Sangani-Acrivos %.5f), rel. error %.3f; force balance %.6f\n", r.K,
              Kref, r.K / Kref - 1, r.force_balance);
  // Steady state: the drag balances the body force on the fluid cells (momentum balance).
  EXPECT_NEAR(r.force_balance, 1.0, 1e-3);
  EXPECT_NEAR(r.K / Kref, 1.0, 0.10);  // gate 10 % (physics.md 4, L4)
}

TEST(CouplingL5, RotatingSphereTorque) {
  const double phi = M_PI / 6 * 0.125;  // chi = 0.5
  const double ref = 1 / (1 - phi - 1.95708 * std::pow(phi, 10.0 / 3));
  EXPECT_NEAR(ref, 1.07029, 1e-4);
  const ArrayResult r = sphere_in_array(32, 8.0, 1.0, true);
  std::printf("L5: T/(8 pi eta a^3 Omega) = %.5f (Hofmann et al. %.5f), rel. error %.3f\n",
              r.torque_ratio, ref, r.torque_ratio / ref - 1);
  EXPECT_NEAR(r.torque_ratio / ref, 1.0, 0.10);  // gate 10 %
}

namespace {
// The populations of the interior cells, q by q and row by row (after download).
// Ghost and padding slots hold scratch that may depend on the thread partition
// and timing (summary.json's state_checksum leaves them out too): with
// RowLayout::Tight a row's padding cell reads its neighbour rows' ghosts while
// they are written. Runs that must agree bit for bit are compared on these.
template <class T>
void append_interior(std::vector<double>& out, Fluid<T>& fl) {
  const Shape s = fl.shape();
  for (int q = 0; q < d3q15::Q; ++q)
    for (int z = 0; z < s.nz; ++z)
      for (int y = 0; y < s.ny; ++y) {
        const T* row = fl.populations() + q * s.cells + s.idx(0, y, z);
        out.insert(out.end(), row, row + s.nx);
      }
}
}  // namespace

namespace {
Eigen::Vector3d fluid_momentum(Fluid<double>& fl, const std::vector<int>& owner) {
  Moments m;
  fl.moments(m, false);
  Eigen::Vector3d P(0, 0, 0);
  for (size_t i = 0; i < m.rho.size(); ++i)
    if (owner[i] < 0) P += m.rho[i] * Eigen::Vector3d(m.u[0][i], m.u[1][i], m.u[2][i]);
  return P;
}
}  // namespace

// Closed periodic box, free particles, no body force: momentum leaves the fluid
// only through links and cover/uncover, and the particles receive it, averaged
// over two steps. So P_fluid + P_particles + F_last/2 is conserved to round-off
// (the two-step average telescopes) with the classic exchange; the Galilean-
// invariant form adds its mass-flux term -6 w rho0 (c.u_b) u_b per link, O(u_b^2).
double momentum_drift(bool galilean, double* scale_out,
                      ParticleCoupling<double>::Refill refill = ParticleCoupling<double>::Refill::Equilibrium) {
  FluidParams fp;
  fp.nx = 28; fp.ny = 24; fp.nz = 20; fp.tau = 0.8; fp.walls = false;
  Fluid<double> fl(fp);
  fl.initialise([](int x, int y, int z) {
    CellState c;
    c.u = {1e-3 * std::sin(0.3 * y), 5e-4 * std::cos(0.2 * z + x), 0.0};
    return c;
  });
  Particles p;
  p.add({8, 9, 10}, Eigen::Quaterniond::Identity(), 4, 4, 1.2);
  p.add({20, 15, 9}, Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 1, 0).normalized())),
        6, 2.5, 1.5);
  // straddles the x, y and z periodic boundaries (ghost layers and post-pass links)
  p.add({0.7, 23.6, 19.4}, Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())), 3.5, 2.5, 1.3);
  p.vx[0] = 2e-3; p.vy[1] = -1.5e-3; p.wz[1] = 1e-4; p.vz[2] = -1e-3; p.vx[2] = 1.2e-3;
  ParticleCoupling<double> c(fl, p, 8, galilean);
  c.set_refill(refill);
  auto particle_momentum = [&] {
    Eigen::Vector3d P(0, 0, 0);
    for (size_t i = 0; i < p.size(); ++i) P += p.mass[i] * p.velocity(i);
    return P;
  };
  // Reference after two steps (map built): invariant I = P_f + P_p + F_last/2.
  c.step();
  c.step();
  auto last_force = [&] {
    Eigen::Vector3d F(0, 0, 0);
    for (size_t i = 0; i < p.size(); ++i)
      F += Eigen::Vector3d(c.last_force()[3 * i], c.last_force()[3 * i + 1], c.last_force()[3 * i + 2]);
    return F;
  };
  const Eigen::Vector3d I0 = fluid_momentum(fl, c.owner()) + particle_momentum() + 0.5 * last_force();
  for (int t = 0; t < 400; ++t) c.step();
  const Eigen::Vector3d I1 = fluid_momentum(fl, c.owner()) + particle_momentum() + 0.5 * last_force();
  *scale_out = particle_momentum().norm();
  return (I1 - I0).norm();
}

TEST(CouplingMomentum, ClosedPeriodicBoxConservesMomentum) {
  double scale;
  const double classic = momentum_drift(false, &scale);
  std::printf("momentum invariant change: classic exchange %.3e (particle momentum %.3e)\n", classic, scale);
  EXPECT_LT(classic, 1e-11);  // round-off on sums of ~1e4 terms of size ~1e-3
  // The extrapolated refill adds the neighbours' mean non-equilibrium part, which
  // carries no mass and no momentum: the balance stays exact.
  const double ex = momentum_drift(false, &scale, ParticleCoupling<double>::Refill::Extrapolated);
  std::printf("momentum invariant change: classic exchange, extrapolated refill %.3e\n", ex);
  EXPECT_LT(ex, 1e-11);
  const double gi = momentum_drift(true, &scale);
  std::printf("momentum invariant change: Galilean-invariant exchange %.3e\n", gi);
  // O(u_b^2) per link over 400 steps: bounded well below the particle momentum.
  EXPECT_LT(gi, 0.05 * scale);
}

// J2 (physics.md 4): a free neutrally buoyant sphere at the centre of a Couette
// channel spins at gamma_dot/2 (about -z for u_x = gamma_dot (y - h)) within 2 %
// and stays on the centre plane.
TEST(CouplingJ2, FreeSphereSpinsAtHalfShearRate) {
  const int H = 40;
  const double gd = 2e-4;
  Fluid<double> fl(couette_params(40, H, 32, 1.0, gd));
  fl.initialise([&](int, int y, int) { return couette_state(y, H, gd); });
  Particles p;
  p.add({20, H / 2.0, 16}, Eigen::Quaterniond::Identity(), 6, 6, 1.0);
  ParticleCoupling<double> c(fl, p);
  for (int t = 0; t < 6000; ++t) c.step();
  const double spin = -p.wz[0] / (gd / 2);
  std::printf("J2: Omega_z / (-gamma_dot/2) = %.5f, y drift %.2e cells\n", spin, p.y[0] - H / 2.0);
  EXPECT_NEAR(spin, 1.0, 0.02);
  EXPECT_LT(std::fabs(p.y[0] - H / 2.0), 1e-6);
  EXPECT_LT(std::hypot(p.wx[0], p.wy[0]), 1e-3 * std::fabs(p.wz[0]));
}

#include "tests/jeffery_channel.hpp"

// J1 (physics.md 4): a free alpha = 0.4 spheroid (r1 = 5, r2 = 2 cells) at the
// channel centre, Re_p = gamma_dot r1^2 / nu = 0.09, started in the shear plane,
// rotates with the Jeffery period T gamma_dot = 18.2212 within 5 %.
// (Measured: -2.7 % here; +0.4 % at r1 = 8 in a 48 x 48 x 32 channel.)
TEST(CouplingJ1, FreeSpheroidJefferyPeriod) {
  const double T = jeffery_channel_period(5.0, 2.0, 32, 32, 24, 6e-4);
  std::printf("J1: T gamma_dot = %.4f (Jeffery 18.2212), rel. error %.4f\n", T, T / 18.2212 - 1);
  EXPECT_NEAR(T / 18.2212, 1.0, 0.05);
}

namespace {
// Resistance F / u_mean of a fixed alpha = 0.4 spheroid (r1, 0.4 r1) in a periodic
// L^3 box, flow along x; broadside = symmetry axis along the flow.
double spheroid_resistance(double r1, int L, bool broadside) {
  FluidParams fp;
  fp.nx = fp.ny = fp.nz = L; fp.tau = 1.0; fp.walls = false; fp.force = {2e-6, 0, 0};
  Fluid<double> fl(fp);
  fl.initialise([](int, int, int) { return CellState{}; });
  Particles p;
  const Eigen::Quaterniond q = broadside
      ? Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()))
      : Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()));
  p.add({L / 2.0, L / 2.0, L / 2.0}, q, r1, 0.4 * r1, 1.0, Motion::Fixed);
  ParticleCoupling<double> c(fl, p);
  double last = 0;
  for (int t = 0; t < 60000; t += 2) {
    c.step(); c.step();
    if (t > 2000 && t % 500 == 0) {
      if (std::fabs(p.fx[0] - last) < 1e-5 * std::fabs(p.fx[0])) break;
      last = p.fx[0];
    }
  }
  Moments m;
  fl.moments(m, false);
  double us = 0;
  for (size_t i = 0; i < m.u[0].size(); ++i)
    if (c.owner()[i] < 0) us += m.u[0][i];
  return p.fx[0] / (us / double(L) / L / L);
}
}  // namespace

// L6 (physics.md 4): broadside/edgewise drag ratio of an alpha = 0.4 spheroid is
// 1.1864 in unbounded Stokes flow (gate 3 %). The periodic box is removed to first
// order with Hasimoto's (1959) correction, which for any body reads
// 1/R_inf = 1/R(L) + 2.837 / (6 pi eta L) (the point-force image sum; sphere form
// F = 6 pi eta a U / (1 - 1.7601 phi^(1/3))).
TEST(CouplingL6, SpheroidBroadsideEdgewiseDragRatio) {
  const int L = 32;
  const double r1 = 6, eta = 1.0 / 6, corr = 2.837 / (6 * M_PI * eta * L);
  const double b = 1 / (1 / spheroid_resistance(r1, L, true) + corr);
  const double e = 1 / (1 / spheroid_resistance(r1, L, false) + corr);
  std::printf("L6: broadside/edgewise = %.4f (Stokes 1.1864), rel. error %.4f\n", b / e, b / e / 1.1864 - 1);
  EXPECT_NEAR(b / e / 1.1864, 1.0, 0.03);
}

#include <omp.h>
#include <cstring>

// Reproducibility with particles: the same bits at 1 and 2 threads. Which pass
// applies a link depends on the thread partition, the link rule and the sums do not.
TEST(CouplingThreads, SameBitsAtOneAndTwoThreads) {
  auto run = [](int threads, std::vector<double>& state) {
    omp_set_num_threads(threads);
    FluidParams fp;
    fp.nx = 36; fp.ny = 30; fp.nz = 28; fp.tau = 0.9;
    fp.u_bottom = {-0.004, 0, 0}; fp.u_top = {0.004, 0, 0};
    Fluid<double> fl(fp);
    fl.initialise([&](int, int y, int) {
      CellState c;
      c.u[0] = 0.008 * ((y + 0.5) / 30 - 0.5);
      return c;
    });
    Particles p;
    p.add({10, 12, 9}, Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 0, 1).normalized())), 6, 2.4, 1.2);
    p.add({26, 18, 20}, Eigen::Quaterniond::Identity(), 5, 5, 1.2);
    p.add({18, 15, 27}, Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitY())), 4, 6, 1.2);
    p.add({35.4, 14, 0.6}, Eigen::Quaterniond::Identity(), 4, 3, 1.2);  // across x and z boundaries
    p.add({18, 22, 14}, Eigen::Quaterniond::Identity(), 4, 4, 1.2);     // near the thread split
    ParticleCoupling<double> c(fl, p);
    for (int t = 0; t < 300; ++t) c.step();
    Moments m;
    fl.moments(m, false);
    state = m.u[0];
    state.insert(state.end(), m.rho.begin(), m.rho.end());
    for (size_t i = 0; i < p.size(); ++i)
      state.insert(state.end(), {p.x[i], p.y[i], p.z[i], p.qw[i], p.qx[i], p.qy[i], p.qz[i], p.fx[i], p.tz[i]});
  };
  std::vector<double> a, b;
  run(1, a);
  run(2, b);
  omp_set_num_threads(omp_get_num_procs());
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

// Fast path (issue 3/6): after a map only rows within one row of a cell whose
// owner changed get new boundary entries; the others keep theirs. Moving,
// rotating particles that cross the periodic boundaries must give the same bits
// as rebuilding every row at every map. The rebuilt rows are copied into their
// places (room kept per row) except when one outgrows its room, so the same bits
// also show that where a row lies changes no sum.
TEST(CouplingFastPath, IncrementalLinksChangeNoBit) {
  long stale = 0;  // covered flags (updated per changed cell) that disagree with the owner map
  long relayouts[2] = {0, 0}, maps[2] = {0, 0};
  auto run = [&](bool incremental, long& rebuilt, long& rows) {
    FluidParams fp;
    fp.nx = 40; fp.ny = 30; fp.nz = 24; fp.tau = 0.8; fp.walls = false;
    Fluid<double> fl(fp);
    fl.initialise([](int x, int y, int z) {
      CellState c;
      c.u = {1e-3 * std::sin(0.3 * y), 5e-4 * std::cos(0.2 * z + x), 0.0};
      return c;
    });
    Particles p;
    p.add({5, 14, 11}, Eigen::Quaterniond::Identity(), 6, 6, 1.2);
    p.add({31, 1.5, 12}, Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 1, 0).normalized())),
          7, 3, 1.5);
    p.vx[0] = -2e-2; p.vz[0] = 1e-2; p.vy[1] = -1.5e-2; p.wz[1] = 2e-3;  // fast: many owner changes
    ParticleCoupling<double> c(fl, p);
    c.set_incremental_links(incremental);
    rebuilt = 0;
    rows = 0;
    for (int t = 0; t < 200; ++t) {
      c.step();  // maps on every even step (the default schedule)
      if (t > 2 && t % 2 == 0) { rebuilt += c.rows_rebuilt(); rows += long(fp.ny) * fp.nz; }
      const Shape& sh = fl.shape();
      for (long m = 0; m < sh.interior(); ++m)
        stale += c.covered()[std::size_t(sh.nxv) * (m / sh.nx) + m % sh.nx] != (c.owner()[m] >= 0);
    }
    relayouts[incremental] = c.relayouts();
    maps[incremental] = c.remaps();
    fl.download();  // offload builds: the populations live on the device
    std::vector<double> state;
    append_interior(state, fl);
    for (std::size_t i = 0; i < p.size(); ++i)
      state.insert(state.end(), {p.x[i], p.y[i], p.z[i], p.qw[i], p.qx[i], p.fx[i], p.fy[i], p.tz[i]});
    return state;
  };
  long ra = 0, rb = 0, rows = 0;
  const std::vector<double> a = run(true, ra, rows), b = run(false, rb, rows);
  ASSERT_EQ(a.size(), b.size());
  long differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];  // NaN-free: != is exact
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(stale, 0);
  EXPECT_EQ(rb, rows);         // the general path rebuilds every row
  EXPECT_LT(ra, rows / 2);     // the fast path is exercised: far fewer rows
  EXPECT_GT(ra, 0);
  EXPECT_EQ(relayouts[0], maps[0]);      // the general path lays every row out at every map
  EXPECT_LT(relayouts[1], maps[1] / 2);  // the fast path mostly copies rows into their places
}

// Fast path (issue 3): the patched rows hold exactly the entries a fresh build
// makes. After every map, the incremental run (rows near a changed cell patched,
// only their cells near it made afresh) and the general run (every row built
// afresh) have the same set of boundary entries (row, cell, particle, link
// directions), and the patched rows still form valid slots (each slot's entries
// in one run in x order with the first flagged, one slot per particle per row, no
// empty slot). Fast, rotating particles that cross the periodic boundaries change
// many cells at every map; one starts beside another, so some cells link into two.
TEST(CouplingFastPath, PatchedRowsHoldTheFreshEntries) {
  auto make = [](Fluid<double>& fl, Particles& p) {
    fl.initialise([](int, int, int) { return CellState{}; });
    p.add({5, 14, 11}, Eigen::Quaterniond::Identity(), 6, 6, 1.2);
    p.add({18.5, 14, 11}, Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0, 0, 1))), 6, 3, 1.2);
    p.add({31, 1.5, 12}, Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 1, 0).normalized())),
          7, 3, 1.5);
    p.vx[0] = -2e-2; p.vz[0] = 1e-2; p.vy[1] = 1e-2; p.wx[1] = 3e-3; p.vy[2] = -1.5e-2; p.wz[2] = 2e-3;
  };
  FluidParams fp;
  fp.nx = 40; fp.ny = 30; fp.nz = 24; fp.tau = 0.8; fp.walls = false;
  Fluid<double> fa(fp), fb(fp);
  Particles pa, pb;
  make(fa, pa);
  make(fb, pb);
  ParticleCoupling<double> a(fa, pa), b(fb, pb);
  a.set_incremental_links(true);
  b.set_incremental_links(false);
  long maps = 0, patched = 0, differ = 0, bad = 0;
  for (int t = 0; t < 120; ++t) {
    a.step();
    b.step();
    if (t % 2) continue;  // maps on even steps
    ++maps;
    if (t > 0) patched += a.rows_rebuilt();
    differ += a.entry_records() != b.entry_records();
    bad += !a.slots_consistent();
  }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(bad, 0);
  EXPECT_TRUE(b.slots_consistent());
  EXPECT_GT(patched, 0);                                      // rows were patched
  EXPECT_LT(patched, (maps - 1) * long(fp.ny) * fp.nz / 2);  // and far fewer than all
  EXPECT_GT(a.boundary_entries(), 0);
}

// Mapping (issue 3): the row-interval kernel gives the same owner map as the
// per-cell reference gather, bit for bit, for overlapping spheroids of several
// shapes and orientations that cross the periodic boundaries (x, z, and y without
// walls) and touch the walls. The row kernel takes a whole cell inside either end
// of each interval as inside without a test: a wrong margin would show here.
#include <random>
#include "core/particle_mapper.hpp"
namespace {
// count spheroids at random positions in an nx x ny x nz box, random orientations,
// r1 in [rmin, rmin + rspan), r2 / r1 in [0.25, 1.75) (oblate, sphere-like, prolate)
void add_random_spheroids(Particles& p, std::mt19937& rng, int count, double rmin, double rspan, int nx, int ny,
                          int nz) {
  std::uniform_real_distribution<double> U(0, 1);
  for (int k = 0; k < count; ++k) {
    const double r1 = rmin + rspan * U(rng), r2 = r1 * (0.25 + 1.5 * U(rng));
    const Eigen::Vector3d axis = Eigen::Vector3d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
    p.add({nx * U(rng), ny * U(rng), nz * U(rng)}, Eigen::Quaterniond(Eigen::AngleAxisd(6.3 * U(rng), axis)),
          r1, r2, 1.0);
  }
}
}  // namespace
TEST(Mapping, RowIntervalsEqualPerCellGather) {
  std::mt19937 rng(11);
  for (bool periodic_y : {false, true}) {
    const int nx = 47, ny = 33, nz = 29;
    Particles p;
    add_random_spheroids(p, rng, 40, 2, 6, nx, ny, nz);
    p.add({0.0, 16.5, 28.9}, Eigen::Quaterniond::Identity(), 7.5, 7.5, 1.0);  // cell-centre ties: exact radii
    p.add({23.5, 0.5, 14.5}, Eigen::Quaterniond::Identity(), 4.0, 2.0, 1.0);
    // both candidate lists of the row kernel: exact per-row lists and bounding-sphere columns
    for (bool row_lists : {true, false}) {
      ParticleMapper m(nx, ny, nz, periodic_y);
      m.set_row_lists(row_lists);
      std::vector<int> a(std::size_t(nx) * ny * nz), b(a.size());
      m.map(p, a.data());
      m.map_reference(p, b.data());
      long covered = 0, mismatched = 0;
      for (std::size_t i = 0; i < a.size(); ++i) {
        covered += a[i] >= 0;
        mismatched += a[i] != b[i];
      }
      EXPECT_EQ(mismatched, 0) << "periodic_y " << periodic_y << " row_lists " << row_lists;
      EXPECT_GT(covered, long(a.size()) / 4);  // the scene is dense enough to mean something
    }
  }
}

#if !defined(LBDEM_OFFLOAD)
// Host remaps update the owner map in place (ParticleMapper::map_update): after
// each move of the particles the updated map equals a fresh full map, and the cells
// listed per row are exactly those whose owner changed, in ascending order.
TEST(Mapping, InPlaceUpdateEqualsFullMap) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> U(0, 1);
  for (bool periodic_y : {false, true}) {
    const int nx = 45, ny = 31, nz = 27;
    Particles p;
    add_random_spheroids(p, rng, 30, 2, 5, nx, ny, nz);
    ParticleMapper m(nx, ny, nz, periodic_y);
    const std::size_t cells = std::size_t(nx) * ny * nz;
    std::vector<int> full(cells), updated(cells), before(cells);
    m.map(p, updated.data());
    std::vector<std::vector<long>> changed(std::size_t(ny) * nz);
    long moves_changed = 0;
    for (int move = 0; move < 5; ++move) {
      before = updated;
      for (std::size_t i = 0; i < p.size(); ++i) {  // up to 0.6 cells and a small turn
        p.x[i] = std::fmod(p.x[i] + 0.6 * (U(rng) - 0.5) + nx, double(nx));
        p.z[i] = std::fmod(p.z[i] + 0.6 * (U(rng) - 0.5) + nz, double(nz));
        const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * U(rng), Eigen::Vector3d::UnitY())) *
                                     p.orientation(i);
        p.qw[i] = q.w(); p.qx[i] = q.x(); p.qy[i] = q.y(); p.qz[i] = q.z();
      }
      m.map(p, full.data());
      m.map_update(p, updated.data(), changed.data());
      long differ = 0, wrong_list = 0;
      for (std::size_t c = 0; c < cells; ++c) differ += full[c] != updated[c];
      for (long r = 0; r < long(ny) * nz; ++r) {
        std::vector<long> expect;
        for (long c = nx * r; c < nx * (r + 1); ++c)
          if (full[std::size_t(c)] != before[std::size_t(c)]) expect.push_back(c);
        wrong_list += changed[std::size_t(r)] != expect;
        moves_changed += long(expect.size());
      }
      EXPECT_EQ(differ, 0) << "periodic_y " << periodic_y << " move " << move;
      EXPECT_EQ(wrong_list, 0) << "periodic_y " << periodic_y << " move " << move;
    }
    EXPECT_GT(moves_changed, 100);  // the moves change the map enough to mean something
  }
}
#endif

// The row lists are made for the bodies grown by a skin and kept while no body
// point has moved farther (ParticleMapper::set_skin, a Verlet skin): E + B(s) lies
// inside (1 + s / r_min) E. Over many small moves (translations in all three
// directions, turns about random axes) the map from kept lists equals the
// per-cell gather over 3D bins (no lists) bit for bit at every move, and the lists
// were both kept and made again.
TEST(Mapping, SkinRowListsGiveTheSameMap) {
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> U(0, 1);
  for (bool periodic_y : {false, true}) {
    const int nx = 41, ny = 29, nz = 25;
    Particles p;
    add_random_spheroids(p, rng, 25, 2, 5, nx, ny, nz);
    ParticleMapper m(nx, ny, nz, periodic_y);
    m.set_skin(0.5);
    const std::size_t cells = std::size_t(nx) * ny * nz;
    std::vector<int> kept(cells), ref(cells);
    std::vector<std::vector<long>> changed(std::size_t(ny) * nz);
    m.map(p, kept.data());
    const int moves = 40;
    long differ = 0, covered = 0;
    for (int move = 0; move < moves; ++move) {
      for (std::size_t i = 0; i < p.size(); ++i) {  // up to 0.06 cells per axis and 0.02 rad
        p.x[i] = std::fmod(p.x[i] + 0.12 * (U(rng) - 0.5) + nx, double(nx));
        const double y = p.y[i] + 0.12 * (U(rng) - 0.5);
        p.y[i] = periodic_y ? std::fmod(y + ny, double(ny)) : std::min(ny - 1.0, std::max(1.0, y));
        p.z[i] = std::fmod(p.z[i] + 0.12 * (U(rng) - 0.5) + nz, double(nz));
        const Eigen::Vector3d axis = Eigen::Vector3d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
        const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.02 * U(rng), axis)) * p.orientation(i);
        p.qw[i] = q.w(); p.qx[i] = q.x(); p.qy[i] = q.y(); p.qz[i] = q.z();
      }
#if defined(LBDEM_OFFLOAD)
      m.map(p, kept.data());
#else
      m.map_update(p, kept.data(), changed.data());
#endif
      m.map_reference(p, ref.data());
      for (std::size_t c = 0; c < cells; ++c) {
        differ += kept[c] != ref[c];
        covered += ref[c] >= 0;
      }
    }
    EXPECT_EQ(differ, 0) << "periodic_y " << periodic_y;
    EXPECT_GT(covered, long(cells) * moves / 10);  // dense enough to mean something
    // kept for several moves (a body point moves up to ~0.2 cells per move), made again
    EXPECT_GT(m.list_builds(), 3);
    EXPECT_LT(m.list_builds(), moves / 2);
  }
}

// Boundary entry kernel (issue 3): the per-entry sums (force from Cs, D, Cd;
// torque and stresslet from Q and P, particle_bb.cpp) are exact rewrites of the
// per-link momentum exchange of bounce_link.hpp. Against the direct per-link
// evaluation F_i = (c_i - u_i) a - (c_j - u_i) b with u_i = U + W x r_i,
// r_i = x_f + c_i/2 - X, both exchange forms and every streaming layout agree to
// round-off (1e-13 of the largest term), and so do the bounced populations
// (1e-15 absolute on populations of order 1e-2: the kernel takes c_i . u_i as
// c_i . u0, equal in exact arithmetic).
#include "kernels/bounce_link.hpp"
#include "kernels/particle_bb.hpp"
TEST(BoundaryEntry, SumsEqualDirectPerLinkExchange) {
  using namespace d3q15;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  const Shape s = make_shape(12, 9, 8, 8);
  const int x = 5, y = 4, z = 3;
  const unsigned mask = (1u << 1) | (1u << 4) | (1u << 7) | (1u << 10) | (1u << 13) | (1u << 14) | kFirstInSlot;
  double X[3] = {8.2, 5.1, 3.7}, V[3], W[3];
  for (int k = 0; k < 3; ++k) { V[k] = 0.02 * U(rng); W[k] = 0.01 * U(rng); }
  const int bx = x, pid = 0, slot = 0;
  const unsigned short m16 = static_cast<unsigned short>(mask);
  const BoundaryView B{&bx, &m16, &pid, &slot};
  const RigidView R{&X[0], &X[1], &X[2], &V[0], &V[1], &V[2], &W[0], &W[1], &W[2]};
  for (Layout lay : {Layout::AAEven, Layout::AAOdd, Layout::Pull})
    for (bool galilean : {true, false}) {
      std::vector<double> f(s.size()), g;
      for (double& v : f) v = 0.01 * U(rng);
      g = f;
      double acc[kSlotWidth];
      apply_row_entries(f.data(), s, 1e300, lay, B, R, galilean, true, y, z, 0, 1, acc, acc + kForceWidth);
      double F[3] = {0, 0, 0}, Tq[3] = {0, 0, 0}, S[9] = {}, scale = 0;
      const long n = s.idx(x, y, z);
      for (int i = 1; i < Q; ++i) {
        if (!((mask >> i) & 1u)) continue;
        const double r[3] = {x + 0.5 + 0.5 * cx[i] - X[0], y + 0.5 + 0.5 * cy[i] - X[1], z + 0.5 + 0.5 * cz[i] - X[2]};
        const double ub[3] = {V[0] + W[1] * r[2] - W[2] * r[1], V[1] + W[2] * r[0] - W[0] * r[2],
                              V[2] + W[0] * r[1] - W[1] * r[0]};
        long out, in;
        link_positions(lay, s.cells, n, i, s.off(i), out, in);
        double Fi[3];
        bounce_link(g.data(), out, in, i, ub[0], ub[1], ub[2], Fi[0], Fi[1], Fi[2], galilean);
        for (int u = 0; u < 3; ++u) {
          F[u] += Fi[u];
          scale = std::max(scale, std::abs(Fi[u]));
          for (int v = 0; v < 3; ++v) S[3 * u + v] += r[u] * Fi[v];
        }
        Tq[0] += r[1] * Fi[2] - r[2] * Fi[1];
        Tq[1] += r[2] * Fi[0] - r[0] * Fi[2];
        Tq[2] += r[0] * Fi[1] - r[1] * Fi[0];
      }
      const double tol = 1e-13 * scale * 10;  // lever arms up to ~4 cells
      for (int u = 0; u < 3; ++u) {
        EXPECT_NEAR(acc[u], F[u], tol) << "force " << u;
        EXPECT_NEAR(acc[3 + u], Tq[u], tol) << "torque " << u;
      }
      for (int k = 0; k < 9; ++k) EXPECT_NEAR(acc[6 + k], S[k], tol) << "stresslet " << k;
      long differ = 0;
      for (std::size_t k = 0; k < f.size(); ++k) differ += std::abs(f[k] - g[k]) > 1e-15;
      EXPECT_EQ(differ, 0);
      EXPECT_GT(scale, 1e-4);  // the links carry momentum: the comparison is not of zeros
    }
}

// A slot of several entries (one particle, one row) is summed in one run with the
// lever arm and surface velocity taken along x from the slot's first cell
// (particle_bb.cpp): its force, torque and stresslet equal the direct per-link sums
// (bounce_link.hpp) over all its entries, also when the slot wraps around the
// periodic x boundary (cells nx - 1 and 0) and when it is longer than half the
// box; a second particle's slot in the same row gets its own sums. The populations
// equal the direct bounce-back's, with each link through the x boundary's value
// also nx cells over (the periodic copies' source). Tolerance: round-off of ~20
// links with lever arms up to ~6 cells (1e-12 of the largest link force).
TEST(BoundaryEntry, SlotRunEqualsDirectPerLinkExchange) {
  using namespace d3q15;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  const Shape s = make_shape(12, 9, 8, 8);
  const int y = 4, z = 3;
  // entries: particle 0 at x = 10, 11, 0, 1 (wrapping), then particle 1 at x = 1, 8
  // (7 cells apart, longer than half the box, both within half a box of its centre)
  const int xs[6] = {10, 11, 0, 1, 1, 8}, pids[6] = {0, 0, 0, 0, 1, 1}, slots[6] = {0, 0, 0, 0, 1, 1};
  // A consistent geometry (entry cells fluid, link targets covered, each target
  // owned by one particle): particle 0 covers y = 5, x in {10, 11, 0, 1, 2};
  // particle 1 covers y = 3, x in 0..9 (z in 2..4 for both).
  auto owner = [](int x, int yy, int zz) {
    x = (x + 12) % 12;
    if (zz < 2 || zz > 4) return -1;
    if (yy == 5 && (x >= 10 || x <= 2)) return 0;
    if (yy == 3 && x <= 9) return 1;
    return -1;
  };
  unsigned short masks[6];
  for (int e = 0; e < 6; ++e) {
    unsigned m = 0;
    for (int i = 1; i < Q; ++i)
      if (owner(xs[e] + cx[i], y + cy[i], z + cz[i]) == pids[e]) m |= 1u << i;
    ASSERT_NE(m, 0u);
    masks[e] = static_cast<unsigned short>(m | ((e == 0 || e == 4) ? kFirstInSlot : 0u));
  }
  double V[6], W[6];
  const double px[2] = {0.3, 4.6}, py[2] = {6.2, 2.2}, pz[2] = {3.1, 3.4};
  for (int k = 0; k < 6; ++k) { V[k] = 0.02 * U(rng); W[k] = 0.01 * U(rng); }
  const double vx[2] = {V[0], V[1]}, vy[2] = {V[2], V[3]}, vz[2] = {V[4], V[5]};
  const double wx[2] = {W[0], W[1]}, wy[2] = {W[2], W[3]}, wz[2] = {W[4], W[5]};
  const BoundaryView B{xs, masks, pids, slots};
  const RigidView R{px, py, pz, vx, vy, vz, wx, wy, wz};
  for (Layout lay : {Layout::AAEven, Layout::AAOdd, Layout::Pull})
    for (bool galilean : {true, false}) {
      std::vector<double> f(s.size()), g;
      for (double& v : f) v = 0.01 * U(rng);
      g = f;
      double acc[2 * kSlotWidth];
      apply_row_entries(f.data(), s, 1e300, lay, B, R, galilean, true, y, z, 0, 6, acc, acc + 2 * kForceWidth);
      double F[2][3] = {}, Tq[2][3] = {}, S[2][9] = {}, scale = 0;
      int wrapped = 0;
      for (int e = 0; e < 6; ++e) {
        const int x = xs[e], q = pids[e];
        const long n = s.idx(x, y, z);
        double rx = x + 0.5 - px[q];
        rx = rx > 6 ? rx - 12 : (rx < -6 ? rx + 12 : rx);  // minimum image, nx = 12
        for (int i = 1; i < Q; ++i) {
          if (!((masks[e] >> i) & 1u)) continue;
          const double r[3] = {rx + 0.5 * cx[i], y + 0.5 + 0.5 * cy[i] - py[q], z + 0.5 + 0.5 * cz[i] - pz[q]};
          const double ub[3] = {vx[q] + wy[q] * r[2] - wz[q] * r[1], vy[q] + wz[q] * r[0] - wx[q] * r[2],
                                vz[q] + wx[q] * r[1] - wy[q] * r[0]};
          long out, in;
          link_positions(lay, s.cells, n, i, s.off(i), out, in);
          double Fi[3];
          bounce_link(g.data(), out, in, i, ub[0], ub[1], ub[2], Fi[0], Fi[1], Fi[2], galilean);
          // a link through the x-periodic boundary: b also nx cells over, where the
          // step's periodic copy (ghost fill or fold) takes it from (particle_bb.cpp)
          const int xt = x + cx[i];
          if (xt < 0 || xt >= s.nx) {
            g[in + (xt < 0 ? s.nx : -s.nx)] = g[in];
            ++wrapped;
          }
          for (int u = 0; u < 3; ++u) {
            F[q][u] += Fi[u];
            scale = std::max(scale, std::abs(Fi[u]));
            for (int v = 0; v < 3; ++v) S[q][3 * u + v] += r[u] * Fi[v];
          }
          Tq[q][0] += r[1] * Fi[2] - r[2] * Fi[1];
          Tq[q][1] += r[2] * Fi[0] - r[0] * Fi[2];
          Tq[q][2] += r[0] * Fi[1] - r[1] * Fi[0];
        }
      }
      const double tol = 1e-12 * scale;
      for (int q = 0; q < 2; ++q) {
        const double* a = acc + q * kForceWidth;
        const double* as = acc + 2 * kForceWidth + q * kStressWidth;
        for (int u = 0; u < 3; ++u) {
          EXPECT_NEAR(a[u], F[q][u], tol) << "force " << u << " slot " << q;
          EXPECT_NEAR(a[3 + u], Tq[q][u], tol) << "torque " << u << " slot " << q;
        }
        for (int k = 0; k < 9; ++k) EXPECT_NEAR(as[k], S[q][k], tol) << "stresslet " << k << " slot " << q;
      }
      long differ = 0;
      for (std::size_t k = 0; k < f.size(); ++k) differ += std::abs(f[k] - g[k]) > 1e-15;
      EXPECT_EQ(differ, 0);
      EXPECT_GT(scale, 1e-4);
      EXPECT_GT(wrapped, 0);  // links through the x boundary are exercised
    }
}

namespace {
// A sheared channel with two bodies (a tilted alpha = 0.4 spheroid, a sphere),
// float storage, 40 coupled steps with `configure` applied to the coupling: the
// particles' trajectories, forces and torques at every step, then every population
// of the interior cells (append_interior).
std::vector<double> fast_path_run(const std::function<void(ParticleCoupling<float>&)>& configure,
                                  long* post_entries = nullptr,
                                  const std::function<void(int)>& before_step = {}) {
  FluidParams fp;
  fp.nx = 40; fp.ny = 28; fp.nz = 20; fp.tau = 0.8;
  fp.u_bottom = {-0.01, 0, 0}; fp.u_top = {0.01, 0, 0};
  Fluid<float> fl(fp);
  fl.initialise([&](int, int y, int) {
    CellState c;
    c.u = {0.02 * ((y + 0.5) / fp.ny - 0.5), 0.0, 0.0};
    return c;
  });
  Particles p;
  p.add({12, 14, 10}, Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d(0, 1, 1).normalized())), 8, 3.2, 1.2);
  p.add({30, 8, 9}, Eigen::Quaterniond::Identity(), 6.5, 6.5, 1.2);
  ParticleCoupling<float> c(fl, p);
  configure(c);
  std::vector<double> traj;
  for (int t = 1; t <= 40; ++t) {
    if (before_step) before_step(t);
    c.step();
    for (std::size_t i = 0; i < p.size(); ++i)
      traj.insert(traj.end(), {p.x[i], p.y[i], p.qw[i], p.qz[i], p.fx[i], p.fy[i], p.tz[i], p.tx[i]});
  }
  fl.download();
  append_interior(traj, fl);
  if (post_entries) *post_entries = c.post_entries();
  return traj;
}

long count_differing(const std::vector<double>& a, const std::vector<double>& b) {
  long differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  return differ;
}
}  // namespace

// Rows next to another thread's rows: run in the sweep with the hand-off between
// neighbouring threads (FusedLinks::handoff) or in the pass after the step, the
// same bits (the hand-off only orders the entries that write into a neighbour's
// rows before or after its sweep of them, as within one thread), at 2, 3, 4 and 8
// threads (560 rows: chunks of 70 rows or more, the hand-off needs 2 (ny + 1) = 58),
// and the same bits as at 1 thread, also when the count changes between maps. With the hand-off only the periodic boundary
// planes' entries are left to the pass after the step (here none: the bodies stay
// clear of z = 0 and nz - 1), fewer than without it.
TEST(CouplingFastPath, ThreadHandoffChangesNoBit) {
  const int saved = exec::max_threads();
  exec::set_threads(1);
  const std::vector<double> one = fast_path_run([](ParticleCoupling<float>&) {});
  for (int threads : {2, 3, 4, 8}) {
    exec::set_threads(threads);
    long post_on = 0, post_off = 0;
    const std::vector<double> on = fast_path_run([](ParticleCoupling<float>& c) { c.set_thread_handoff(true); }, &post_on);
    const std::vector<double> off = fast_path_run([](ParticleCoupling<float>& c) { c.set_thread_handoff(false); }, &post_off);
    ASSERT_EQ(on.size(), off.size());
    EXPECT_EQ(count_differing(on, off), 0) << threads << " threads";
    EXPECT_EQ(count_differing(on, one), 0) << threads << " threads against 1";
    // host: the hand-off path is taken; offload builds have no fused rows (the
    // entries run as a pass after the kernel, one split for any thread count)
    if (exec::kRowFusion) EXPECT_LT(post_on, post_off) << threads << " threads";
    else EXPECT_EQ(post_on, post_off) << threads << " threads";
  }
  // The thread count changed between maps (odd steps, the map is at even ones): the
  // links are split afresh for the new count before the step, the same bits.
  exec::set_threads(2);
  const std::vector<double> changed = fast_path_run([](ParticleCoupling<float>&) {}, nullptr, [](int t) {
    if (t == 4) exec::set_threads(3);
    if (t == 8) exec::set_threads(8);
  });
  EXPECT_EQ(count_differing(changed, one), 0) << "thread count changed between maps";
  exec::set_threads(saved);
}

// Fast path (issue 6, solid cells not collided): the host fused steps skip lines
// whose cells are all covered and blend only lines with covered cells; covered
// cells keep their values either way, so the run has the same bits as with every
// line collided and blended (exact: the skipped work stores back what it loaded).
TEST(CouplingFastPath, SkippingSolidLinesChangesNoBit) {
  const std::vector<double> a = fast_path_run([](ParticleCoupling<float>& c) { c.set_skip_solid(true); });
  const std::vector<double> b = fast_path_run([](ParticleCoupling<float>& c) { c.set_skip_solid(false); });
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(count_differing(a, b), 0);
}

// The boundary entries read only populations they do not write (the outgoing
// f*_i on the fluid side; the bounced f_j goes to a slot that no entry reads in
// that step) and store, not add, their slot sums: running each row's entries
// twice (the in-cache timing of fastpath/entries_in_cache) must give the same
// bits as once. A failure means some entry reads what another one wrote.
TEST(CouplingFastPath, BoundaryEntriesRunTwiceChangeNoBit) {
  const std::vector<double> a = fast_path_run([](ParticleCoupling<float>&) {});
  const std::vector<double> b = fast_path_run([](ParticleCoupling<float>& c) { c.set_entry_passes(2); });
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(count_differing(a, b), 0);
}

// Fast path (issue 6, diagnostics on sampling steps only): summing the
// stresslet only for the steps a sample reads (t % k == 0 and the step before)
// changes no bit of the dynamics, and the sampled stresslets are the same bits
// as when every step sums them.
TEST(CouplingFastPath, StressletOnlyForSamplesChangesNoBit) {
  constexpr int k = 6;
  auto run = [](long every, std::vector<double>& sampled) {
    FluidParams fp;
    fp.nx = 36; fp.ny = 28; fp.nz = 20; fp.tau = 0.8;
    fp.u_bottom = {-0.01, 0, 0}; fp.u_top = {0.01, 0, 0};
    Fluid<double> fl(fp);
    fl.initialise([&](int, int y, int) {
      CellState c;
      c.u = {0.02 * ((y + 0.5) / fp.ny - 0.5), 0.0, 0.0};
      return c;
    });
    Particles p;
    p.add({10, 14, 10}, Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d(0, 1, 1).normalized())), 6, 2.4, 1.2);
    p.add({27, 8, 9}, Eigen::Quaterniond::Identity(), 4.5, 4.5, 1.2);
    ParticleCoupling<double> c(fl, p);
    c.set_stresslet_interval(every);
    std::vector<double> traj;
    for (int t = 1; t <= 60; ++t) {
      c.step();
      for (std::size_t i = 0; i < p.size(); ++i)
        traj.insert(traj.end(), {p.x[i], p.y[i], p.qw[i], p.qz[i], p.fx[i], p.fy[i], p.tz[i], p.tx[i]});
      if (t % k == 0)
        for (std::size_t i = 0; i < p.size(); ++i) sampled.insert(sampled.end(), p.stresslet[i].begin(), p.stresslet[i].end());
    }
    fl.download();
    append_interior(traj, fl);
    return traj;
  };
  std::vector<double> sa, sb;
  const std::vector<double> a = run(1, sa), b = run(k, sb);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(sa.size(), sb.size());
  long differ = 0, sdiffer = 0;
  double smax = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
  for (std::size_t i = 0; i < sa.size(); ++i) { sdiffer += sa[i] != sb[i]; smax = std::max(smax, std::abs(sa[i])); }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(sdiffer, 0);
  EXPECT_GT(smax, 1e-6);  // the sheared particles carry a stresslet
}

// The per-particle reduction (kernel, through the kernel-side copies that offload
// builds keep on the device): particle i's sum is its slots, found through its
// order list (slots are stored in row order; force and torque, stresslet in two
// arrays), added in list order, the same bits
// as that serial sum (deterministic, any thread count, any device); entries past
// `width` are zero.
TEST(ReduceSlots, SumsEachParticlesSlotsInListOrder) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  const int n = 37;
  std::vector<long> start(n + 1, 0);
  for (int i = 0; i < n; ++i) start[i + 1] = start[i] + long(rng() % 60);  // some particles have none
  const long nslots = start[n];
  std::vector<int> order(nslots);
  for (long k = 0; k < nslots; ++k) order[k] = int(k);
  std::shuffle(order.begin(), order.end(), rng);  // slots of a particle scattered over the buffer
  std::vector<double> acc(std::size_t(kForceWidth) * nslots), acc_s(std::size_t(kStressWidth) * nslots);
  for (double& a : acc) a = U(rng) * std::pow(10.0, 6 * U(rng));  // mixed magnitudes: order matters
  for (double& a : acc_s) a = U(rng) * std::pow(10.0, 6 * U(rng));
  DeviceArray<long> ks;
  DeviceArray<int> kr;
  DeviceArray<double> ka, kas, ko;
  for (int width : {6, kSlotWidth}) {
    std::vector<double> out(std::size_t(kSlotWidth) * n, -1.0);
    const SlotLists L{ks.upload(start), kr.upload(order), ka.upload(acc), kas.upload(acc_s)};
    reduce_slots(L, n, width, ko.kernel_ptr(out));
    ko.download(out);
    long differ = 0;
    for (int i = 0; i < n; ++i)
      for (int w = 0; w < kSlotWidth; ++w) {
        double s = 0;
        if (w < width)
          for (long k = start[i]; k < start[i + 1]; ++k)
            s += w < kForceWidth ? acc[std::size_t(kForceWidth) * order[k] + w]
                                 : acc_s[std::size_t(kStressWidth) * order[k] + w - kForceWidth];
        differ += out[std::size_t(kSlotWidth) * i + w] != s;
      }
    EXPECT_EQ(differ, 0) << "width " << width;
  }
}
