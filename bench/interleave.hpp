// Interleaved timing of a coupled step pair against a plain fluid step pair on a
// second lattice (the same machine state for both), for cost_vs_fluid counters.
#pragma once

#include <benchmark/benchmark.h>

#include <chrono>

namespace lbdem::bench {

struct Interleaved {
  double coupled = 0, plain = 0;  // seconds
  long steps = 0;
};

// Each benchmark iteration times two calls of coupled_step() (the measured work)
// and, with the timer paused, two of plain_step().
template <class Coupled, class Plain>
Interleaved time_interleaved(benchmark::State& st, Coupled&& coupled_step, Plain&& plain_step) {
  using clk = std::chrono::steady_clock;
  Interleaved r;
  for (auto _ : st) {
    const auto t0 = clk::now();
    coupled_step(); coupled_step();
    const auto t1 = clk::now();
    st.PauseTiming();
    plain_step(); plain_step();
    const auto t2 = clk::now();
    st.ResumeTiming();
    r.coupled += std::chrono::duration<double>(t1 - t0).count();
    r.plain += std::chrono::duration<double>(t2 - t1).count();
    r.steps += 2;
  }
  return r;
}

}  // namespace lbdem::bench
