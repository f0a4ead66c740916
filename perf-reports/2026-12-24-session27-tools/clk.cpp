// Core clock probe: a chain of dependent adds (1 cycle each), on each of 2 threads.
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <omp.h>
int main() {
  const long N = 50'000'000;  // iterations of 10 adds
  double ghz[2] = {0, 0};
#pragma omp parallel num_threads(2)
  {
    std::uint64_t x = 0;
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < N; ++i)
      asm volatile("add $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\t"
                   "add $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0" : "+r"(x));
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ghz[omp_get_thread_num()] = 10.0 * N / s / 1e9;
  }
  std::printf("GHz %.2f %.2f\n", ghz[0], ghz[1]);
}
