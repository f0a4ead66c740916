#include "particle_bb.hpp"


namespace lbdem {

template <class T>
void particle_bounce_back(T* __restrict f, const Shape& s, bool periodic_y, Layout layout,
                          LinkView L, RigidView p, double* __restrict out, bool galilean, long k0,
                          long k1) {
  const long cells = s.cells, sx = s.sx, sxy = s.sxy;
  const double Lx = s.nx, Lz = s.nz, Ly = periodic_y ? s.ny : 1e300;
  if (k1 < 0) k1 = L.n;
  LBDEM_FOR
  for (long k = k0; k < k1; ++k)
    particle_link(f, cells, sx, sxy, Lx, Ly, Lz, layout, L, p, galilean, k, out);
}

template void particle_bounce_back<double>(double*, const Shape&, bool, Layout, LinkView, RigidView, double*, bool, long, long);
template void particle_bounce_back<float>(float*, const Shape&, bool, Layout, LinkView, RigidView, double*, bool, long, long);

}  // namespace lbdem
