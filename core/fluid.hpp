// The D3Q15 fluid: owns the populations and applies one time step as an
// ordered list of kernel calls (bulk stream+collide, walls, periodic ghosts).
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "core/aligned_buffer.hpp"
#include "kernels/halo.hpp"
#include "kernels/moments.hpp"
#include "kernels/stream_collide.hpp"
#include "kernels/walls.hpp"

namespace lbdem {

struct FluidParams {
  int nx = 0, ny = 0, nz = 0;
  double tau = 1.0;
  Scheme scheme = Scheme::AA;
  bool walls = true;                     // walls at the y boundaries, else periodic y
  std::array<double, 3> u_bottom{}, u_top{};
  std::array<double, 3> force{};         // uniform Guo body force (lattice units)
};

struct Moments {
  std::vector<double> rho, u[3], sigma[6];  // interior SoA, index x + nx*(y + ny*z)
};

// Momentum-exchange force of the fluid on each wall, summed over `steps` steps.
struct WallForceSum {
  std::array<double, 3> bottom{}, top{};
  long steps = 0;
};

struct Health {
  bool ok = true;
  int x = -1, y = -1, z = -1;  // first bad cell (lowest y, z, then x)
  double rho_min = 0, rho_max = 0;
};

// Initial state at one cell: density, velocity and velocity gradient
// grad[3*a + b] = d u_b / d x_a (for the first-order non-equilibrium part).
struct CellState {
  double rho = 1;
  std::array<double, 3> u{};
  std::array<double, 9> grad{};
};
using InitField = std::function<CellState(int x, int y, int z)>;

// Plane Couette channel in lattice units: walls at y = 0 and y = ny move at
// -/+ shear * ny / 2 in x; the matching initial state u_x = shear (y - ny/2) with its
// velocity gradient (cell centres at y + 1/2).
inline FluidParams couette_params(int nx, int ny, int nz, double tau, double shear) {
  FluidParams p;
  p.nx = nx; p.ny = ny; p.nz = nz; p.tau = tau;
  p.u_bottom = {-shear * ny / 2.0, 0, 0};
  p.u_top = {shear * ny / 2.0, 0, 0};
  return p;
}
inline CellState couette_state(int y, int ny, double shear) {
  CellState c;
  c.u[0] = shear * (y + 0.5 - ny / 2.0);
  c.grad[3] = shear;  // du_x/dy
  return c;
}

template <class T>
class Fluid {
 public:
  explicit Fluid(const FluidParams& p);

  // f = f_eq(rho, u) + f_neq, f_neq_q = -3 tau w_q rho (c_qa c_qb - delta_ab/3) du_b/dx_a.
  void initialise(const InitField& field);
  // One time step; returns the layout the populations are left in, so that
  // further boundary passes (particles) can apply the same link rule.
  Layout step();
  // Two time steps (the same bits as step(); step()). From an even time with walls
  // in y and no particle links (host builds), both AA steps run in one sweep
  // (stream_collide_aa_pair: the grid crosses memory once per two steps);
  // otherwise two step() calls.
  Layout step_pair();
  bool pair_fused() const;  // whether step_pair() now takes the one-sweep path
  long time() const { return t_; }
  // Moments need the natural layout: AA has it after even time steps.
  bool moments_available() const { return p_.scheme == Scheme::Pull || t_ % 2 == 0; }
  void moments(Moments& m, bool stress = true);  // a copy (tests, small grids)
  // The same moments without a copy: views into the fluid's own moments buffer on
  // the host (interior-sized fields, index x + nx*(y + ny*z); sigma null without
  // stress), valid until the next moments(), moments_view() or total_mass() call.
  // The run loop samples through these, so a run holds its moments once.
  MomentsView moments_view(bool stress = true);
  Health check_density(double lo, double hi);
  WallForceSum take_wall_forces();  // sums since the previous call, then resets
  double total_mass();              // sum of rho over interior cells (needs moments_available)

  const FluidParams& params() const { return p_; }
  const Shape& shape() const { return s_; }
  T* populations() { return f_.data(); }
  std::size_t population_count() const { return f_.size(); }
  // Restart: the step counter (populations are restored through populations()).
  void set_time(long t) { t_ = t; wall_sum_ = {}; plain_even_ = true; }
  void upload() { f_.to_device(); }    // after host writes into populations()
  void download() { f_.to_host(); }    // before host reads of populations()
  const Bgk<T>& bgk() const { return bgk_; }
  // Particle links applied inside the AA kernels (null: plain fluid fast path).
  void set_fused_links(const FusedLinks* links) { fused_ = links; }
  // Host AA steps fold the x-periodic ghosts row by row inside the odd kernel and,
  // with walls, fill the z ghost planes row by row inside the even kernel (default),
  // or leave both to the global ghost passes (false); same bits.
  void set_row_fold(bool on) { row_fold_ = on; }

 private:
  void fill_ghosts_pull(bool with_force);
  void add_rows(AlignedBuffer<double>& rows, std::array<double, 3>& acc);
  void add_wall_sums(AlignedBuffer<double>& bottom, AlignedBuffer<double>& top);  // one step's rows, in order
  Periodicity periodicity() const { return {true, !p_.walls, true}; }

  FluidParams p_;
  Shape s_;
  Bgk<T> bgk_;
  bool forced_;
  AlignedBuffer<T> f_, g_;  // g_: second grid of the pull scheme
  AlignedBuffer<double> rows_bottom_, rows_top_;     // per-z-row wall forces
  AlignedBuffer<double> rows_bottom_even_, rows_top_even_;  // the same, even step of step_pair
  AlignedBuffer<double> mom_;                        // 10 interior fields (device-resident)
  AlignedBuffer<double> row_min_, row_max_;          // density scan per (y, z) row
  AlignedBuffer<int> row_bad_;
  WallForceSum wall_sum_;
  long t_ = 0;
  // the last even step was the plain one, or the state came from outside (set_time):
  // a fused odd step first fills the x = -1 ghosts (Fluid::step)
  bool plain_even_ = true;
  const FusedLinks* fused_ = nullptr;
  bool row_fold_ = true;
};

extern template class Fluid<double>;
extern template class Fluid<float>;

}  // namespace lbdem
