// Fast paths (issue 6, item 3): each specialised path timed against the general
// path it replaces, interleaved in the same benchmark on the paper's 300x100x100
// channel, double storage. Counters: MLUPS (fast path), general_MLUPS and
// saving = general time / fast time (> 1: the fast path saves that factor); the
// coupled comparisons also give the phases per step (ms_fluid: the fused sweep
// with its row links; ms_post: the boundary-plane links after it; ms_map_links:
// map, cover/uncover and link lists; general_* for the general path) and
// fluid_phase_saving, the sweep's own saving.
//
//   no_particles     a particle-free scene runs Fluid::step (no particle data
//                    touched) instead of the coupled step with an empty particle set
//   incremental_links after each map only rows next to a changed cell get new
//                    boundary entries (the others keep theirs) against rebuilding
//                    every row; the coupled step at the paper's remap (every 2 steps)
//   control          both suspensions alike: the harness's own bias (saving ~1);
//                    control_step_swapped / control_build_swapped: the other one
//                    stepped / built first
//   skip_solid       the fused fluid steps skip lines of covered cells and blend
//                    only lines with covered cells, against colliding and
//                    blending every line (the coupled step, stresslet for samples)
//   fused_lines      the fused odd step by aligned lines with the one-cell shift in
//                    registers (as the plain odd step), against its shifted loops
//   fetch_next       while a row's boundary entries run, the next row's bounce-back
//                    store targets are fetched for writing, against no fetch (the
//                    default since 2026-12-16: "saving" < 1 where the fetch loses)
//   thread_handoff   the rows next to another thread's rows run in the sweep,
//                    ordered by a hand-off between neighbouring threads, against
//                    the pass after the step (counters post_fraction /
//                    general_post_fraction: share of the entries in that pass)
//   entries_in_cache not a fast path: the fused pass with each row's boundary
//                    entries run once and twice (the second run in cache), to
//                    split the pass into fluid, entries in cache and the rest
//   binned_mapping   the mapping: row intervals from the per-row candidate lists
//                    (far particles never tested) against the per-cell gather
//                    testing every particle (reference kernel, one bin)
//   row_lists        the mapping's candidates: exact per-row lists (particles
//                    whose row quadratic can have a cell inside) against the
//                    bounding-sphere columns of 4 x 4 rows (the same owner map)
//   sampled_moments  moments (stress) only on sampling steps, here every 1200
//                    steps (0.05 strain at the paper's rate), against every step
//   row_fold         the AA odd step folds the x-periodic ghosts row by row in
//                    the kernel and (walls in y) the even step fills the z ghost
//                    planes row by row, against the global fold's strided x pass
//                    and the ghost fill's z pass
//   bulk_periodic    a fully periodic fluid runs the bulk kernel alone against
//                    the same grid with the wall passes
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <utility>

#include "bench/interleave.hpp"
#include "bench/placement.hpp"
#include "core/coupling.hpp"

namespace {

using namespace lbdem;

constexpr int NX = 300, NY = 100, NZ = 100;
constexpr double kShear = 4.17e-3 / NY;  // the paper's lattice wall speed difference
constexpr double kCells = double(NX) * NY * NZ;
FluidParams channel() { return couette_params(NX, NY, NZ, 1.0, kShear); }
CellState shear(int, int y, int) { return couette_state(y, NY, kShear); }

void counters(benchmark::State& st, const bench::Interleaved& t) {
  // time_interleaved: "coupled" is the timed (fast) work, "plain" the paused general one
  st.counters["MLUPS"] = kCells * t.steps / t.coupled / 1e6;
  st.counters["general_MLUPS"] = kCells * t.steps / t.plain / 1e6;
  st.counters["saving"] = t.plain / t.coupled;
}

void BM_NoParticles(benchmark::State& st) {
  omp_set_num_threads(int(st.range(0)));
  Fluid<double> fast(channel()), general(channel());
  fast.initialise(shear);
  general.initialise(shear);
  Particles none;
  ParticleCoupling<double> c(general, none);
  c.step(); c.step();
  counters(st, bench::time_interleaved(st, [&] { fast.step(); }, [&] { c.step(); }));
}

// Two identical suspensions (same placement seed) stepped alternately: `fast` on
// the fast path, `general` on the path it replaces (set by configure).
// build_general_first: allocate and build `general` first; step_general_first: in
// each iteration step it first (the control rows: which of the two the harness
// favours, perf-reports/2026-12-24-session24-temporal-blocking-auto.md).
template <class Configure>
void compare_coupled(benchmark::State& st, double alpha, double phi, Configure configure,
                     bool build_general_first = false, bool step_general_first = false) {
  omp_set_num_threads(int(st.range(0)));
  // a's then b's construction, or b's then a's
  auto in_order = [build_general_first](auto&& a, auto&& b) {
    if (build_general_first) { b(); a(); }
    else { a(); b(); }
  };
  std::unique_ptr<Fluid<double>> ua, ub;
  in_order([&] { ua = std::make_unique<Fluid<double>>(channel()); },
           [&] { ub = std::make_unique<Fluid<double>>(channel()); });
  Fluid<double>& fa = *ua; Fluid<double>& fb = *ub;
  fa.initialise(shear);
  fb.initialise(shear);
  Particles pa, pb;
  bench::place(pa, alpha, phi, 7, NX, NY, NZ);
  bench::place(pb, alpha, phi, 7, NX, NY, NZ);
  std::unique_ptr<ParticleCoupling<double>> ca, cb;
  in_order([&] { ca = std::make_unique<ParticleCoupling<double>>(fa, pa); },
           [&] { cb = std::make_unique<ParticleCoupling<double>>(fb, pb); });
  ParticleCoupling<double>& fast = *ca; ParticleCoupling<double>& general = *cb;
  configure(fast, general);
  fast.step(); fast.step(); general.step(); general.step();
  const ParticleCoupling<double>::Timings f0 = fast.timings(), g0 = general.timings();
  if (step_general_first) {
    bench::Interleaved t = bench::time_interleaved(st, [&] { general.step(); }, [&] { fast.step(); });
    std::swap(t.coupled, t.plain);  // counters: "coupled" is the fast path's time
    counters(st, t);
  } else {
    counters(st, bench::time_interleaved(st, [&] { fast.step(); }, [&] { general.step(); }));
  }
  st.counters["rows_rebuilt_fraction"] = double(fast.rows_rebuilt()) / (double(NY) * NZ);
  // The phase a fast path acts on, per step (fused fluid sweep with the row links;
  // map + cover/uncover + link lists), and the sweep's own saving.
  const ParticleCoupling<double>::Timings& f1 = fast.timings();
  const ParticleCoupling<double>::Timings& g1 = general.timings();
  const double n = double(f1.steps - f0.steps);
  st.counters["ms_fluid"] = (f1.fluid - f0.fluid) / n * 1e3;
  st.counters["general_ms_fluid"] = (g1.fluid - g0.fluid) / n * 1e3;
  st.counters["fluid_phase_saving"] = (g1.fluid - g0.fluid) / (f1.fluid - f0.fluid);
  st.counters["ms_post"] = (f1.post - f0.post) / n * 1e3;
  st.counters["general_ms_post"] = (g1.post - g0.post) / n * 1e3;
  st.counters["ms_map_links"] = (f1.map + f1.changes + f1.links - f0.map - f0.changes - f0.links) / n * 1e3;
  auto post_share = [](const ParticleCoupling<double>& c) {
    return double(c.post_entries()) / double(std::max(1L, c.post_entries() + c.fused_entries()));
  };
  st.counters["post_fraction"] = post_share(fast);  // share of the entries in the pass after the step
  st.counters["general_post_fraction"] = post_share(general);
  st.counters["general_ms_map_links"] = (g1.map + g1.changes + g1.links - g0.map - g0.changes - g0.links) / n * 1e3;
}

// Controls: both suspensions with the same settings, so `saving` and
// fluid_phase_saving should read 1 but for the harness's own bias: control as
// every comparison runs (`fast` built and stepped first), control_step_swapped
// with `general` stepped first, control_build_swapped with `general` built first.
// On this VM the bias came and went between runs: once 0.89-0.94 for `control`
// and 1.07-1.09 for control_build_swapped (the suspension built first was the
// slower, whichever was stepped first), minutes later 0.98-1.02 for all three. A
// fast path's saving is only as good as the control of the same run.
void control(benchmark::State& st, double alpha, double phi, bool build_swapped, bool step_swapped) {
  compare_coupled(
      st, alpha, phi,
      [](ParticleCoupling<double>& fast, ParticleCoupling<double>& general) {
        for (ParticleCoupling<double>* c : {&fast, &general}) c->set_stresslet_interval(1200);
      },
      build_swapped, step_swapped);
}
void BM_Control(benchmark::State& st, double alpha, double phi) { control(st, alpha, phi, false, false); }
void BM_ControlStepSwapped(benchmark::State& st, double alpha, double phi) { control(st, alpha, phi, false, true); }
void BM_ControlBuildSwapped(benchmark::State& st, double alpha, double phi) { control(st, alpha, phi, true, false); }

void BM_SkipSolid(benchmark::State& st, double alpha, double phi) {
  compare_coupled(st, alpha, phi, [](ParticleCoupling<double>& fast, ParticleCoupling<double>& general) {
    for (ParticleCoupling<double>* c : {&fast, &general}) c->set_stresslet_interval(1200);
    general.set_skip_solid(false);
  });
}

void BM_FusedLines(benchmark::State& st, double alpha, double phi) {
  compare_coupled(st, alpha, phi, [](ParticleCoupling<double>& fast, ParticleCoupling<double>& general) {
    for (ParticleCoupling<double>* c : {&fast, &general}) c->set_stresslet_interval(1200);
    general.set_fused_lines(false);
  });
}

void BM_FetchNext(benchmark::State& st, double alpha, double phi) {
  compare_coupled(st, alpha, phi, [](ParticleCoupling<double>& fast, ParticleCoupling<double>& general) {
    for (ParticleCoupling<double>* c : {&fast, &general}) c->set_stresslet_interval(1200);
    fast.set_fetch_next(true);
    general.set_fetch_next(false);
  });
}

void BM_ThreadHandoff(benchmark::State& st, double alpha, double phi) {
  compare_coupled(st, alpha, phi, [](ParticleCoupling<double>& fast, ParticleCoupling<double>& general) {
    for (ParticleCoupling<double>* c : {&fast, &general}) c->set_stresslet_interval(1200);
    fast.set_thread_handoff(true);
    general.set_thread_handoff(false);
  });
}

// What the fused pass's boundary entries cost with their lines in cache and what
// waiting for memory adds: one suspension steps alternately with each row's
// entries run once (timed) and twice (the second run finds its lines in cache
// and changes no bit, test CouplingFastPath.BoundaryEntriesRunTwiceChangeNoBit),
// and a fluid-only lattice steps beside it. Per step: ms_fused (the fused pass),
// ms_entries_in_cache (the second run), ms_no_entries (the fused pass with the
// rows' entries skipped: timing only, the particles then feel no fluid for those
// two steps), ms_fused_even and ms_fused_odd (the fused pass of each kind of AA
// step, per step of that kind), ms_plain (the fluid-only step) and
// ms_rest = ms_fused - ms_plain - ms_entries_in_cache (covered-line handling
// and the entries' waits on memory).
void BM_EntriesInCache(benchmark::State& st, double alpha, double phi) {
  omp_set_num_threads(int(st.range(0)));
  Fluid<double> fl(channel()), plain(channel());
  fl.initialise(shear);
  plain.initialise(shear);
  Particles p;
  bench::place(p, alpha, phi, 7, NX, NY, NZ);
  ParticleCoupling<double> c(fl, p);
  c.set_stresslet_interval(1200);
  c.step(); c.step();
  using clk = std::chrono::steady_clock;
  double once = 0, once_even = 0, twice = 0, none = 0, t_plain = 0;
  long steps = 0;
  for (auto _ : st) {
    double f0 = c.timings().fluid, e0 = c.timings().fluid_even;
    c.step(); c.step();
    once += c.timings().fluid - f0;
    once_even += c.timings().fluid_even - e0;
    st.PauseTiming();
    c.set_entry_passes(2);
    f0 = c.timings().fluid;
    c.step(); c.step();
    twice += c.timings().fluid - f0;
    c.set_entry_passes(0);
    f0 = c.timings().fluid;
    c.step(); c.step();
    none += c.timings().fluid - f0;
    c.set_entry_passes(1);
    const auto a = clk::now();
    plain.step(); plain.step();
    t_plain += std::chrono::duration<double>(clk::now() - a).count();
    st.ResumeTiming();
    steps += 2;
  }
  const double per = 1e3 / double(std::max(1L, steps));
  st.counters["ms_fused"] = once * per;
  st.counters["ms_fused_even"] = 2.0 * once_even * per;  // per even step
  st.counters["ms_fused_odd"] = 2.0 * (once - once_even) * per;
  st.counters["ms_fused_twice"] = twice * per;
  st.counters["ms_entries_in_cache"] = (twice - once) * per;
  st.counters["ms_plain"] = t_plain * per;
  st.counters["ms_no_entries"] = none * per;
  st.counters["ms_rest"] = (once - t_plain - (twice - once)) * per;
  st.counters["entries"] = double(c.fused_entries());
  st.counters["ns_per_entry_in_cache"] = (twice - once) / double(std::max(1L, steps)) * 1e9 /
                                         double(std::max(1L, c.fused_entries()));
}

void BM_IncrementalLinks(benchmark::State& st, double alpha, double phi) {
  compare_coupled(st, alpha, phi, [](ParticleCoupling<double>& fast, ParticleCoupling<double>& general) {
    fast.set_incremental_links(true);
    general.set_incremental_links(false);
  });
}

// Two mappings of the same particles timed alternately (fast timed, general with
// the timer paused); their owner maps must agree. Counters as for the steps.
template <class Fast, class General>
void compare_maps(benchmark::State& st, Fast fast, General general, const char* differ) {
  std::vector<int> a(size_t(NX) * NY * NZ), b(a.size());
  using clk = std::chrono::steady_clock;
  double tf = 0, tg = 0;
  long n = 0;
  for (auto _ : st) {
    const auto t0 = clk::now();
    fast(a.data());
    const auto t1 = clk::now();
    st.PauseTiming();
    general(b.data());
    const auto t2 = clk::now();
    st.ResumeTiming();
    tf += std::chrono::duration<double>(t1 - t0).count();
    tg += std::chrono::duration<double>(t2 - t1).count();
    ++n;
  }
  if (a != b) st.SkipWithError(differ);
  st.counters["Mcells_per_s"] = kCells * n / tf / 1e6;
  st.counters["general_Mcells_per_s"] = kCells * n / tg / 1e6;
  st.counters["ms_map"] = tf / double(n) * 1e3;
  st.counters["general_ms_map"] = tg / double(n) * 1e3;
  st.counters["saving"] = tg / tf;
}

void BM_BinnedMapping(benchmark::State& st, double alpha, double phi) {
  omp_set_num_threads(int(st.range(0)));
  Particles p;
  bench::place(p, alpha, phi, 7, NX, NY, NZ);
  ParticleMapper binned(NX, NY, NZ, false), one_bin(NX, NY, NZ, false, NX);
  compare_maps(st, [&](int* o) { binned.map(p, o); }, [&](int* o) { one_bin.map_reference(p, o); },
               "binned and unbinned owner maps differ");
}

// The row kernel's candidate lists: exact per-row lists (default) against the
// bounding-sphere columns of 4 x 4 rows (the same map, checked).
void BM_RowLists(benchmark::State& st, double alpha, double phi) {
  omp_set_num_threads(int(st.range(0)));
  Particles p;
  bench::place(p, alpha, phi, 7, NX, NY, NZ);
  ParticleMapper rows(NX, NY, NZ, false), columns(NX, NY, NZ, false);
  columns.set_row_lists(false);
  compare_maps(st, [&](int* o) { rows.map(p, o); }, [&](int* o) { columns.map(p, o); },
               "row-list and column owner maps differ");
}

void BM_SampledMoments(benchmark::State& st) {
  omp_set_num_threads(int(st.range(0)));
  constexpr long kSample = 1200;
  Fluid<double> fast(channel()), general(channel());
  fast.initialise(shear);
  general.initialise(shear);
  Moments ma, mb;
  counters(st, bench::time_interleaved(
                   st,
                   [&] {
                     fast.step();
                     if (fast.time() % kSample == 0) fast.moments(ma, true);
                   },
                   [&] {
                     general.step();
                     if (general.moments_available()) general.moments(mb, true);  // every (even) step
                   }));
}

// The AA steps folding the x-periodic ghosts (odd) and filling the z ghost planes
// (even, walls) row by row in the kernels, against the global fold's x pass over
// every row (strided: one cell per row and slot) and the ghost fill's z pass.
void BM_RowFold(benchmark::State& st) {
  omp_set_num_threads(int(st.range(0)));
  Fluid<double> fast(channel()), general(channel());
  fast.initialise(shear);
  general.initialise(shear);
  general.set_row_fold(false);
  counters(st, bench::time_interleaved(st, [&] { fast.step(); }, [&] { general.step(); }));
}

void BM_BulkPeriodic(benchmark::State& st) {
  omp_set_num_threads(int(st.range(0)));
  FluidParams per = channel();
  per.walls = false;
  Fluid<double> fast(per), general(channel());
  fast.initialise(shear);
  general.initialise(shear);
  counters(st, bench::time_interleaved(st, [&] { fast.step(); }, [&] { general.step(); }));
}

}  // namespace

int main(int argc, char** argv) {
  auto opts = [](benchmark::internal::Benchmark* b) {
    b->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);
  };
  opts(benchmark::RegisterBenchmark("fastpath/no_particles", BM_NoParticles));
  for (double alpha : {0.4, 1.0}) {
    const std::string tag = "/alpha:" + std::to_string(alpha).substr(0, 3) + "/phi:0.4";
    opts(benchmark::RegisterBenchmark(("fastpath/incremental_links" + tag).c_str(), BM_IncrementalLinks, alpha, 0.4));
    opts(benchmark::RegisterBenchmark(("fastpath/control" + tag).c_str(), BM_Control, alpha, 0.4));
    opts(benchmark::RegisterBenchmark(("fastpath/control_step_swapped" + tag).c_str(), BM_ControlStepSwapped, alpha, 0.4));
    opts(benchmark::RegisterBenchmark(("fastpath/control_build_swapped" + tag).c_str(), BM_ControlBuildSwapped, alpha, 0.4));
    opts(benchmark::RegisterBenchmark(("fastpath/skip_solid" + tag).c_str(), BM_SkipSolid, alpha, 0.4));
    opts(benchmark::RegisterBenchmark(("fastpath/fused_lines" + tag).c_str(), BM_FusedLines, alpha, 0.4));
    opts(benchmark::RegisterBenchmark(("fastpath/fetch_next" + tag).c_str(), BM_FetchNext, alpha, 0.4));
    opts(benchmark::RegisterBenchmark(("fastpath/thread_handoff" + tag).c_str(), BM_ThreadHandoff, alpha, 0.4));
    opts(benchmark::RegisterBenchmark(("fastpath/entries_in_cache" + tag).c_str(), BM_EntriesInCache, alpha, 0.4));
  }
  for (double alpha : {0.4, 1.0}) {
    const std::string tag = "/alpha:" + std::to_string(alpha).substr(0, 3) + "/phi:0.1";
    benchmark::RegisterBenchmark(("fastpath/binned_mapping" + tag).c_str(), BM_BinnedMapping, alpha, 0.1)
        ->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(3);
  }
  for (double alpha : {0.4, 1.0}) {
    const std::string tag = "/alpha:" + std::to_string(alpha).substr(0, 3) + "/phi:0.4";
    opts(benchmark::RegisterBenchmark(("fastpath/row_lists" + tag).c_str(), BM_RowLists, alpha, 0.4));
  }
  opts(benchmark::RegisterBenchmark("fastpath/sampled_moments", BM_SampledMoments));
  opts(benchmark::RegisterBenchmark("fastpath/bulk_periodic", BM_BulkPeriodic));
  opts(benchmark::RegisterBenchmark("fastpath/row_fold", BM_RowFold));
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
