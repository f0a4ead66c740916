#include "core/dem.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace lbdem {

using dem::M3;
using dem::V3;

Dem::Dem(Particles& p, const DemParams& prm) : p_(p), prm_(prm) {
  if (prm_.substeps < 1) throw std::invalid_argument("Dem: substeps must be >= 1");
  if (prm_.skin <= 0) throw std::invalid_argument("Dem: skin must be > 0");
}

V3 Dem::min_image(V3 d) const {
  for (int k = 0; k < 3; ++k)
    if (prm_.periodic[k]) d[k] -= prm_.box[k] * std::round(d[k] / prm_.box[k]);
  return d;
}

bool Dem::needs_rebuild() const {
  if (p_.size() != n_at_build_) return true;
  const double lim2 = 0.25 * prm_.skin * prm_.skin;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const V3 d = min_image(V3(p_.x[i] - x0_[i], p_.y[i] - y0_[i], p_.z[i] - z0_[i]));
    if (d.squaredNorm() > lim2) return true;
  }
  return false;
}

std::vector<std::array<int, 2>> find_pairs(const std::vector<double>& x, const std::vector<double>& y,
                                           const std::vector<double>& z, const std::vector<double>& radius,
                                           double skin, const std::array<double, 3>& box,
                                           const std::array<bool, 3>& periodic) {
  const int n = int(x.size());
  double rmax = 0;
  for (int i = 0; i < n; ++i) rmax = std::max(rmax, radius[i]);
  const double cs = 2 * rmax + skin;
  for (int k = 0; k < 3; ++k)
    if (periodic[k] && box[k] < 2 * cs && n > 1)
      throw std::invalid_argument("find_pairs: a periodic length is shorter than twice the contact "
                                  "range (2 x (2 r_max + skin)); minimum images would be ambiguous");
  std::array<int, 3> nc;
  for (int k = 0; k < 3; ++k) nc[k] = std::max(1, int(std::floor(box[k] / cs)));
  auto cell_of = [&](int i) {
    const double c[3] = {x[i], y[i], z[i]};
    int idx[3];
    for (int k = 0; k < 3; ++k) {
      double u = c[k] / box[k];
      if (periodic[k]) u -= std::floor(u);
      idx[k] = std::clamp(int(u * nc[k]), 0, nc[k] - 1);
    }
    return idx[0] + nc[0] * (idx[1] + nc[1] * idx[2]);
  };
  const int ncell = nc[0] * nc[1] * nc[2];
  std::vector<int> start(ncell + 1, 0), list(n), cell(n);
  for (int i = 0; i < n; ++i) ++start[(cell[i] = cell_of(i)) + 1];
  for (int c = 0; c < ncell; ++c) start[c + 1] += start[c];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i) list[fill[cell[i]]++] = i;
  }
  auto mi = [&](double d, int k) { return periodic[k] ? d - box[k] * std::round(d / box[k]) : d; };
  std::vector<std::array<int, 2>> out;
  std::vector<int> neigh;
  for (int i = 0; i < n; ++i) {
    const int c = cell[i];
    const int ci[3] = {c % nc[0], (c / nc[0]) % nc[1], c / (nc[0] * nc[1])};
    neigh.clear();
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int q[3] = {ci[0] + dx, ci[1] + dy, ci[2] + dz};
          bool skip = false;
          for (int k = 0; k < 3; ++k) {
            if (q[k] < 0 || q[k] >= nc[k]) {
              if (!periodic[k]) { skip = true; break; }
              q[k] = (q[k] + nc[k]) % nc[k];
            }
          }
          if (!skip) neigh.push_back(q[0] + nc[0] * (q[1] + nc[1] * q[2]));
        }
    std::sort(neigh.begin(), neigh.end());
    neigh.erase(std::unique(neigh.begin(), neigh.end()), neigh.end());
    for (int q : neigh)
      for (int s = start[q]; s < start[q + 1]; ++s) {
        const int j = list[s];
        if (j <= i) continue;
        const double reach = radius[i] + radius[j] + skin;
        const double dx = mi(x[j] - x[i], 0), dy = mi(y[j] - y[i], 1), dz = mi(z[j] - z[i], 2);
        if (dx * dx + dy * dy + dz * dz < reach * reach) out.push_back({i, j});
      }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void Dem::build_pairs() {
  const int n = int(p_.size());
  std::vector<double> rad(n);
  for (int i = 0; i < n; ++i) rad[i] = p_.bounding_radius(i);
  std::vector<Pair> np;
  for (const auto& ij : find_pairs(p_.x, p_.y, p_.z, rad, prm_.skin, prm_.box, prm_.periodic))
    np.push_back({ij[0], ij[1]});
  if (prm_.walls)
    for (int i = 0; i < n; ++i) {
      const double R = rad[i] + prm_.skin;
      if (p_.y[i] < R) np.push_back({i, -1});
      if (prm_.box[1] - p_.y[i] < R) np.push_back({i, -2});
    }
  auto key_less = [](const Pair& a, const Pair& b) { return a.i != b.i ? a.i < b.i : a.j < b.j; };
  std::sort(np.begin(), np.end(), key_less);
  // Carry the tangential history of pairs that stay in the list.
  std::size_t o = 0;
  for (Pair& q : np) {
    while (o < pairs_.size() && key_less(pairs_[o], q)) ++o;
    if (o < pairs_.size() && pairs_[o].i == q.i && pairs_[o].j == q.j) {
      q.xi = pairs_[o].xi;
      q.lambda = pairs_[o].lambda;
    }
  }
  pairs_.swap(np);
  x0_ = p_.x; y0_ = p_.y; z0_ = p_.z;
  n_at_build_ = p_.size();
  ++rebuilds_;
}

void Dem::compute_forces(double dt) {
  const int n = int(p_.size());
  for (auto* v : {&p_.cfx, &p_.cfy, &p_.cfz, &p_.ctx, &p_.cty, &p_.ctz}) std::fill(v->begin(), v->end(), 0.0);
  contacts_.clear();
  if (n == 0) return;
  if (needs_rebuild()) build_pairs();
  bodies_.resize(n);
  for (int i = 0; i < n; ++i)
    bodies_[i] = {V3(p_.x[i], p_.y[i], p_.z[i]), p_.orientation(i).toRotationMatrix(), p_.r1[i], p_.r2[i]};
  const dem::PairMaterial mat =
      dem::pair_material(prm_.E, prm_.poisson, prm_.E, prm_.poisson, prm_.friction, prm_.damping);
  const long np = long(pairs_.size());
  res_.resize(np);
  long tests = 0;
#pragma omp parallel for schedule(dynamic, 16) reduction(+ : tests)
  for (long k = 0; k < np; ++k) {
    Pair& q = pairs_[k];
    Result& r = res_[k];
    r.active = false;
    const int i = q.i;
    const dem::Spheroid& A = bodies_[i];
    dem::Contact c;
    V3 vj = V3::Zero(), wj = V3::Zero(), Xj;
    double m_eff;
    if (q.j >= 0) {
      dem::Spheroid B = bodies_[q.j];
      B.x = A.x + min_image(B.x - A.x);
      const double reach = A.bounding_radius() + B.bounding_radius();
      if ((B.x - A.x).squaredNorm() >= reach * reach || dem::boxes_disjoint(A, B)) {
        q.xi.setZero();
        continue;
      }
      ++tests;
      c = dem::contact_spheroids(A, B, q.lambda);
      q.lambda = c.lambda;
      vj = p_.velocity(q.j);
      wj = p_.omega(q.j);
      Xj = B.x;
      const double mi = p_.mass[i], mj = p_.mass[q.j];
      m_eff = mi * mj / (mi + mj);
    } else {
      const bool bottom = q.j == -1;
      const V3 m = bottom ? V3::UnitY() : V3(-V3::UnitY());
      const V3 wp = bottom ? V3::Zero() : V3(0, prm_.box[1], 0);
      ++tests;
      c = dem::contact_plane(A, V3(A.x.x(), wp.y(), A.x.z()), m);
      vj = V3(bottom ? prm_.wall_u_bottom : prm_.wall_u_top, 0, 0);
      Xj = c.point;  // the wall's lever arm is zero (no torque on a wall)
      m_eff = p_.mass[i];
    }
    if (!c.touching) {
      q.xi.setZero();
      continue;
    }
    const V3 li = c.point - A.x, lj = c.point - Xj;
    const V3 vrel = vj + wj.cross(lj) - p_.velocity(i) - p_.omega(i).cross(li);
    const dem::ContactForce f = dem::contact_force(c.normal, c.delta, c.R_eff, vrel, m_eff, dt, mat, q.xi);
    r = {true, f.F, c.point, li, lj, Xj - A.x, c.normal, c.delta, c.R_eff, f.sliding};
  }
  narrow_tests_ += tests;
  // Serial sums in pair order: the same bits at any thread count.
  for (long k = 0; k < np; ++k) {
    const Result& r = res_[k];
    if (!r.active) continue;
    const Pair& q = pairs_[k];
    const V3 ti = r.li.cross(-r.F);
    p_.cfx[q.i] -= r.F.x(); p_.cfy[q.i] -= r.F.y(); p_.cfz[q.i] -= r.F.z();
    p_.ctx[q.i] += ti.x(); p_.cty[q.i] += ti.y(); p_.ctz[q.i] += ti.z();
    if (q.j >= 0) {
      const V3 tj = r.lj.cross(r.F);
      p_.cfx[q.j] += r.F.x(); p_.cfy[q.j] += r.F.y(); p_.cfz[q.j] += r.F.z();
      p_.ctx[q.j] += tj.x(); p_.cty[q.j] += tj.y(); p_.ctz[q.j] += tj.z();
    }
    contacts_.push_back({q.i, q.j, r.point, r.normal, r.F, r.rij, r.delta, r.R, r.sliding});
  }
}

void Dem::advance(double dt) {
  const auto t0 = std::chrono::steady_clock::now();
  const double h = dt / prm_.substeps;
  for (int s = 0; s < prm_.substeps; ++s) {
    compute_forces(h);
    integrate_rigid_bodies(p_, h, prm_.box, prm_.periodic);
  }
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Dem::State Dem::state() const {
  State s;
  for (const Pair& q : pairs_) {
    s.ij.insert(s.ij.end(), {q.i, q.j});
    s.hist.insert(s.hist.end(), {q.xi.x(), q.xi.y(), q.xi.z(), q.lambda});
  }
  s.x0 = x0_; s.y0 = y0_; s.z0 = z0_;
  return s;
}

void Dem::restore(const State& s) {
  pairs_.clear();
  for (std::size_t k = 0; 2 * k < s.ij.size(); ++k) {
    Pair q{s.ij[2 * k], s.ij[2 * k + 1]};
    q.xi = V3(s.hist[4 * k], s.hist[4 * k + 1], s.hist[4 * k + 2]);
    q.lambda = s.hist[4 * k + 3];
    pairs_.push_back(q);
  }
  x0_ = s.x0; y0_ = s.y0; z0_ = s.z0;
  n_at_build_ = x0_.size();
}

}  // namespace lbdem
