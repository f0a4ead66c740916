// DEM cost: narrow-phase pair tests per second (alpha = 0.4 and 1), the whole DEM
// step (broad phase, narrow phase, forces, integration) on the phi = 0.40 paper
// packing, its share of a coupled step (fluid + coupling + DEM, with the
// fluid-only step interleaved for cost_vs_fluid), and the time to pack phi = 0.40
// for each shape of physics.md. For the DEM step the packed bodies are inflated
// by 2 % so that the step has a dense suspension's contacts (a fresh packing has
// none, by construction).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <map>
#include <random>

#include "bench/interleave.hpp"
#include "core/coupling.hpp"
#include "core/dem.hpp"
#include "core/packing.hpp"

namespace {

using namespace lbdem;
using clk = std::chrono::steady_clock;

constexpr int NX = 300, NY = 100, NZ = 100;
constexpr long kN = 717;                  // phi = 0.40 (see tests/test_packing.cpp)
constexpr double kE = 6.944;              // E = 1 MPa in lattice units of the paper scene
constexpr double kShear = 4.17e-3 / NY;

struct ShapeRow { double r1, r2; };
ShapeRow shape(double alpha) {
  if (alpha < 0.5) return {10.0, 4.0};
  if (alpha < 0.7) return {8.74, 5.46};
  if (alpha < 0.9) return {7.94, 6.34};
  return {7.48, 7.48};
}

const PackingResult& packing(double alpha) {
  static std::map<double, PackingResult> cache;
  auto it = cache.find(alpha);
  if (it == cache.end()) {
    PackingSpec sp;
    sp.box = {NX, NY, NZ};
    sp.r1 = shape(alpha).r1;
    sp.r2 = shape(alpha).r2;
    sp.n = kN;
    it = cache.emplace(alpha, pack_spheroids(sp)).first;
  }
  return it->second;
}

void load(Particles& p, double alpha, double inflate) {
  const PackingResult& r = packing(alpha);
  for (std::size_t i = 0; i < r.x.size(); ++i)
    p.add(r.x[i], r.q[i], shape(alpha).r1 * inflate, shape(alpha).r2 * inflate, 1.2);
  for (std::size_t i = 0; i < p.size() && !getenv("LBDEM_BENCH_REST"); ++i) {
    p.vx[i] = kShear * (p.y[i] - 0.5 * NY);
    p.wz[i] = -0.5 * kShear;
  }
}

DemParams paper_dem() {
  DemParams d;
  d.E = kE;
  d.box = {NX, NY, NZ};
  d.wall_u_bottom = -0.5 * kShear * NY;
  d.wall_u_top = 0.5 * kShear * NY;
  return d;
}

void BM_NarrowPhase(benchmark::State& st, double alpha) {
  const ShapeRow s = shape(alpha);
  std::mt19937_64 g(1);
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(0.9, 1.1);
  // Pairs near contact: random orientations, centre distance around the tangency.
  std::vector<dem::Spheroid> A, B;
  int touching = 0;
  while (A.size() < 4096) {
    const Eigen::Vector3d dir = Eigen::Vector3d(N(g), N(g), N(g)).normalized();
    dem::Spheroid a{Eigen::Vector3d::Zero(), Eigen::Quaterniond(N(g), N(g), N(g), N(g)).normalized().toRotationMatrix(), s.r1, s.r2};
    dem::Spheroid b{Eigen::Vector3d::Zero(), Eigen::Quaterniond(N(g), N(g), N(g), N(g)).normalized().toRotationMatrix(), s.r1, s.r2};
    double lo = 0, hi = 3 * std::max(s.r1, s.r2);
    for (int it = 0; it < 40; ++it) {
      b.x = 0.5 * (lo + hi) * dir;
      (dem::contact_spheroids(a, b).touching ? lo : hi) = 0.5 * (lo + hi);
    }
    b.x = 0.5 * (lo + hi) * U(g) * dir;
    touching += dem::contact_spheroids(a, b).touching;
    A.push_back(a);
    B.push_back(b);
  }
  double sink = 0;
  for (auto _ : st)
    for (std::size_t k = 0; k < A.size(); ++k) sink += dem::contact_spheroids(A[k], B[k]).delta;
  benchmark::DoNotOptimize(sink);
  st.counters["pairs_per_s"] = benchmark::Counter(double(A.size()) * st.iterations(), benchmark::Counter::kIsRate);
  st.counters["touching_fraction"] = double(touching) / A.size();
}

void BM_DemStep(benchmark::State& st, double alpha) {
  omp_set_num_threads(int(st.range(0)));
  Particles p;
  load(p, alpha, 1.02);
  Dem d(p, paper_dem());
  d.advance(1.0);
  long contacts = 0, steps = 0;
  for (auto _ : st) {
    d.advance(1.0);
    contacts += long(d.contacts().size());
    ++steps;
  }
  st.counters["particles_per_s"] = benchmark::Counter(double(p.size()) * steps, benchmark::Counter::kIsRate);
  st.counters["contacts"] = double(contacts) / steps;
  st.counters["pairs_in_list"] = double(d.pair_count());
}

void BM_CoupledStepWithDem(benchmark::State& st, double alpha) {
  omp_set_num_threads(int(st.range(0)));
  FluidParams fp = couette_params(NX, NY, NZ, 1.0, kShear);
  Fluid<double> fl(fp), plain(fp);
  fl.initialise([](int, int y, int) { return couette_state(y, NY, kShear); });
  plain.initialise([](int, int y, int) { return couette_state(y, NY, kShear); });
  Particles p;
  load(p, alpha, 1.0);
  ParticleCoupling<double> c(fl, p);
  Dem d(p, paper_dem());
  c.set_dem(&d);
  c.step(); c.step();
  const double dem0 = d.seconds();
  const bench::Interleaved ti = bench::time_interleaved(st, [&] { c.step(); }, [&] { plain.step(); });
  const double t_c = ti.coupled, t_f = ti.plain;
  const long steps = ti.steps;
  const double cells = double(NX) * NY * NZ;
  st.counters["MLUPS"] = cells * steps / t_c / 1e6;
  st.counters["cost_vs_fluid"] = t_c / t_f;
  st.counters["dem_share"] = (d.seconds() - dem0) / t_c;
  st.counters["particles"] = double(p.size());
}

void BM_Pack(benchmark::State& st, double alpha) {
  omp_set_num_threads(int(st.range(0)));
  PackingResult r;
  for (auto _ : st) {
    PackingSpec sp;
    sp.box = {NX, NY, NZ};
    sp.r1 = shape(alpha).r1;
    sp.r2 = shape(alpha).r2;
    sp.n = kN;
    r = pack_spheroids(sp);
  }
  st.counters["phi"] = r.phi;
  st.counters["ok"] = r.ok;
  st.counters["sweeps"] = double(r.sweeps);
}

}  // namespace

int main(int argc, char** argv) {
  for (double alpha : {0.4, 1.0}) {
    const std::string tag = "/alpha:" + std::to_string(alpha).substr(0, 3);
    benchmark::RegisterBenchmark(("narrow_phase" + tag).c_str(), BM_NarrowPhase, alpha)->Unit(benchmark::kMicrosecond);
  }
  for (double alpha : {0.4, 0.6, 0.8, 1.0}) {
    const std::string tag = "/alpha:" + std::to_string(alpha).substr(0, 3);
    benchmark::RegisterBenchmark(("pack_phi0.40" + tag).c_str(), BM_Pack, alpha)
        ->Arg(2)->ArgName("threads")->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);
  }
  for (double alpha : {0.4, 1.0}) {
    const std::string tag = "/alpha:" + std::to_string(alpha).substr(0, 3);
    benchmark::RegisterBenchmark(("dem_step_phi0.40" + tag).c_str(), BM_DemStep, alpha)
        ->Arg(2)->Arg(1)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("coupled_step_dem_phi0.40" + tag).c_str(), BM_CoupledStepWithDem, alpha)
        ->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
