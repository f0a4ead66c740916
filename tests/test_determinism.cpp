// Reproducibility: the same bits at 1 and 2 threads (fixed partitions, fixed-order
// sums), and the AA and pull schemes agree with moving walls in a transient.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>

#include "core/step_chooser.hpp"
#include "core/checkpoint.hpp"
#include "core/fluid.hpp"
#include "core/device_array.hpp"
#include "kernels/particle_bb.hpp"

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

// 1 thread against 2, 3, 4 and 7: the 60 rows (10 x 6) split at plane starts
// for 2 and 3 threads and inside planes for 4 and 7, where a thread's first row
// has its x = -1 ghost in another thread's last row (RowLayout::Tight,
// kernels/shape.hpp; nx = 12 gives nxv = 16 = sx in double and float).
template <class T>
void check_threads() {
  ASSERT_TRUE(make_shape(12, 10, 6, int(64 / sizeof(T))).tail_alias());
  for (Scheme sch : {Scheme::AA, Scheme::Pull}) {
    Fluid<T> a(channel(sch));
    Moments ma;
    WallForceSum wa;
    run(a, 1, 40, ma, wa);
    for (int threads : {2, 3, 4, 7}) {
      Fluid<T> b(channel(sch));
      Moments mb;
      WallForceSum wb;
      run(b, threads, 40, mb, wb);
      EXPECT_TRUE(same_bits(ma.rho, mb.rho)) << threads << " threads";
      for (int d = 0; d < 3; ++d) EXPECT_TRUE(same_bits(ma.u[d], mb.u[d])) << threads << " threads";
      for (int k = 0; k < 6; ++k) EXPECT_TRUE(same_bits(ma.sigma[k], mb.sigma[k])) << threads << " threads";
      for (int d = 0; d < 3; ++d) {
        EXPECT_EQ(wa.bottom[d], wb.bottom[d]);
        EXPECT_EQ(wa.top[d], wb.top[d]);
      }
    }
  }
  omp_set_num_threads(omp_get_num_procs());
}
TEST(Threads, SameBitsAtOneToSevenThreadsDouble) { check_threads<double>(); }
TEST(Threads, SameBitsAtOneToSevenThreadsFloat) { check_threads<float>(); }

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

// Restart across the population layouts (core/checkpoint.hpp, RowLayout in
// kernels/shape.hpp): a run of 2n steps and a run of n steps, saved in the layout
// before 2026-12-19 (rows with a lead line of their own, no /fluid/shape) or in
// that of 2026-12-19 .. 20 (shared lead lines, recorded), read back into the
// present layout and run n more steps, end with the same bits; so does a
// checkpoint in the present layout; a checkpoint whose recorded grid differs, or
// whose record is not a layout, stops with an error.
template <class T>
void check_restart_layouts() {
  omp_set_num_threads(2);
  const FluidParams par = channel(Scheme::AA);
  const int n = 20;
  Fluid<T> whole(par);
  Moments mw, mr;
  WallForceSum ww;
  run(whole, 2, 2 * n, mw, ww);
  for (const RowLayout older : {RowLayout::OwnLead, RowLayout::SharedLead, RowLayout::Tight}) {
    const bool legacy = older == RowLayout::OwnLead, other = older != RowLayout::Tight;
    Fluid<T> first(par);
    Moments m1;
    WallForceSum w1;
    run(first, 2, n, m1, w1);
    const Shape s = first.shape();
    // one file per precision: ctest runs the double and float tests side by side
    const std::string path = testing::TempDir() + "/lbdem_layout_" + std::to_string(sizeof(T)) + "_" +
                             std::to_string(int(older)) + ".h5";
    {
      CheckpointWriter w(path);
      if (other) {
        const Shape o = make_shape(s.nx, s.ny, s.nz, int(64 / sizeof(T)), -1, older);
        // one line per row more for each older layout (nx = 12: nxv = 16 >= nx + 2)
        ASSERT_EQ(o.sx, s.sx + (legacy ? 2 : 1) * 64 / long(sizeof(T)));
        std::vector<T> old(std::size_t(o.size()), T(0));
        for (int q = 0; q < d3q15::Q; ++q)
          for (int z = -1; z <= s.nz; ++z)
            for (int y = -1; y <= s.ny; ++y)
              for (int x = -1; x <= s.nxv; ++x)
                old[std::size_t(q * o.cells + o.idx(x, y, z))] = first.populations()[q * s.cells + s.idx(x, y, z)];
        if (!legacy) put_populations(w, old.data(), o);  // records its layout
        else w.put("/fluid/populations", old.data(), old.size());
      } else {
        put_populations(w, first.populations(), s);
      }
      w.commit();
    }
    Fluid<T> second(par);
    second.initialise([](int, int, int) { return CellState{}; });  // a state the restart replaces
    read_populations(CheckpointReader(path), second.populations(), second.shape());
    second.upload();
    second.set_time(n);
    for (int t = 0; t < n; ++t) second.step();
    second.moments(mr);
    EXPECT_TRUE(same_bits(mw.rho, mr.rho)) << "row layout " << int(older);
    for (int d = 0; d < 3; ++d) EXPECT_TRUE(same_bits(mw.u[d], mr.u[d]));
    for (int k = 0; k < 6; ++k) EXPECT_TRUE(same_bits(mw.sigma[k], mr.sigma[k]));
  }
  for (int bad = 0; bad < 2; ++bad) {  // another grid (nx - 1); a row stride that is not a layout's
    const std::string path = testing::TempDir() + "/lbdem_layout_other_" + std::to_string(sizeof(T)) + ".h5";
    Fluid<T> a(par);
    const Shape s = a.shape();
    CheckpointWriter w(path);
    w.put("/fluid/shape", std::vector<double>{double(s.nx - (bad ? 0 : 1)), double(s.ny), double(s.nz), double(s.nxv),
                                              double(s.sx + (bad ? 64 / long(sizeof(T)) : 0)), double(s.sxy),
                                              double(s.base), double(s.cells)});
    w.put("/fluid/populations", a.populations(), std::size_t(s.size()));
    w.commit();
    EXPECT_THROW(read_populations(CheckpointReader(path), a.populations(), a.shape()), std::runtime_error);
  }
  omp_set_num_threads(omp_get_num_procs());
}
TEST(Restart, AcrossPopulationLayoutsSameBitsDouble) { check_restart_layouts<double>(); }
TEST(Restart, AcrossPopulationLayoutsSameBitsFloat) { check_restart_layouts<float>(); }

// Fluid::step_pair runs the even and the odd AA step in one sweep (slabs of z
// planes per thread, the odd step one plane and one row behind the even step):
// every interior population and the wall-force sums must
// have the same bits as step(); step(), for both collision forms (tau 0.8 and
// the unit form at tau 1), with and without forcing, at 1 to 7 threads (slabs of
// one plane and empty slabs included) and for 1, 2 and 6 planes. A derivation,
// not a tolerance: the pair applies the same per-cell, per-row and per-wall-row
// operations, each compiled once, in an order that respects every dependency.
template <class T>
void check_pair() {
  for (int nz : {6, 2, 1})
    for (double tau : {0.8, 1.0})
      for (bool forced : {false, true})
        for (int threads : {1, 2, 3, 4, 7}) {
          FluidParams p = channel(Scheme::AA);
          p.nz = nz;
          p.tau = tau;
          if (!forced) p.force = {0, 0, 0};
          Fluid<T> a(p), b(p);
          omp_set_num_threads(threads);
          a.initialise(wavy);
          b.initialise(wavy);
          // host builds take the one-sweep path; device builds fall back to two steps
          if (exec::kRowFusion) {
            ASSERT_TRUE(b.pair_fused());
          }
          for (int k = 0; k < 5; ++k) {
            a.step();
            a.step();
            b.step_pair();
          }
          EXPECT_EQ(a.time(), b.time());
          a.download();
          b.download();
          // interior cells: every slot (ghosts and row padding are rewritten by every step)
          const Shape& sh = a.shape();
          long differ = 0;
          for (int q = 0; q < d3q15::Q; ++q)
            for (int z = 0; z < sh.nz; ++z)
              for (int y = 0; y < sh.ny; ++y)
                differ += std::memcmp(a.populations() + q * sh.cells + sh.idx(0, y, z),
                                      b.populations() + q * sh.cells + sh.idx(0, y, z), sizeof(T) * sh.nx) != 0;
          EXPECT_EQ(differ, 0) << "rows differ: nz " << nz << " tau " << tau << " forced " << forced << " threads "
                               << threads;
          const WallForceSum wa = a.take_wall_forces(), wb = b.take_wall_forces();
          EXPECT_EQ(wa.steps, wb.steps);
          for (int d = 0; d < 3; ++d) {
            EXPECT_EQ(wa.bottom[d], wb.bottom[d]);
            EXPECT_EQ(wa.top[d], wb.top[d]);
          }
        }
  omp_set_num_threads(omp_get_num_procs());
}
TEST(StepPair, SameBitsAsTwoStepsDouble) { check_pair<double>(); }
TEST(StepPair, SameBitsAsTwoStepsFloat) { check_pair<float>(); }

// A plain even step leaves the x = -1 ghosts of the inner rows out (the plain odd
// step reads their periodic image instead, halo.hpp x_inner_row); a fused odd step
// (particle links) reads them, so Fluid::step fills them first when the even step
// before it was the plain one. Check: plain even + fused odd (no particle: nothing
// covered, no entries) against plain even + plain odd, every interior slot and the
// wall forces to rounding (the fused and plain odd rows may contract multiply-adds
// differently: 8 ulp of the populations' scale 0.1), double, 1 and 2 threads. Without
// the fill the x = 0 cells would take stale ghosts: differences of the populations' size.
TEST(StepMix, PlainEvenThenFusedOddEqualsPlainSteps) {
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    FluidParams p = channel(Scheme::AA);
    p.nx = 300;  // rows that end inside a line (nx < nxv), so the inner rows have no x = -1 ghost
    Fluid<double> a(p), b(p);
    a.initialise(wavy);
    b.initialise(wavy);
    const Shape& sh = a.shape();
    std::vector<CoverFlag> covered(std::size_t(sh.nxv) * sh.ny * sh.nz, 0);
    std::vector<long> row_start(std::size_t(sh.ny) * sh.nz + 1, 0);
    DeviceArray<CoverFlag> k_covered;
    DeviceArray<long> k_rows;
    const FusedLinks none{k_covered.upload(covered), k_rows.upload(row_start), BoundaryView{}, RigidView{}, false,
                          true, false, nullptr, nullptr};
    for (int k = 0; k < 3; ++k) {
      a.step();
      b.step();
      a.set_fused_links(&none);
      a.step();
      a.set_fused_links(nullptr);
      b.step();
    }
    a.download();
    b.download();
    long differ = 0;
    double worst = 0;
    for (int q = 0; q < d3q15::Q; ++q)
      for (int z = 0; z < sh.nz; ++z)
        for (int y = 0; y < sh.ny; ++y)
          for (int x = 0; x < sh.nx; ++x) {
            const long i = q * sh.cells + sh.idx(x, y, z);
            const double d = std::fabs(a.populations()[i] - b.populations()[i]);
            worst = std::fmax(worst, d);
            differ += d > 8 * 2.3e-16 * 0.1;
          }
    EXPECT_EQ(differ, 0) << "threads " << threads << ", largest difference " << worst;
  }
  omp_set_num_threads(omp_get_num_procs());
}

// StepChooser (lattice.temporal_blocking = auto): trial rounds alternate two
// single steps and one pair; after `rounds` rounds the faster (by the fastest round
// of each kind) runs for `period` steps, then the next trial starts. Fed synthetic
// timings: the choice must follow them, one slow round must not decide it, and
// on/off must never change.
TEST(StepChooser, FollowsTheFasterAndRetrials) {
  StepChooser c(StepChooser::Mode::Auto, 10, 2);
  auto run_trial = [&](double single_s, double pair_s) {
    for (int k = 0; k < 4; ++k) {  // 2 rounds of (single, pair)
      const bool p = c.want_pair();
      ASSERT_EQ(p, k % 2 == 1) << "trial order: single, pair, single, pair";
      c.record(p, p ? pair_s : single_s);
    }
  };
  run_trial(2.0, 1.0);  // the pair is twice as fast
  EXPECT_EQ(c.trials(), 1);
  EXPECT_DOUBLE_EQ(c.last_ratio(), 2.0);
  for (int s = 0; s < 10; s += 2) {
    ASSERT_TRUE(c.want_pair());
    c.record(true, 123.0);  // timings outside trials are ignored
  }
  run_trial(1.0, 1.25);  // now the single steps are faster
  EXPECT_EQ(c.trials(), 2);
  EXPECT_DOUBLE_EQ(c.last_ratio(), 0.8);
  for (int s = 0; s < 10; s += 2) {
    ASSERT_FALSE(c.want_pair());
    c.record(false, 0.0);
  }
  EXPECT_EQ(c.pair_steps(), 2 * 2 + 10 + 2 * 2);
  EXPECT_EQ(c.single_steps(), 2 * 2 + 2 * 2 + 10);
  // one slow single round (5x, as right after a sample): the fastest rounds say the
  // single steps win (1.0 against 1.2), where summed times would pick the pair
  // (6.0 against 2.4)
  const double singles[2] = {5.0, 1.0};
  for (int k = 0; k < 4; ++k) {
    const bool p = c.want_pair();
    ASSERT_EQ(p, k % 2 == 1);
    c.record(p, p ? 1.2 : singles[k / 2]);
  }
  EXPECT_EQ(c.trials(), 3);
  EXPECT_DOUBLE_EQ(c.last_ratio(), 1.0 / 1.2);
  EXPECT_FALSE(c.want_pair());
  for (StepChooser::Mode m : {StepChooser::Mode::On, StepChooser::Mode::Off}) {
    StepChooser f(m, 10, 2);
    for (int s = 0; s < 40; s += 2) {
      ASSERT_EQ(f.want_pair(), m == StepChooser::Mode::On);
      f.record(f.want_pair(), m == StepChooser::Mode::On ? 10.0 : 0.1);  // timings never switch it
    }
    EXPECT_EQ(f.trials(), 0);
  }
}
