// Time averages with an uncertainty from block averages (Flyvbjerg & Petersen
// 1989): the samples are cut into `blocks` consecutive blocks; the error is the
// standard deviation of the block means over sqrt(blocks - 1).
#pragma once

#include <cmath>
#include <vector>

namespace lbdem {

struct Estimate {
  double mean = 0, err = 0;
  long n = 0;
};

inline Estimate block_average(const std::vector<double>& x, int blocks = 8) {
  Estimate e;
  e.n = long(x.size());
  if (x.empty()) return e;
  double s = 0;
  for (double v : x) s += v;
  e.mean = s / double(x.size());
  const long per = long(x.size()) / blocks;
  if (per < 1) return e;
  std::vector<double> bm(blocks, 0.0);
  for (int b = 0; b < blocks; ++b) {
    for (long i = 0; i < per; ++i) bm[b] += x[b * per + i];
    bm[b] /= double(per);
  }
  double bmean = 0;
  for (double v : bm) bmean += v;
  bmean /= blocks;
  double var = 0;
  for (double v : bm) var += (v - bmean) * (v - bmean);
  var /= (blocks - 1);
  e.err = std::sqrt(var / blocks);
  return e;
}

}  // namespace lbdem
