#include "particle_map.hpp"

namespace lbdem {

void map_particles_to_cells(int* __restrict owner, int nx, int ny, int nz, bool periodic_y,
                            SpheroidView p, BinView b) {
  const double Lx = nx, Lz = nz, Ly = periodic_y ? ny : 1e300;
  const double *px = p.x, *py = p.y, *pz = p.z, *R = p.R, *i1 = p.inv_r1sq, *i2 = p.inv_r2sq,
               *rm = p.rmax_sq;
  const int bin = b.bin, nbx = b.nbx, nby = b.nby;
  const int *start = b.start, *list = b.list;
  LBDEM_FOR2
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      const long row = long(nx) * (y + long(ny) * z);
      const int byz = (y / bin) * nbx + (z / bin) * nbx * nby;
      for (int x = 0; x < nx; ++x) {
        const int bidx = x / bin + byz;
        int own = -1;
        for (int k = start[bidx]; k < start[bidx + 1] && own < 0; ++k) {
          const int i = list[k];  // ascending: the first hit is the lowest index
          const double dx = min_image(x + 0.5 - px[i], Lx);
          const double dy = min_image(y + 0.5 - py[i], Ly);
          const double dz = min_image(z + 0.5 - pz[i], Lz);
          if (dx * dx + dy * dy + dz * dz >= rm[i]) continue;
          const double* r = R + 9 * i;  // body coordinates: R^T d
          const double bx = r[0] * dx + r[3] * dy + r[6] * dz;
          const double by = r[1] * dx + r[4] * dy + r[7] * dz;
          const double bz = r[2] * dx + r[5] * dy + r[8] * dz;
          if ((bx * bx + by * by) * i1[i] + bz * bz * i2[i] < 1.0) own = i;
        }
        owner[row + x] = own;
      }
    }
}

}  // namespace lbdem
