// Fluid kernel throughput against the memory ceiling of the same precision,
// grid and thread count. Counters: MLUPS, GBps (scheme bytes/cell x MLUPS),
// ceiling_MLUPS (highest of the in-place, in-place with prefetch, AA-pattern and
// non-temporal copy ceilings, in blocks alternated with the kernel's, on its own
// populations: BlockCeiling; which one in ceiling_pattern) and roofline = MLUPS / that.
// The ceiling_* benchmarks give each pattern on its own for the report table.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <string>
#include <vector>

#include "bench/ceiling.hpp"
#include "core/checkpoint.hpp"
#include "core/fluid.hpp"
#include "core/step_chooser.hpp"

namespace {

using namespace lbdem;
using clk = std::chrono::steady_clock;

struct Grid { const char* name; int nx, ny, nz; };
const Grid kGrids[] = {{"128^3", 128, 128, 128}, {"paper300x100x100", 300, 100, 100}};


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
      case bench::CeilingPattern::InPlacePrefetch: bench::ceiling_in_place_prefetch(a.data(), s.cells, n); break;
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
  st.counters["MLUPS"] = mlups;
  st.counters["GBps"] = mlups * bpc / 1e3;
}

// Ceilings measured beside the kernel, so that the roofline is a ratio taken in
// the same seconds (memory bandwidth here drifts by tens of percent within
// minutes), and each in its steady state. The kernel runs in blocks of kBlock
// iterations (one iteration: both AA steps, two sweeps of the grid); after each
// block every pattern runs kBlock sweep pairs on the kernel's own populations,
// forward then inverse (bench/ceiling.hpp), which leaves them as they were. Of
// each block, the kernel's and each pattern's first kDrop iterations are not
// counted: on the development VM the first sweeps after a change of access
// pattern or array run slower, and by different amounts for a pure memory pass and
// a kernel that computes. A run sweeps one array in one way for thousands of steps,
// so the steady states are what it sees. (Until 2026-12-25 one pass of each pattern,
// on arrays of its own, followed every kernel iteration: the ceilings paid the
// switch on every sweep and the kernel on fewer, and the roofline read up to ~10 %
// high in the fast state: perf-reports/2026-12-25-session34-ceiling-14-arrays.md.)
// The non-temporal copy is the one pattern that needs a second grid: it copies the
// populations there and back.
constexpr int kBlock = 6, kDrop = 2;
template <class T>
struct BlockCeiling {
  explicit BlockCeiling(const Shape& s) : s(s), e(s.size()) {
    for (long i = 0; i < s.size(); ++i) e[i] = T(0);
  }
  void block(T* f) {
    const long n = (s.interior() / 512) * 512;
    auto timed = [](int k, double& acc, auto fn) {
      const auto t0 = clk::now();
      fn();
      if (k >= kDrop) acc += std::chrono::duration<double>(clk::now() - t0).count();
    };
#ifdef LBDEM_HAVE_NT_CEILING
    for (int k = 0; k < kBlock; ++k)
      timed(k, t_nt, [&] {
        bench::ceiling_copy_nt(f, e.data(), s.cells, n);
        bench::ceiling_copy_nt(e.data(), f, s.cells, n);
      });
#endif
    for (int k = 0; k < kBlock; ++k)
      timed(k, t_in_place, [&] {
        bench::ceiling_in_place<T, false>(f, s.cells, n);
        bench::ceiling_in_place<T, true>(f, s.cells, n);
      });
    for (int k = 0; k < kBlock; ++k)
      timed(k, t_pf, [&] {
        bench::ceiling_in_place_prefetch<T, false>(f, s.cells, n);
        bench::ceiling_in_place_prefetch<T, true>(f, s.cells, n);
      });
    for (int k = 0; k < kBlock; ++k)
      timed(k, t_aa, [&] {  // even and odd sweep, then both undone
        bench::ceiling_aa_pattern<T, false>(f, s);
        bench::ceiling_aa_pattern<T, true>(f, s);
      });
    kept += kBlock - kDrop;
  }
  // Each pattern over its counted sweeps: in place, AA pattern, in place with
  // prefetch, non-temporal copy (0 where not built).
  std::array<double, 4> mlups() const {
    const long n = (s.interior() / 512) * 512;
    return {2.0 * n * kept / t_in_place / 1e6, 4.0 * s.interior() * kept / t_aa / 1e6,
            2.0 * n * kept / t_pf / 1e6, t_nt > 0 ? 2.0 * n * kept / t_nt / 1e6 : 0.0};
  }
  double best_mlups() const {  // highest of the patterns
    const std::array<double, 4> m = mlups();
    return *std::max_element(m.begin(), m.end());
  }
  // Which pattern gave best_mlups, as a counter: 0 in place, 1 AA pattern, 2 in
  // place with prefetch, 3 non-temporal copy.
  double best_pattern() const {
    const std::array<double, 4> m = mlups();
    return double(std::max_element(m.begin(), m.end()) - m.begin());
  }
  Shape s;
  AlignedBuffer<T> e;  // the non-temporal copy's second grid
  double t_in_place = 0, t_aa = 0, t_nt = 0, t_pf = 0;
  long kept = 0;  // counted sweep pairs of each pattern
};

// The benchmarks' channel: tau = 1, walls at -/+ 2e-3 (the shear rate 4e-3 / ny),
// started from the Couette profile between them (core/fluid.hpp).
template <class T>
Fluid<T> channel(int nx, int ny, int nz, Scheme scheme) {
  FluidParams p = couette_params(nx, ny, nz, 1.0, 4e-3 / ny);
  p.scheme = scheme;
  Fluid<T> fl(p);
  fl.initialise([&](int, int y, int) { return couette_state(y, ny, 4e-3 / ny); });
  return fl;
}

// mode 0: bulk stream+collide kernel only; 1: whole fluid step (walls, ghosts);
// 2 / 3: AA even / odd kernel alone (diagnostics); 4: Fluid::step_pair, both AA
// steps in one sweep with walls and ghosts (the populations cross memory once per
// two updates: GBps counts the bytes each update moves, half of kernel_aa's);
// 5: what `lbdem run` does without particles (lattice.temporal_blocking = auto):
// StepChooser picks the pair or two single steps from timed trials (its first
// trial is inside the timed loop; GBps counts each update's bytes as it ran)
template <class T>
void BM_Fluid(benchmark::State& st, Scheme scheme, int mode, int grid, int threads) {
  omp_set_num_threads(threads);
  const Grid& g = kGrids[grid];
  Fluid<T> fl = channel<T>(g.nx, g.ny, g.nz, scheme);
  const Shape s = fl.shape();
  AlignedBuffer<T> other(scheme == Scheme::Pull && mode == 0 ? s.size() : 0);
  BlockCeiling<T> ceiling(s);
  StepChooser chooser(StepChooser::Mode::Auto);
  double seconds = 0, all_seconds = 0;
  long updates = 0, all_updates = 0, iter = 0;
  for (auto _ : st) {
    const auto t0 = clk::now();
    if (mode == 5) {
      chooser.two_steps(fl);
    } else if (mode == 1) {
      fl.step();
      fl.step();
    } else if (mode == 4) {
      fl.step_pair();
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
    const auto t1 = clk::now();
    // counted: the iterations past the first kDrop of each block (BlockCeiling)
    if (iter % kBlock >= kDrop) {
      seconds += std::chrono::duration<double>(t1 - t0).count();
      updates += 2 * s.interior();
    }
    all_seconds += std::chrono::duration<double>(t1 - t0).count();
    all_updates += 2 * s.interior();
    if (++iter % kBlock == 0) {
      st.PauseTiming();
      ceiling.block(fl.populations());
      st.ResumeTiming();
    }
  }
  if (updates == 0) { seconds = all_seconds; updates = all_updates; }  // a trial run shorter than a block
  if (ceiling.kept == 0) ceiling.block(fl.populations());
  const double mlups = double(updates) / seconds / 1e6;
  st.counters["MLUPS"] = mlups;
  const double paired = mode == 4 ? 1.0
                        : mode == 5 ? double(chooser.pair_steps()) / double(std::max(1L, chooser.pair_steps() + chooser.single_steps()))
                                    : 0.0;  // share of updates taken in pairs
  st.counters["GBps"] = mlups * bytes_per_cell(scheme, sizeof(T)) * (1.0 - 0.5 * paired) / 1e3;
  if (mode == 5) st.counters["paired"] = paired;
  const double c = ceiling.best_mlups();
  st.counters["ceiling_MLUPS"] = c;
  st.counters["ceiling_pattern"] = ceiling.best_pattern();
  st.counters["roofline"] = mlups / c;
  // each pattern's rate in its blocks (diagnostics: the AA pattern is the kernel's own
  // access pattern without arithmetic)
  const std::array<double, 4> each = ceiling.mlups();
  st.counters["ceil_in_place"] = each[0];
  st.counters["ceil_aa"] = each[1];
  st.counters["ceil_prefetch"] = each[2];
  st.counters["ceil_nt"] = each[3];
}

// The same kernels on a grid whose populations fit in a core's L2 (296 x 4 x 4:
// 0.7 MB in float, 1.4 MB in double), one thread, 50 step pairs per iteration:
// the core-bound rate, i.e. what the kernel reaches when memory is not the limit.
// Against it, a kernel on the paper grid that is far below its ceiling and near
// this rate is core-bound. Counter ns_per_line: per 64-byte line of cells (8
// doubles or 16 floats) and step. mode as in BM_Fluid (0, 2, 3).
template <class T>
void BM_FluidCore(benchmark::State& st, int mode) {
  omp_set_num_threads(1);
  Fluid<T> fl = channel<T>(296, 4, 4, Scheme::AA);
  const Shape s = fl.shape();
  constexpr int kPairs = 50;
  long updates = 0;
  const auto t0 = clk::now();
  for (auto _ : st) {
    for (int k = 0; k < kPairs; ++k) {
      if (mode != 3) stream_collide_aa_even<T, false>(fl.populations(), s, fl.bgk());
      if (mode == 2) stream_collide_aa_even<T, false>(fl.populations(), s, fl.bgk());
      if (mode != 2) stream_collide_aa_odd<T, false>(fl.populations(), s, fl.bgk());
      if (mode == 3) stream_collide_aa_odd<T, false>(fl.populations(), s, fl.bgk());
    }
    updates += 2L * kPairs * s.interior();
    benchmark::ClobberMemory();
  }
  const double seconds = std::chrono::duration<double>(clk::now() - t0).count();
  st.counters["MLUPS"] = double(updates) / seconds / 1e6;
  // lines of the bulk sweep (whole vectors of nxv cells)
  const double lines = double(updates) * s.nxv / s.nx / (64 / sizeof(T));
  st.counters["ns_per_line"] = seconds * 1e9 / lines;
}

// The AA step pair (even + odd kernels) on the present population layout
// (RowLayout::Tight, kernels/shape.hpp) and on the layout before it
// (RowLayout::SharedLead, one line per row more on the paper grid), alternated in the same process on two copies of the same
// channel state: counters MLUPS (present), legacy_MLUPS and speedup (legacy time
// over present time). The kernels are the same code; only the strides differ.
template <class T>
void BM_LayoutGain(benchmark::State& st, int grid, int threads) {
  omp_set_num_threads(threads);
  const Grid& g = kGrids[grid];
  Fluid<T> fl = channel<T>(g.nx, g.ny, g.nz, Scheme::AA);
  const Shape s = fl.shape();
  const Shape o = make_shape(g.nx, g.ny, g.nz, 64 / int(sizeof(T)), -1, RowLayout::SharedLead);
  AlignedBuffer<T> a(s.size()), b(o.size());
  copy_used_cells(fl.populations(), s, a.data(), s);
  copy_used_cells(fl.populations(), s, b.data(), o);
  double t_new = 0, t_old = 0;
  long pairs = 0;
  auto pair = [&](T* f, const Shape& sh) {
    const auto t0 = clk::now();
    stream_collide_aa_even<T, false>(f, sh, fl.bgk());
    stream_collide_aa_odd<T, false>(f, sh, fl.bgk());
    return std::chrono::duration<double>(clk::now() - t0).count();
  };
  for (auto _ : st) {
    if (pairs % 2 == 0) { t_new += pair(a.data(), s); t_old += pair(b.data(), o); }
    else { t_old += pair(b.data(), o); t_new += pair(a.data(), s); }
    ++pairs;
  }
  const double upd = 2.0 * s.interior() * pairs;
  st.counters["MLUPS"] = upd / t_new / 1e6;
  st.counters["legacy_MLUPS"] = upd / t_old / 1e6;
  st.counters["speedup"] = t_old / t_new;
  st.counters["row_lines"] = double(s.sx) / (64 / sizeof(T));
  st.counters["legacy_row_lines"] = double(o.sx) / (64 / sizeof(T));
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
  reg("ceiling_in_place_prefetch" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::InPlacePrefetch, grid, threads); });
  reg("ceiling_copy" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::Copy, grid, threads); });
#ifdef LBDEM_HAVE_NT_CEILING
  reg("ceiling_copy_nt" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::CopyNT, grid, threads); });
#endif
  reg("ceiling_aa_pattern" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::AAPattern, grid, threads); });
  reg("ceiling_pull_pattern" + tag, [=](benchmark::State& s) { BM_Ceiling<T>(s, bench::CeilingPattern::PullPattern, grid, threads); });
  reg("kernel_aa_layout_gain" + tag, [=](benchmark::State& s) { BM_LayoutGain<T>(s, grid, threads); });
  reg("kernel_aa_even_only" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 2, grid, threads); });
  reg("kernel_aa_odd_only" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 3, grid, threads); });
  reg("kernel_aa" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 0, grid, threads); });
  reg("kernel_pull" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::Pull, 0, grid, threads); });
  reg("step_aa" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 1, grid, threads); });
  reg("step_pull" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::Pull, 1, grid, threads); });
  reg("step_aa_pair" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 4, grid, threads); });
  reg("step_aa_auto" + tag, [=](benchmark::State& s) { BM_Fluid<T>(s, Scheme::AA, 5, grid, threads); });
}

template <class T>
void register_core() {
  const std::string tag = std::string("/") + prec<T>() + "/l2_296x4x4/threads:1";
  for (int mode : {0, 2, 3}) {
    const std::string name = std::string(mode == 0 ? "kernel_aa_core" : mode == 2 ? "kernel_aa_even_only_core" : "kernel_aa_odd_only_core") + tag;
    benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& s) { BM_FluidCore<T>(s, mode); })
        ->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.5);
  }
}

}  // namespace

namespace lbdem::bench {
void register_coupling_benchmarks();  // bench_coupling.cpp
}

int main(int argc, char** argv) {
  register_core<double>();
  register_core<float>();
  for (int grid : {1, 0})
    for (int threads : {2, 1}) {
      register_all<double>(grid, threads);
      register_all<float>(grid, threads);
    }
  // The particle mapping and the coupled step (map_particles, boundary_entries,
  // coupled_step*; also alone in lbdem-bench-coupling)
  lbdem::bench::register_coupling_benchmarks();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
