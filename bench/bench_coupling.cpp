// Particle coupling cost on the paper's 300x100x100 channel: the mapping (bin
// lists + the gather kernel) alone, and the whole fluid + coupling step (no
// contacts) against the fluid-only
// step measured in the same benchmark (interleaved), counter cost_vs_fluid.
// Placement: a random non-overlapping packing at the requested phi (seeded;
// bench/placement.hpp), packed once per (alpha, phi) and process.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "bench/interleave.hpp"
#include "bench/placement.hpp"
#include "core/coupling.hpp"

namespace {

using namespace lbdem;
using clk = std::chrono::steady_clock;

constexpr int NX = 300, NY = 100, NZ = 100;

void place(Particles& p, double alpha, double phi, unsigned seed) { bench::place(p, alpha, phi, seed, NX, NY, NZ); }

constexpr double kShear = 4.17e-3 / NY;  // the paper's lattice wall speed difference
FluidParams channel() { return couette_params(NX, NY, NZ, 1.0, kShear); }
CellState shear(int, int y, int) { return couette_state(y, NY, kShear); }

// The sheared channel with a suspension (seed 7) and its coupling, and a
// particle-free copy of the channel to time the fluid-only step against.
// (The coupling's constructor reads neither populations nor particles.)
struct Suspension {
  Fluid<double> coupled_fluid{channel()}, plain{channel()};
  Particles p;
  ParticleCoupling<double> c{coupled_fluid, p};
  Suspension(double alpha, double phi) {
    coupled_fluid.initialise(shear);
    plain.initialise(shear);
    place(p, alpha, phi, 7);
  }
};

void BM_CoupledStep(benchmark::State& st, double alpha, double phi, int remap_every = 2,
                    long stresslet_every = 1) {
  omp_set_num_threads(int(st.range(0)));
  Suspension sc(alpha, phi);
  ParticleCoupling<double>& c = sc.c;
  Fluid<double>& plain = sc.plain;
  const Particles& p = sc.p;
  c.set_remap(remap_every, 0.0);  // the interval alone (the distance bound off)
  c.set_stresslet_interval(stresslet_every);
  c.step(); c.step();  // first map and links
  const ParticleCoupling<double>::Timings t0 = c.timings();
  double plain_even = 0, plain_odd = 0;  // the fluid-only steps by parity
  const bench::Interleaved ti = bench::time_interleaved(st, [&] { c.step(); }, [&] {
    const bool even = plain.time() % 2 == 0;
    const auto a = std::chrono::steady_clock::now();
    plain.step();
    (even ? plain_even : plain_odd) += std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
  });
  // Phase breakdown, ms per coupled step (map, cover/uncover, link lists, fluid
  // with the fused links, boundary-plane links, reduction, rigid-body update).
  const ParticleCoupling<double>::Timings& t1 = c.timings();
  const double per = 1e3 / double(std::max(1L, t1.steps - t0.steps));
  st.counters["ms_map"] = (t1.map - t0.map) * per;
  st.counters["ms_changes"] = (t1.changes - t0.changes) * per;
  st.counters["ms_links"] = (t1.links - t0.links) * per;
  st.counters["ms_fluid"] = (t1.fluid - t0.fluid) * per;
  // per step of each parity: the coupled fluid phase and the fluid-only step
  st.counters["ms_fluid_even"] = (t1.fluid_even - t0.fluid_even) * 2 * per;
  st.counters["ms_fluid_odd"] = (t1.fluid - t0.fluid - (t1.fluid_even - t0.fluid_even)) * 2 * per;
  st.counters["ms_plain_even"] = plain_even * 2e3 / double(std::max(1L, ti.steps));
  st.counters["ms_plain_odd"] = plain_odd * 2e3 / double(std::max(1L, ti.steps));
  st.counters["ms_post"] = (t1.post - t0.post) * per;
  st.counters["ms_reduce"] = (t1.reduce - t0.reduce) * per;
  st.counters["ms_solid"] = (t1.solid - t0.solid) * per;
  const double t_c = ti.coupled, t_f = ti.plain;
  const long steps = ti.steps;
  const double cells = double(NX) * NY * NZ;
  st.counters["MLUPS"] = cells * steps / t_c / 1e6;
  st.counters["fluid_MLUPS"] = cells * steps / t_f / 1e6;
  st.counters["cost_vs_fluid"] = t_c / t_f;
  // What the particles add to a step, in ms and per link: the fluid-only step is
  // memory-bound and the particle work core-bound, so cost_vs_fluid moves with the
  // machine's memory speed (2.1 to 3.6 at alpha 0.4, phi 0.4 on one VM within an
  // hour) while these two move much less (perf-reports/2026-12-17-session13-packed-benchmarks.md).
  const double overhead_s = (t_c - t_f) / double(std::max(1L, steps));
  st.counters["ms_particles"] = overhead_s * 1e3;
  st.counters["ns_per_link"] = overhead_s * 1e9 / double(std::max(1L, c.links()));
  st.counters["particles"] = double(p.size());
  st.counters["links"] = double(c.links());
  st.counters["entries"] = double(c.boundary_entries());
  st.counters["slots"] = double(c.slots());
  // link builds that laid every row out afresh (a row outgrew its room), per map
  st.counters["relayout_fraction"] = double(c.relayouts()) / double(std::max(1L, c.remaps()));
  st.counters["remap_interval"] = remap_every;
  // at the last map: cells whose owner changed, and rows whose entries were patched
  st.counters["cells_changed"] = double(c.cells_changed());
  st.counters["rows_patched"] = double(c.rows_rebuilt());
  st.counters["rows_in_place"] = double(c.rows_patched_in_place());
  st.counters["stresslet_interval"] = double(stresslet_every);
}

// The boundary entries of the fused pass (bounce-back and momentum exchange of
// every link of a fluid cell not on a boundary plane) as a pass of their own, on
// the state a coupled step left (parity: the layout of that step), against a
// fluid-only step of the same grid timed in the same loop (paused). The entries
// here find their lines in whatever cache level the pass leaves them, not in the
// cache right after their row's sweep as in the fused step: a throughput figure
// for the link kernel, not a share of the coupled step.
void BM_BoundaryEntries(benchmark::State& st, double alpha, double phi, int parity) {
  omp_set_num_threads(int(st.range(0)));
  Suspension sc(alpha, phi);
  ParticleCoupling<double>& c = sc.c;
  Fluid<double>& plain = sc.plain;
  c.set_stresslet_interval(1200);
  c.step(); c.step();  // first map and links; the last step is odd
  if (parity == 0) c.step();
  double t_plain = 0;
  for (auto _ : st) {
    c.rerun_fused_entries();
    st.PauseTiming();
    const auto a = clk::now();
    plain.step();
    t_plain += std::chrono::duration<double>(clk::now() - a).count();
    st.ResumeTiming();
  }
  const double n = double(st.iterations());
  // the fused pass's links and entries (all but the boundary planes' few per cent)
  const double links = double(c.fused_links()), entries = double(c.fused_entries());
  st.counters["links_per_s"] = benchmark::Counter(links * n, benchmark::Counter::kIsRate);
  st.counters["entries_per_s"] = benchmark::Counter(entries * n, benchmark::Counter::kIsRate);
  st.counters["links"] = links;
  st.counters["entries"] = entries;
  st.counters["fused_share"] = links / double(std::max(1L, c.links()));
  st.counters["ms_fluid_step"] = 1e3 * t_plain / std::max(1.0, n);
}

void BM_MapParticles(benchmark::State& st, double alpha, double phi) {
  omp_set_num_threads(int(st.range(0)));
  Particles p;
  place(p, alpha, phi, 7);
  // geometry, bin candidate lists and the gather, exactly as ParticleCoupling maps
  ParticleMapper mapper(NX, NY, NZ, false);
  std::vector<int> owner(size_t(NX) * NY * NZ);
  for (auto _ : st) {
    mapper.map(p, owner.data());
    benchmark::DoNotOptimize(owner.data());
  }
  st.counters["Mcells_per_s"] = benchmark::Counter(double(NX) * NY * NZ * st.iterations() / 1e6,
                                                   benchmark::Counter::kIsRate);
  st.counters["particles_per_s"] = benchmark::Counter(double(p.size()) * st.iterations(),
                                                      benchmark::Counter::kIsRate);
}

// How a sweep should use a node's cores: one case on all T threads (sweep.parallel
// = 1), or T cases at once on one thread each (sweep.parallel = T), as `lbdem sweep`
// runs them (each case its own process; here each its own host thread with a
// one-thread OpenMP team, which is what those processes do, in one address space).
// The two set-ups are stepped alternately, kTurn (10) steps per case each time,
// so both see the same memory state. Counters: MLUPS (cell updates of all cases per
// second) of each (one_case_MLUPS, cases_MLUPS) and gain = cases_MLUPS /
// one_case_MLUPS (> 1: running the cases side by side gets more done).
// The suspensions are the same placement (seed 7), stresslets for samples only.
// phi = 0: the fluid alone (Fluid::step, as `lbdem run` steps a particle-free scene
// with lattice.temporal_blocking = "off").
struct CoupledCase {
  Fluid<double> fl{channel()};
  Particles p;
  ParticleCoupling<double> c{fl, p};
  bool fluid_only;
  CoupledCase(double alpha, double phi) : fluid_only(phi <= 0) {
    fl.initialise(shear);
    if (!fluid_only) place(p, alpha, phi, 7);
    c.set_stresslet_interval(1200);
  }
  void step() {
    if (fluid_only) fl.step();
    else c.step();
  }
};

void BM_SweepCases(benchmark::State& st, double alpha, double phi) {
  const int T = int(st.range(0));
  CoupledCase one(alpha, phi);
  std::vector<std::unique_ptr<CoupledCase>> side;
  for (int k = 0; k < T; ++k) side.push_back(std::make_unique<CoupledCase>(alpha, phi));
  auto run_side = [&](int steps) {  // T cases at once, one thread each
    std::vector<std::thread> workers;
    for (int k = 0; k < T; ++k)
      workers.emplace_back([&, k] {
        omp_set_num_threads(1);
        for (int i = 0; i < steps; ++i) side[std::size_t(k)]->step();
      });
    for (std::thread& w : workers) w.join();
  };
  omp_set_num_threads(T);
  one.step(); one.step();  // first map and links
  run_side(2);
  // steps per case and turn: long enough that the switch between the set-ups'
  // arrays (slower sweeps for a few steps after it) stays a small part
  constexpr int kTurn = 10;
  double t_one = 0, t_side = 0;
  long iters = 0;
  for (auto _ : st) {
    const auto a = clk::now();
    for (int i = 0; i < kTurn; ++i) one.step();
    const auto b = clk::now();
    run_side(kTurn);
    const auto c = clk::now();
    t_one += std::chrono::duration<double>(b - a).count();
    t_side += std::chrono::duration<double>(c - b).count();
    st.SetIterationTime(std::chrono::duration<double>(c - a).count());
    ++iters;
  }
  omp_set_num_threads(T);
  const double cells = double(NX) * NY * NZ;
  const double one_mlups = cells * kTurn * double(iters) / t_one / 1e6;
  const double side_mlups = cells * kTurn * double(iters) * T / t_side / 1e6;
  st.counters["one_case_MLUPS"] = one_mlups;
  st.counters["cases_MLUPS"] = side_mlups;
  st.counters["gain"] = side_mlups / one_mlups;
  st.counters["cases"] = T;
  st.counters["particles"] = double(one.p.size());
}

}  // namespace

namespace lbdem::bench {
// Registers the coupling benchmarks (also part of lbdem-bench, issue 3).
void register_coupling_benchmarks() {
  for (double alpha : {0.4, 1.0})
    for (double phi : {0.1, 0.2, 0.3, 0.4}) {
      const std::string tag = "/alpha:" + std::to_string(alpha).substr(0, 3) + "/phi:" + std::to_string(phi).substr(0, 3);
      benchmark::RegisterBenchmark(("map_particles" + tag).c_str(), BM_MapParticles, alpha, phi)
          ->Arg(2)->Arg(1)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
      for (int parity : {0, 1})
        benchmark::RegisterBenchmark(("boundary_entries" + tag + (parity ? "/odd" : "/even")).c_str(),
                                     BM_BoundaryEntries, alpha, phi, parity)
            ->Arg(2)->Arg(1)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);
      benchmark::RegisterBenchmark(("coupled_step" + tag).c_str(), BM_CoupledStep, alpha, phi, 2, 1L)
          ->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
      // as `lbdem run` steps: stresslets only for the samples (the paper scene samples
      // every 0.05 strain = 1200 steps at its lattice shear rate 4.17e-5)
      benchmark::RegisterBenchmark(("coupled_step_sampled" + tag).c_str(), BM_CoupledStep, alpha, phi, 2, 1200L)
          ->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
      // coupling.remap_interval = 10 (the fast preset): maps every tenth step
      benchmark::RegisterBenchmark(("coupled_step_remap10" + tag).c_str(), BM_CoupledStep, alpha, phi, 10, 1L)
          ->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
      // both: how `lbdem run` steps a scene with coupling.remap_interval = 10
      benchmark::RegisterBenchmark(("coupled_step_remap10_sampled" + tag).c_str(), BM_CoupledStep, alpha, phi, 10, 1200L)
          ->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
    }
  // one case on all threads against one case per thread (sweep.parallel)
  for (double alpha : {0.4, 1.0})
    for (double phi : {0.0, 0.1, 0.3, 0.4}) {
      const std::string tag = "/alpha:" + std::to_string(alpha).substr(0, 3) + "/phi:" + std::to_string(phi).substr(0, 3);
      if (phi == 0.0 && alpha != 0.4) continue;  // (no particles: one row)
      benchmark::RegisterBenchmark(("sweep_cases" + tag).c_str(), BM_SweepCases, alpha, phi)
          ->Arg(2)->ArgName("threads")->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(3.0);
    }
}
}  // namespace lbdem::bench

#if !defined(LBDEM_BENCH_NO_MAIN)
int main(int argc, char** argv) {
  lbdem::bench::register_coupling_benchmarks();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
#endif
