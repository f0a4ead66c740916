// Field and particle snapshots for ParaView: OUTDIR/fields/snap_NNNNNN.h5 (density,
// velocity, solid flag on the cell-centred grid; particles as points with their
// axis, quaternion and semi-axes) and OUTDIR/fields.xmf, an XDMF temporal
// collection over all snapshots, rewritten atomically after each one. Open
// fields.xmf in ParaView (XDMF reader); show the particles with Glyph (orient by
// `axis`) or the Ellipsoid/Tensor glyph from `shape_tensor`.
#pragma once

#include <string>
#include <vector>

#include "core/particles.hpp"

namespace lbdem {

class XdmfSeries {
 public:
  // dx in m; the grid has nx*ny*nz cells, cell centres at (i + 1/2) dx.
  // On a restart (t0 > 0) the snapshots of earlier steps (<= t0) stay in the index.
  XdmfSeries(std::string outdir, int nx, int ny, int nz, double dx, long t0, double dt, double shear_rate,
             std::size_t particles);
  // rho, ux, uy, uz: interior arrays (index x + nx*(y + ny*z)), lattice units;
  // solid: owner map (>= 0 inside a particle) or null. Velocities are written in m/s
  // (vel_scale = dx/dt); particles in m.
  void write(long step, double time_s, double strain, const double* rho, const double* const u[3], const int* solid,
             double vel_scale, const Particles& p);
  std::size_t count() const { return snaps_.size(); }

 private:
  void write_index() const;
  std::string dir_;
  int nx_, ny_, nz_;
  double dx_;
  struct Snap { std::string file; double time, strain; std::size_t np; };
  std::vector<Snap> snaps_;
};

}  // namespace lbdem
