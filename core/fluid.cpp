#include "core/fluid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lbdem {

using namespace d3q15;

template <class T>
Fluid<T>::Fluid(const FluidParams& p)
    : p_(p),
      s_(make_shape(p.nx, p.ny, p.nz, 64 / int(sizeof(T)))),
      bgk_{T(1.0 / p.tau), T(p.force[0]), T(p.force[1]), T(p.force[2])},
      forced_(p.force[0] != 0 || p.force[1] != 0 || p.force[2] != 0),
      f_(s_.size()),
      rows_bottom_(3 * std::size_t(p.nz)),
      rows_top_(3 * std::size_t(p.nz)),
      rows_bottom_even_(3 * std::size_t(p.nz)),
      rows_top_even_(3 * std::size_t(p.nz)),
      mom_(10 * std::size_t(s_.interior())),
      row_min_(std::size_t(p.ny) * p.nz),
      row_max_(std::size_t(p.ny) * p.nz),
      row_bad_(std::size_t(p.ny) * p.nz) {
  if (p.nx < 1 || p.ny < 2 || p.nz < 1) throw std::invalid_argument("Fluid: grid too small");
  if (!(p.tau > 0.5)) throw std::invalid_argument("Fluid: tau must exceed 1/2");
  if (p.scheme == Scheme::Pull) g_ = AlignedBuffer<T>(s_.size());
}

template <class T>
void Fluid<T>::initialise(const InitField& field) {
  const Shape& s = s_;
  const bool aa = p_.scheme == Scheme::AA;
  // Natural f_q(x) - w_q, computed for a block of 16 planes at a time and stored
  // from there, so that the start needs little more memory than the run. AA keeps
  // the natural layout at even times: each value goes to its own slot. Pull stores
  // the values that stream in from the neighbours, so its block also holds the
  // planes on either side (halo, periodic in z).
  const int block = std::min(s.nz, 16), halo = aa ? 0 : 1;
  const long plane = long(s.nx) * s.ny, stride = plane * (block + 2 * halo);
  std::vector<double> nat(std::size_t(stride) * Q);
  T* f = f_.data();
  const Periodicity per = periodicity();
  for (int z0 = 0; z0 < s.nz; z0 += block) {
    const int z1 = std::min(s.nz, z0 + block);
    const int lo = z0 - halo;  // nat holds planes lo .. z1 - 1 + halo (unwrapped)
    LBDEM_HOST_FOR
    for (int zz = lo; zz < z1 + halo; ++zz)
      for (int y = 0; y < s.ny; ++y)
        for (int x = 0; x < s.nx; ++x) {
          const CellState c = field(x, y, (zz + s.nz) % s.nz);
          const double usq = c.u[0] * c.u[0] + c.u[1] * c.u[1] + c.u[2] * c.u[2];
          const long m = x + long(s.nx) * (y + long(s.ny) * (zz - lo));
          for (int q = 0; q < Q; ++q) {
            const double cq[3] = {double(cx[q]), double(cy[q]), double(cz[q])};
            double qs = 0;  // (c_a c_b - delta_ab/3) du_b/dx_a
            for (int a = 0; a < 3; ++a)
              for (int b = 0; b < 3; ++b)
                qs += (cq[a] * cq[b] - (a == b ? 1.0 / 3 : 0.0)) * c.grad[3 * a + b];
            const double feq = equilibrium_shifted<double>(q, c.rho - 1.0, c.rho, c.u[0], c.u[1], c.u[2], usq);
            nat[std::size_t(q) * stride + m] = feq - 3.0 * p_.tau * w[q] * c.rho * qs;
          }
        }
    // value of direction q at cell (x, y, zz) of the block (zz unwrapped)
    auto at = [&](int q, int x, int y, int zz) {
      return nat[std::size_t(q) * stride + x + long(s.nx) * (y + long(s.ny) * (zz - lo))];
    };
    LBDEM_HOST_FOR
    for (int z = z0; z < z1; ++z)
      for (int y = 0; y < s.ny; ++y)
        for (int x = 0; x < s.nx; ++x) {
          const long n = s.idx(x, y, z);
          for (int q = 0; q < Q; ++q) {
            if (aa) {
              f[q * s.cells + n] = T(at(q, x, y, z));
              continue;
            }
            // Pull keeps post-collision values that the next step streams: store the
            // value that streams into f_q(x + c_q), or, across a wall, the value whose
            // bounce-back yields f_opp(q)(x) (the wall rule inverted).
            const int tx = (x + cx[q] + s.nx) % s.nx, ty = y + cy[q], tz = z + cz[q];
            double v;
            if (ty >= 0 && ty < s.ny) {
              v = at(q, tx, ty, tz);
            } else if (!per.y) {
              const auto& uw = ty < 0 ? p_.u_bottom : p_.u_top;
              const double cu = cx[q] * uw[0] + cy[q] * uw[1] + cz[q] * uw[2];
              v = at(opposite(q), x, y, z) + 6.0 * w[q] * cu;
            } else {
              v = at(q, tx, (ty + s.ny) % s.ny, tz);
            }
            f[q * s.cells + n] = T(v);
          }
        }
  }
  f_.to_device();
  t_ = 0;
  wall_sum_ = {};
}

template <class T>
void Fluid<T>::add_rows(AlignedBuffer<double>& rows, std::array<double, 3>& acc) {
  rows.to_host();
  for (int z = 0; z < p_.nz; ++z)  // fixed order: same bits for any thread count
    for (int d = 0; d < 3; ++d) acc[d] += rows[3 * z + d];
}

template <class T>
void Fluid<T>::fill_ghosts_pull(bool with_force) {
  T* f = f_.data();
  fill_periodic_ghosts(f, s_, periodicity());
  if (!p_.walls) return;
  wall_bounce_back(f, s_, Layout::Pull, WallSide::Bottom, p_.u_bottom.data(),
                   with_force ? rows_bottom_.data() : nullptr);
  wall_bounce_back(f, s_, Layout::Pull, WallSide::Top, p_.u_top.data(),
                   with_force ? rows_top_.data() : nullptr);
}

template <class T>
Layout Fluid<T>::step() {
  T* f = f_.data();
  Layout done = Layout::Pull;
  const Periodicity per = periodicity();
  if (p_.scheme == Scheme::AA) {
    const bool even = (t_ % 2 == 0);
    bool x_folded = false;  // the odd kernel folded the x ghosts row by row
    // the even kernel copies the z edge rows into the z ghosts itself (walls in y)
    const bool row_z = per.z && !per.y && row_fold_;
    bool z_filled = false;
    if (fused_) {
      if (even) {
        plain_even_ = false;
        if (forced_) z_filled = stream_collide_aa_even_fused<T, true>(f, s_, bgk_, *fused_, row_z);
        else z_filled = stream_collide_aa_even_fused<T, false>(f, s_, bgk_, *fused_, row_z);
      } else {
        // the fused odd step (its entries) reads every row's x = -1 ghost, which a
        // plain even step leaves out in the inner rows (halo.hpp, x_inner_row)
        if (exec::kRowFusion && plain_even_) fill_x_minus_ghosts(f, s_);
        if (forced_) x_folded = stream_collide_aa_odd_fused<T, true>(f, s_, bgk_, *fused_, per.x && row_fold_);
        else x_folded = stream_collide_aa_odd_fused<T, false>(f, s_, bgk_, *fused_, per.x && row_fold_);
      }
    } else if (even) {
      plain_even_ = true;
      if (forced_) z_filled = stream_collide_aa_even<T, true>(f, s_, bgk_, row_z);
      else z_filled = stream_collide_aa_even<T, false>(f, s_, bgk_, row_z);
    } else {
      if (forced_) x_folded = stream_collide_aa_odd<T, true>(f, s_, bgk_, per.x && row_fold_);
      else x_folded = stream_collide_aa_odd<T, false>(f, s_, bgk_, per.x && row_fold_);
    }
    // After the odd step the periodic fold runs first: it also copies ghost slots
    // that no cell wrote (their source would be a wall ghost), and the wall rule
    // then overwrites exactly those slots of the wall rows.
    if (!even) fold_periodic_ghosts(f, s_, per, x_folded);
    const Layout lay = even ? Layout::AAEven : Layout::AAOdd;
    if (p_.walls) {
      const CoverFlag* cov = fused_ ? fused_->covered : nullptr;
      wall_bounce_back(f, s_, lay, WallSide::Bottom, p_.u_bottom.data(), rows_bottom_.data(), cov);
      wall_bounce_back(f, s_, lay, WallSide::Top, p_.u_top.data(), rows_top_.data(), cov);
    }
    if (even) fill_periodic_ghosts(f, s_, per, exec::kRowFusion, z_filled);  // x (and z) done in the kernel
    done = lay;
  } else {
    fill_ghosts_pull(true);
    T* g = g_.data();
    if (forced_) stream_collide_pull<T, true>(f, g, s_, bgk_);
    else stream_collide_pull<T, false>(f, g, s_, bgk_);
    f_.swap(g_);
  }
  add_wall_sums(rows_bottom_, rows_top_);
  ++t_;
  return done;
}

template <class T>
void Fluid<T>::add_wall_sums(AlignedBuffer<double>& bottom, AlignedBuffer<double>& top) {
  if (p_.walls) {
    add_rows(bottom, wall_sum_.bottom);
    add_rows(top, wall_sum_.top);
  }
  ++wall_sum_.steps;
}

template <class T>
bool Fluid<T>::pair_fused() const {
  return exec::kRowFusion && p_.scheme == Scheme::AA && t_ % 2 == 0 && p_.walls && !fused_ && row_fold_;
}

template <class T>
Layout Fluid<T>::step_pair() {
  bool done = false;
  if (pair_fused()) {
    T* f = f_.data();
    const PairWalls w{p_.u_bottom.data(), p_.u_top.data(), rows_bottom_even_.data(), rows_top_even_.data()};
    done = forced_ ? stream_collide_aa_pair<T, true>(f, s_, bgk_, w) : stream_collide_aa_pair<T, false>(f, s_, bgk_, w);
    if (done) {
      // the even step's wall sums, then the rest of the odd step (as step())
      add_wall_sums(rows_bottom_even_, rows_top_even_);
      fold_periodic_ghosts(f, s_, periodicity(), true);
      wall_bounce_back(f, s_, Layout::AAOdd, WallSide::Bottom, p_.u_bottom.data(), rows_bottom_.data());
      wall_bounce_back(f, s_, Layout::AAOdd, WallSide::Top, p_.u_top.data(), rows_top_.data());
      add_wall_sums(rows_bottom_, rows_top_);
      t_ += 2;
      return Layout::AAOdd;
    }
  }
  step();
  return step();
}

template <class T>
MomentsView Fluid<T>::moments_view(bool stress) {
  if (!moments_available())
    throw std::logic_error("Fluid::moments: AA populations are natural only after even steps");
  const long ni = s_.interior();
  double* b = mom_.data();
  MomentsView v{b, {b + ni, b + 2 * ni, b + 3 * ni}, {}};
  for (int k = 0; k < 6; ++k) v.sigma[k] = stress ? b + (4 + k) * ni : nullptr;
  const bool gather = p_.scheme == Scheme::Pull;
  if (gather) fill_ghosts_pull(false);
  compute_moments(f_.data(), s_, gather, bgk_, v);
  mom_.to_host();
  return v;
}

template <class T>
void Fluid<T>::moments(Moments& m, bool stress) {
  const MomentsView v = moments_view(stress);
  const long ni = s_.interior();
  auto copy = [&](std::vector<double>& dst, const double* src) { dst.assign(src, src + ni); };
  copy(m.rho, v.rho);
  for (int d = 0; d < 3; ++d) copy(m.u[d], v.u[d]);
  for (int k = 0; k < 6; ++k) {
    if (stress) copy(m.sigma[k], v.sigma[k]);
    else m.sigma[k].clear();
  }
}

template <class T>
Health Fluid<T>::check_density(double lo, double hi) {
  if (!moments_available())
    throw std::logic_error("Fluid::check_density: needs the natural layout (even AA step)");
  const bool gather = p_.scheme == Scheme::Pull;
  if (gather) fill_ghosts_pull(false);
  scan_density(f_.data(), s_, gather, lo, hi, {row_min_.data(), row_max_.data(), row_bad_.data()});
  row_min_.to_host(); row_max_.to_host(); row_bad_.to_host();
  Health h;
  h.rho_min = 1e300; h.rho_max = -1e300;
  for (int z = 0; z < p_.nz; ++z)
    for (int y = 0; y < p_.ny; ++y) {
      const long r = y + long(p_.ny) * z;
      h.rho_min = std::fmin(h.rho_min, row_min_[r]);
      h.rho_max = std::fmax(h.rho_max, row_max_[r]);
      if (h.ok && row_bad_[r] >= 0) { h.ok = false; h.x = row_bad_[r]; h.y = y; h.z = z; }
    }
  return h;
}

template <class T>
WallForceSum Fluid<T>::take_wall_forces() {
  WallForceSum r = wall_sum_;
  wall_sum_ = {};
  return r;
}

template <class T>
double Fluid<T>::total_mass() {
  const MomentsView v = moments_view(false);
  double sum = 0;
  for (long i = 0, ni = s_.interior(); i < ni; ++i) sum += v.rho[i];
  return sum;
}

template class Fluid<double>;
template class Fluid<float>;

}  // namespace lbdem
