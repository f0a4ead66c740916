#include "particle_change.hpp"

namespace lbdem {

template <class T>
void cover_uncover(T* __restrict f, const Shape& s, bool periodic_y, bool first, bool extrapolate,
                   const ChangedCell* cells, long n, RigidView p, double* out) {
  using namespace d3q15;
  const Shape sh = s;
  const exec::Raw<const ChangedCell> cc{cells};
  const exec::Raw<double> o{out};
  const double Lx = s.nx, Ly = periodic_y ? s.ny : 1e300, Lz = s.nz;
  LBDEM_FOR
  for (long k = 0; k < n; ++k) {
    const ChangedCell m = cc.p[k];
    const long cells_q = sh.cells;
    const long c = sh.idx(m.x, m.y, m.z);
    double J[3] = {0, 0, 0}, R[3] = {0, 0, 0};
    const int i = change_particle(m, first);
    if (i >= 0) {  // lever arm: cell centre - particle centre at minimum image
      R[0] = min_image(m.x + 0.5 - p.x[i], Lx);
      R[1] = min_image(m.y + 0.5 - p.y[i], Ly);
      R[2] = min_image(m.z + 0.5 - p.z[i], Lz);
    }
    if (m.before < 0 && !first) {  // newly covered: its momentum goes to the particle
      for (int q = 0; q < Q; ++q) {
        const double fq = double(f[q * cells_q + c]);
        J[0] += fq * cx[q]; J[1] += fq * cy[q]; J[2] += fq * cz[q];
      }
    }
    if (m.now < 0) {  // uncovered: refill at the surface velocity of the particle it left
      double rho = 0, neq[Q] = {};
      int count = 0;
      for (int q = 1; q < Q; ++q) {
        if (!((m.fluid_nb >> q) & 1u)) continue;
        int X = m.x + cx[q], Y = m.y + cy[q], Z = m.z + cz[q];
        X = X < 0 ? X + sh.nx : (X >= sh.nx ? X - sh.nx : X);
        Y = Y < 0 ? Y + sh.ny : (Y >= sh.ny ? Y - sh.ny : Y);  // only periodic y reaches here
        Z = Z < 0 ? Z + sh.nz : (Z >= sh.nz ? Z - sh.nz : Z);
        const long cn = sh.idx(X, Y, Z);
        double r = 1, jx = 0, jy = 0, jz = 0;
        for (int a = 0; a < Q; ++a) {
          const double fa = double(f[a * cells_q + cn]);
          r += fa;
          jx += fa * cx[a]; jy += fa * cy[a]; jz += fa * cz[a];
        }
        rho += r;
        ++count;
        if (extrapolate) {  // the neighbour's f - f_eq(rho_n, u_n) (shifted populations)
          const double ux = jx / r, uy = jy / r, uz = jz / r;
          for (int a = 0; a < Q; ++a)
            neq[a] += double(f[a * cells_q + cn]) -
                      equilibrium_shifted<double>(a, r - 1, r, ux, uy, uz, ux * ux + uy * uy + uz * uz);
        }
      }
      rho = count ? rho / count : 1.0;
      if (count)
        for (int a = 0; a < Q; ++a) neq[a] /= count;
      const int b = m.before;
      const double ux = p.vx[b] + (p.wy[b] * R[2] - p.wz[b] * R[1]);
      const double uy = p.vy[b] + (p.wz[b] * R[0] - p.wx[b] * R[2]);
      const double uz = p.vz[b] + (p.wx[b] * R[1] - p.wy[b] * R[0]);
      const double usq = ux * ux + uy * uy + uz * uz;
      for (int a = 0; a < Q; ++a)
        f[a * cells_q + c] = T(equilibrium_shifted<double>(a, rho - 1, rho, ux, uy, uz, usq) + neq[a]);
      J[0] = -rho * ux; J[1] = -rho * uy; J[2] = -rho * uz;
    }
    double* out_k = o.p + 6 * k;
    out_k[0] = J[0]; out_k[1] = J[1]; out_k[2] = J[2];
    out_k[3] = R[1] * J[2] - R[2] * J[1];
    out_k[4] = R[2] * J[0] - R[0] * J[2];
    out_k[5] = R[0] * J[1] - R[1] * J[0];
  }
}

template void cover_uncover<double>(double*, const Shape&, bool, bool, bool, const ChangedCell*, long, RigidView, double*);
template void cover_uncover<float>(float*, const Shape&, bool, bool, bool, const ChangedCell*, long, RigidView, double*);

}  // namespace lbdem
