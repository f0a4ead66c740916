// Where the boundary entries' loads and stores land relative to the sweep order.
#include <omp.h>
#include <cstdio>
#include <map>
#include <set>
#include <vector>
#include "bench/placement.hpp"
#include "core/coupling.hpp"
using namespace lbdem;
int main(int argc, char** argv) {
  const double alpha = argc > 1 ? atof(argv[1]) : 0.4;
  const int NX = 300, NY = 100, NZ = 100;
  const double kShear = 4.17e-3 / NY;
  Fluid<double> fl(couette_params(NX, NY, NZ, 1.0, kShear));
  fl.initialise([&](int, int y, int) { return couette_state(y, NY, kShear); });
  Particles p;
  bench::place(p, alpha, 0.4, 7, NX, NY, NZ);
  ParticleCoupling<double> c(fl, p);
  c.step(); c.step();
  const Shape& s = fl.shape();
  auto recs = c.entry_records();
  printf("entries %zu\n", recs.size());
  // per layout: for each row r (sweep order y + ny z), distinct target lines by the
  // row R whose sweep last touched them this step: R <= r (past) or R > r (future)
  for (int lay = 0; lay < 2; ++lay) {  // 0 even, 1 odd
    std::map<long, std::set<long>> store_lines;  // row -> lines
    long links = 0, fut_links = 0, plane_back = 0;
    std::set<long> fut_all;
    long fut_lines = 0, past_far_lines = 0, near_lines = 0;
    std::map<long, std::set<long>> fut_by_row, far_by_row, near_by_row;
    for (auto& e : recs) {
      const int y = int(e.row % NY), z = int(e.row / NY);
      const long n = s.idx(e.x, y, z);
      for (int i = 1; i < 15; ++i) if (e.mask >> i & 1) {
        ++links;
        const int j = d3q15::opposite(i);
        long tgt; int dy = d3q15::cy[i], dz = d3q15::cz[i];
        // even: store slot i at n + c_i (touched by row of n + c_i's sweep);
        // odd: store slot j at n (touched by the sweep of row n - c_j = n + c_i)
        if (lay == 0) tgt = long(i) * s.cells + n + s.off(i);
        else tgt = long(j) * s.cells + n;
        const long line = tgt / 8;
        const int yR = y + dy, zR = z + dz;
        const long R = long(yR) + long(NY) * zR;  // (wall ghost rows: yR -1 or NY)
        if (R > e.row) { fut_by_row[e.row].insert(line); ++fut_links; }
        else if (R < e.row - 1) far_by_row[e.row].insert(line);
        else near_by_row[e.row].insert(line);
      }
    }
    for (auto& [r, l] : fut_by_row) fut_lines += l.size();
    for (auto& [r, l] : far_by_row) past_far_lines += l.size();
    for (auto& [r, l] : near_by_row) near_lines += l.size();
    printf("%s: links %ld, to future rows %ld; distinct store lines per row summed: future %ld, past (>1 row back) %ld, own/prev row %ld; rows with future lines %zu\n",
           lay ? "odd" : "even", links, fut_links, fut_lines, past_far_lines, near_lines, fut_by_row.size());
  }
}
