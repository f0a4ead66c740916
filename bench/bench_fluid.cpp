// Fluid kernel throughput against the same-pattern memory ceiling, measured in
// the same process. Counters: MLUPS, GBps (scheme bytes/cell x MLUPS) and
// roofline = MLUPS / highest ceiling MLUPS of the same precision, grid and
// thread count measured earlier in this run (median over its repetitions).
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "bench/ceiling.hpp"
#include "core/fluid.hpp"

namespace {

using namespace lbdem;
using clk = std::chrono::steady_clock;

struct Grid { const char* name; int nx, ny, nz; };
const Grid kGrids[] = {{"128^3", 128, 128, 128}, {"paper300x100x100", 300, 100, 100}};

// (precision bytes, grid, threads) -> ceiling MLUPS samples per pattern
std::map<std::tuple<int, int, int>, std::map<int, std::vector<double>>> g_ceiling;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}
double best_ceiling(int bytes, int grid, int threads) {
  double best = 0;
  for (auto& [pat, v] : g_ceiling[{bytes, grid, threads}]) best = std::max(best, median(v));
  return best;
}

template <class T>
void BM_Ceiling(benchmark::State& st, bench::CeilingPattern pat, int grid, int threads) {
  omp_set_num_threads(threads);
  const Grid& g = kGrids[grid];
  const Shape s = make_shape(g.nx, g.ny, g.nz, 64 / sizeof(T));
  const long n = (s.interior() / 512) * 512;  // same cell count as the kernel (to 512)
  AlignedBuffer<T> a(s.size()), b(s.size());
  double seconds = 0;
  long sweeps = 0;
  for (auto _ : st) {
    const auto t0 = clk::now();
    switch (pat) {
      case bench::CeilingPattern::InPlace: bench::ceiling_in_place(a.data(), s.cells, n); break;
      case bench::CeilingPattern::Copy: bench::ceiling_copy(a.data(), b.data(), s.cells, n); break;
      case bench::CeilingPattern::CopyNT:
#ifdef LBDEM_HAVE_NT_CEILING
        bench::ceiling_copy_nt(a.data(), b.data(), s.cells, n);
#endif
        break;
      case bench::CeilingPattern::AAPattern: bench::ceiling_aa_pattern(a.data(), s); break;
      case bench::CeilingPattern::PullPattern: bench::ceiling_pull_pattern(a.data(), b.data(), s); break;
    }
    seconds += std::chrono::duration<double>(clk::now() - t0).count();
    ++sweeps;
    benchmark::DoNotOptimize(a.data());
    benchmark::ClobberMemory();
  }
  const bool lattice = pat == bench::CeilingPattern::AAPattern || pat == bench::CeilingPattern::PullPattern;
  const double cells_per_sweep = lattice ? double(s.interior()) * (pat == bench::CeilingPattern::AAPattern ? 2 : 1) : double(n);
  const double mlups = cells_per_sweep * sweeps / seconds / 1e6;
  const bool three = pat == bench::CeilingPattern::Copy || pat == bench::CeilingPattern::PullPattern;
  const double bpc = (three ? 3.0 : 2.0) * d3q15::Q * sizeof(T);
  g_ceiling[{int(sizeof(T)), grid, threads}][int(pat)].push_back(mlups);
  st.counters["MLUPS"] = mlups;
  st.counters["GBps"] = mlups * bpc / 1e3;
}

// mode 0: bulk stream+collide kernel only; mode 1: whole fluid step (walls, ghosts)
template <class T>
void BM_Fluid(benchmark::State& st, Scheme scheme, int mode, int grid, int threads) {
  omp_set_num_threads(threads);
  const Grid& g = kGrids[grid];
  FluidParams p;
  p.nx = g.nx; p.ny = g.ny; p.nz = g.nz; p.tau = 1.0; p.scheme = scheme;
  p.u_bottom = {-2e-3, 0, 0}; p.u_top = {2e-3, 0, 0};
  Fluid<T> fl(p);
  fl.initialise([&](int, int y, int) {
    CellState c;
    c.u[0] = 4e-3 * ((y + 0.5) / g.ny - 0.5);
    return c;
  });
  const Shape s = fl.shape();
  AlignedBuffer<T> other(scheme == Scheme::Pull && mode == 0 ? s.size() : 0);
  double seconds = 0;
  long updates = 0;
  for (auto _ : st) {
    const auto t0 = clk::now();
    if (mode == 1) {
      fl.step();
      fl.step();
    } else if (mode == 2) {
      stream_collide_aa_even<T, false>(fl.populations(), s, fl.bgk());
      stream_collide_aa_even<T, false>(fl.populations(), s, fl.bgk());
    } else if (mode == 3) {
      stream_collide_aa_odd<T, false>(fl.populations(), s, fl.bgk());
      stream_collide_aa_odd<T, false>(fl.populations(), s, fl.bgk());
    } else if (scheme == Scheme::AA) {
      stream_collide_aa_even<T, false>(fl.populations(), s, fl.bgk());
      stream_collide_aa_odd<T, false>(fl.populations(), s, fl.bgk());
    } else {
      stream_collide_pull<T, false>(fl.populations(), other.data(), s, fl.bgk());
      stream_collide_pull<T, false>(other.data(), fl.populations(), s, fl.bgk());
    }
    seconds += std::chrono::duration<double>(clk::now() - t0).count();
    updates += 2 * s.interior();
  }
  const double mlups = double(updates) / seconds / 1e6;
  st.counters["MLUPS"] = mlups;
  st.counters["GBps"] = mlups * bytes_per_cell(scheme, sizeof(T)) / 1e3;
  const double c = best_ceiling(int(sizeof(T)), grid, threads);
  if (c > 0) st.counters["roofline"] = mlups / c;
}

template <class T>
const char* prec() { return sizeof(T) == 8 ? "double" : "float"; }

template <class T>
void register_all(int grid, int threads) {
  const std::string tag = std::string("/") + prec<T>() + "/" + kGrids[grid].name + "/threads:" +
                          std::to_string(threads);
  auto reg = [](const std::string& name, auto fn) {
    benchmark::RegisterBenchmark(name.c_str(), fn)->UseRealTime()->Unit(benchmark::kMillisecond)
        ->MinTime(0.5);
  };
  reg("ceiling_in_place" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::InPlace, grid, threads); });
  reg("ceiling_copy" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::Copy, grid, threads); });
#ifdef LBDEM_HAVE_NT_CEILING
  reg("ceiling_copy_nt" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::CopyNT, grid, threads); });
#endif
  reg("ceiling_aa_pattern" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::AAPattern, grid, threads); });
  reg("ceiling_pull_pattern" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::PullPattern, grid, threads); });
  reg("kernel_aa_even_only" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 2, grid, threads); });
  reg("kernel_aa_odd_only" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 3, grid, threads); });
  reg("kernel_aa" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 0, grid, threads); });
  reg("kernel_pull" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::Pull, 0, grid, threads); });
  reg("step_aa" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 1, grid, threads); });
  reg("step_pull" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::Pull, 1, grid, threads); });
}

}  // namespace

int main(int argc, char** argv) {
  for (int grid : {1, 0})
    for (int threads : {2, 1}) {
      register_all<double>(grid, threads);
      register_all<float>(grid, threads);
    }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
