#include "core/packing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "core/dem.hpp"
#include "kernels/dem_narrow.hpp"

namespace lbdem {

using dem::V3;

namespace {
std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
}  // namespace

Rng::Rng(std::uint64_t seed) {
  for (auto& v : s_) v = splitmix(seed);
}

std::uint64_t Rng::next() {
  const std::uint64_t r = rotl(s_[1] * 5, 7) * 9, t = s_[1] << 17;
  s_[2] ^= s_[0]; s_[3] ^= s_[1]; s_[1] ^= s_[2]; s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return r;
}

namespace {

constexpr std::array<bool, 3> kPeriodic{true, false, true};

// Uniform random rotation (Shoemake 1992).
Eigen::Quaterniond random_quaternion(Rng& g) {
  const double u1 = g.uniform(), u2 = 2 * M_PI * g.uniform(), u3 = 2 * M_PI * g.uniform();
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  return Eigen::Quaterniond(b * std::cos(u3), a * std::sin(u2), a * std::cos(u2), b * std::sin(u3));
}

// Overlap-removal displacements of one sweep at body scale `s`; returns the
// number of overlaps and the largest overlap.
struct SweepStats { long overlaps = 0; double worst = 0; };

// rotate: also turn each body about its contact lever arms (used only when
// searching for the densest state; the packing itself keeps its orientations).
SweepStats sweep(std::vector<V3>& x, std::vector<Eigen::Matrix3d>& R, double a, double c,
                 const std::array<double, 3>& box, double s, double push, double cap, bool rotate = false) {
  const int n = int(x.size());
  const double as = a * s, cs = c * s, rb = std::max(as, cs);
  std::vector<double> px(n), py(n), pz(n), rad(n, rb);
  for (int i = 0; i < n; ++i) { px[i] = x[i].x(); py[i] = x[i].y(); pz[i] = x[i].z(); }
  const auto pairs = find_pairs(px, py, pz, rad, 0.0, box, kPeriodic);
  const long np = long(pairs.size());
  std::vector<V3> disp(np, V3::Zero()), li(np, V3::Zero()), lj(np, V3::Zero());
  std::vector<double> over(np, 0.0);
#pragma omp parallel for schedule(dynamic, 32)
  for (long k = 0; k < np; ++k) {
    const int i = pairs[k][0], j = pairs[k][1];
    V3 d = x[j] - x[i];
    for (int m = 0; m < 3; ++m)
      if (kPeriodic[m]) d[m] -= box[m] * std::round(d[m] / box[m]);
    const dem::Spheroid A{x[i], R[i], as, cs}, B{x[i] + d, R[j], as, cs};
    if (dem::boxes_disjoint(A, B)) continue;
    const dem::Contact ct = dem::contact_spheroids(A, B, 0.5, true, false);
    if (!ct.touching) continue;
    over[k] = ct.delta;
    disp[k] = (0.5 * ct.delta + push) * ct.normal;
    li[k] = ct.point - A.x;
    lj[k] = ct.point - B.x;
  }
  SweepStats st;
  std::vector<V3> dx(n, V3::Zero()), dth(n, V3::Zero());
  for (long k = 0; k < np; ++k) {
    if (over[k] <= 0) continue;
    ++st.overlaps;
    st.worst = std::max(st.worst, over[k]);
    dx[pairs[k][0]] -= disp[k];
    dx[pairs[k][1]] += disp[k];
    if (rotate) {  // the rotation that moves the contact point along the push
      dth[pairs[k][0]] += li[k].cross(-disp[k]) / std::max(li[k].squaredNorm(), 1e-12);
      dth[pairs[k][1]] += lj[k].cross(disp[k]) / std::max(lj[k].squaredNorm(), 1e-12);
    }
  }
  if (rotate)
    for (int i = 0; i < n; ++i) {
      const double ang = std::min(0.5 * dth[i].norm(), 0.05);
      if (ang > 0) R[i] = Eigen::AngleAxisd(ang, dth[i].normalized()).toRotationMatrix() * R[i];
      dx[i] *= 0.5;  // half translation, half rotation
    }
  for (int i = 0; i < n; ++i) {
    // Walls: the support extent along y of the scaled body.
    const Eigen::Vector3d ey = R[i].row(1).transpose();  // lab y in the body frame (R^T e_y)
    const double h = std::sqrt(as * as * (ey.x() * ey.x() + ey.y() * ey.y()) + cs * cs * ey.z() * ey.z());
    const double yb = x[i].y() + dx[i].y();
    if (yb < h) {
      ++st.overlaps;
      st.worst = std::max(st.worst, h - yb);
      dx[i].y() += h - yb + push;
    } else if (yb > box[1] - h) {
      ++st.overlaps;
      st.worst = std::max(st.worst, yb - (box[1] - h));
      dx[i].y() -= yb - (box[1] - h) + push;
    }
    const double len = dx[i].norm();
    if (len > cap) dx[i] *= cap / len;
    x[i] += dx[i];
    x[i].x() -= box[0] * std::floor(x[i].x() / box[0]);
    x[i].z() -= box[2] * std::floor(x[i].z() / box[2]);
    x[i].y() = std::clamp(x[i].y(), h, box[1] - h);
  }
  return st;
}

}  // namespace

double max_overlap(const std::vector<V3>& x, const std::vector<Eigen::Quaterniond>& q, double r1, double r2,
                   const std::array<double, 3>& box, double scale) {
  const int n = int(x.size());
  std::vector<double> px(n), py(n), pz(n), rad(n, std::max(r1, r2) * scale);
  std::vector<Eigen::Matrix3d> R(n);
  for (int i = 0; i < n; ++i) {
    px[i] = x[i].x(); py[i] = x[i].y(); pz[i] = x[i].z();
    R[i] = q[i].toRotationMatrix();
  }
  double worst = -1e300;
  for (const auto& ij : find_pairs(px, py, pz, rad, 0.0, box, kPeriodic)) {
    const int i = ij[0], j = ij[1];
    V3 d = x[j] - x[i];
    for (int m = 0; m < 3; ++m)
      if (kPeriodic[m]) d[m] -= box[m] * std::round(d[m] / box[m]);
    const dem::Spheroid A{x[i], R[i], r1 * scale, r2 * scale}, B{x[i] + d, R[j], r1 * scale, r2 * scale};
    worst = std::max(worst, dem::contact_spheroids(A, B, 0.5, true, false).delta);
  }
  for (int i = 0; i < n; ++i) {
    const dem::Spheroid A{x[i], R[i], r1 * scale, r2 * scale};
    worst = std::max(worst, dem::contact_plane(A, V3::Zero(), V3::UnitY()).delta);
    worst = std::max(worst, dem::contact_plane(A, V3(0, box[1], 0), -V3::UnitY()).delta);
  }
  return worst;
}

PackingResult pack_spheroids(const PackingSpec& sp) {
  using clk = std::chrono::steady_clock;
  const auto t0 = clk::now();
  PackingResult res;
  const long n = sp.n;
  const double vol_box = sp.box[0] * sp.box[1] * sp.box[2];
  const double vol_p = 4.0 / 3.0 * M_PI * sp.r1 * sp.r1 * sp.r2;
  const double rstar = std::cbrt(sp.r1 * sp.r1 * sp.r2);
  const double phi_true = n * vol_p / vol_box;
  Rng g(sp.seed);
  // Orientations: Fibonacci axes, random global rotation, random order and spin.
  const Eigen::Quaterniond Q = random_quaternion(g);
  std::vector<long> order(n);
  std::iota(order.begin(), order.end(), 0L);
  for (long i = n - 1; i > 0; --i) std::swap(order[i], order[long(g.next() % std::uint64_t(i + 1))]);
  res.q.resize(n);
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (long k = 0; k < n; ++k) {
    const double zk = 1 - (2 * k + 1.0) / n, rk = std::sqrt(std::max(0.0, 1 - zk * zk));
    const V3 axis = Q * V3(rk * std::cos(golden * k), rk * std::sin(golden * k), zk);
    const double spin = 2 * M_PI * g.uniform();
    res.q[order[k]] = (Eigen::Quaterniond::FromTwoVectors(V3::UnitZ(), axis) *
                       Eigen::Quaterniond(Eigen::AngleAxisd(spin, V3::UnitZ()))).normalized();
  }
  std::vector<Eigen::Matrix3d> R(n);
  for (long i = 0; i < n; ++i) R[i] = res.q[i].toRotationMatrix();
  // Start: volume fraction 0.05 (or the target if lower), uniform positions.
  const double inflate = 1 + sp.gap;
  const double phi_goal = phi_true * inflate * inflate * inflate;
  double s = std::min(1.0, std::cbrt(0.05 / std::max(phi_goal, 1e-12))) * inflate;
  const double rb = std::max(sp.r1, sp.r2);
  res.x.resize(n);
  for (long i = 0; i < n; ++i) {
    const double y0 = rb * s, y1 = sp.box[1] - rb * s;
    res.x[i] = V3(sp.box[0] * g.uniform(), y1 > y0 ? y0 + (y1 - y0) * g.uniform() : 0.5 * sp.box[1],
                  sp.box[2] * g.uniform());
  }
  const double small = std::min(sp.r1, sp.r2);
  auto elapsed = [&] { return std::chrono::duration<double>(clk::now() - t0).count(); };
  // Relax at scale s until overlap-free; returns false on time-out or stall.
  auto relax = [&](std::vector<V3>& x, double scale, long max_sweeps, std::vector<Eigen::Matrix3d>& Rm,
                   bool rotate) {
    for (long it = 0; it < max_sweeps; ++it) {
      const SweepStats st = sweep(x, Rm, sp.r1, sp.r2, sp.box, scale, 1e-3 * small * scale, 0.5 * small * scale, rotate);
      ++res.sweeps;
      if (st.overlaps == 0) return true;
      if (elapsed() > sp.max_seconds) return false;
    }
    return false;
  };
  double growth = 0.02;
  bool ok = relax(res.x, s, 100000, R, false);
  while (ok && s < inflate) {
    const double s_new = std::min(inflate, s * (1 + growth));
    const long before = res.sweeps;
    std::vector<V3> trial = res.x;
    if (relax(trial, s_new, 2000, R, false)) {
      res.x.swap(trial);
      s = s_new;
      ++res.stages;
      const long used = res.sweeps - before;
      if (used < 10) growth = std::min(0.05, growth * 1.5);
      else if (used > 100) growth = std::max(1e-4, growth * 0.5);
    } else {
      if (elapsed() > sp.max_seconds) { ok = false; break; }
      growth *= 0.25;
      if (growth < 1e-5) { ok = false; break; }
    }
  }
  res.phi = phi_true * std::pow(std::min(s, inflate) / inflate, 3);
  res.ok = ok && s >= inflate;
  const double worst = max_overlap(res.x, res.q, sp.r1, sp.r2, sp.box, 1.0);
  res.max_overlap = std::max(0.0, worst) / rstar;
  if (res.ok && worst > 0) {
    res.ok = false;
    res.message = "final check found an overlap";
  }
  if (!res.ok && res.message.empty())
    res.message = elapsed() > sp.max_seconds ? "time limit reached before the target volume fraction"
                                             : "overlap removal stalled before the target volume fraction";
  if (res.ok && sp.densest) {
    // Keep growing a copy (same N, bodies scaled) until the growth step vanishes;
    // here the bodies may also rotate to make room (the packing written keeps its
    // isotropic orientations).
    std::vector<V3> x = res.x;
    std::vector<Eigen::Matrix3d> Rd = R;
    double sd = s, gd = 0.01;
    const double budget = sp.max_seconds;
    while (gd > 2e-4 && elapsed() < budget) {
      std::vector<V3> trial = x;
      std::vector<Eigen::Matrix3d> Rt = Rd;
      if (relax(trial, sd * (1 + gd), 300, Rt, true)) { x.swap(trial); Rd.swap(Rt); sd *= 1 + gd; }
      else gd *= 0.5;
    }
    res.phi_densest = phi_true * std::pow(sd / inflate, 3);
  }
  res.seconds = elapsed();
  return res;
}

}  // namespace lbdem
