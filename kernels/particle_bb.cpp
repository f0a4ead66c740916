#include "particle_bb.hpp"

#include "particle_map.hpp"

namespace lbdem {

template <class T>
void particle_bounce_back(T* __restrict f, const Shape& s, bool periodic_y, Layout layout,
                          LinkView L, RigidView p, double* __restrict out, bool galilean) {
  using namespace d3q15;
  const long cells = s.cells, sx = s.sx, sxy = s.sxy;
  const double Lx = s.nx, Lz = s.nz, Ly = periodic_y ? s.ny : 1e300;
  const long n = L.n;
  const long* cell = L.cell;
  const int *xyz = L.xyz, *dir = L.dir, *pid = L.particle;
  LBDEM_FOR
  for (long k = 0; k < n; ++k) {
    const int i = dir[k], q = pid[k];
    const double bx = xyz[3 * k] + 0.5 + 0.5 * cx[i];
    const double by = xyz[3 * k + 1] + 0.5 + 0.5 * cy[i];
    const double bz = xyz[3 * k + 2] + 0.5 + 0.5 * cz[i];
    const double rx = min_image(bx - p.x[q], Lx), ry = min_image(by - p.y[q], Ly), rz = min_image(bz - p.z[q], Lz);
    const double ux = p.vx[q] + p.wy[q] * rz - p.wz[q] * ry;
    const double uy = p.vy[q] + p.wz[q] * rx - p.wx[q] * rz;
    const double uz = p.vz[q] + p.wx[q] * ry - p.wy[q] * rx;
    long o, in;
    link_positions(layout, cells, cell[k], i, cx[i] + sx * cy[i] + sxy * cz[i], o, in);
    double Fx, Fy, Fz;
    bounce_link(f, o, in, i, ux, uy, uz, Fx, Fy, Fz, galilean);
    double* r = out + 6 * k;
    r[0] = Fx; r[1] = Fy; r[2] = Fz; r[3] = rx; r[4] = ry; r[5] = rz;
  }
}

template void particle_bounce_back<double>(double*, const Shape&, bool, Layout, LinkView, RigidView, double*, bool);
template void particle_bounce_back<float>(float*, const Shape&, bool, Layout, LinkView, RigidView, double*, bool);

}  // namespace lbdem
