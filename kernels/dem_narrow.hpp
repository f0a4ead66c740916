// Narrow phase of spheroid contacts: spheroid-spheroid and spheroid-plane.
//
// Algorithm (spheroid-spheroid). With shape matrices A, B (the surface of A is
// (x - a)^T A (x - a) = 1) and r = b - a, the Perram-Wertheim function
//     F(l) = l (1 - l) r^T C(l)^-1 r,   C(l) = (1 - l) A^-1 + l B^-1,
// is maximised over l in (0, 1). F_max = s^2, where s is the factor by which both
// bodies must be scaled to just touch: s < 1 overlap, s = 1 tangency. At the
// maximiser the point
//     x_c = a + (1 - l) A^-1 z = b - l B^-1 z,   z = C^-1 r,
// has F_A(x_c) = F_B(x_c) = s^2 and anti-parallel gradients A(x_c - a) and
// B(x_c - b): it is the "midway point" of Lin & Ng's surface-point problem, the
// same point the midway Newton solve (grad F_A + mu^2 grad F_B = 0, F_A = F_B) of
// Podlozhnyuk et al. (2017) finds, here reached through a 1-D concave
// maximisation. The contact normal is n = z/|z| (from A towards B). The overlap is
// measured along the line x_c + t n: it cuts A's surface at t_A (root on B's side)
// and B's at t_B (root on A's side), delta = t_A - t_B, contact points
// p_A = x_c + t_A n, p_B = x_c + t_B n, contact point (p_A + p_B)/2. At tangency
// x_c lies on both surfaces, so delta = 0 exactly; for aligned bodies it is the
// gap along the line of centres.
//
// The 1-D solve: F'(0) = r^T A r > 0 and F'(1) = -r^T B r < 0, so [0, 1] brackets
// the root of F'. Newton steps from a warm start (last step's l) are taken when
// they stay inside the current bracket and F'' < 0; otherwise the bracket is
// bisected. The bracket shrinks every step, so the solve always converges; it
// stops at |F'| <= 1e-14 |r|^2-scale or a bracket width of 1e-15. Failure
// handling: coincident centres (r = 0) give normal = A's symmetry axis and the
// sum of the extents along it as overlap; a Newton step that would leave the
// bracket is replaced by bisection; a non-finite value ends with ok = false.
//
// Spheres (r1 == r2 for both) are treated exactly by the centre distance.
//
// Curvature radii at a surface point of a spheroid (semi-axes a, a, c, body
// coordinates rho = distance from the axis, zeta along it, g = rho^2/a^4 + zeta^2/c^4):
// meridional R_m = a^2 c^2 g^(3/2), azimuthal (parallel circle) R_p = a^2 sqrt(g)
// (rim of a (5,5,2) oblate: 0.8 and 5; pole: 12.5 and 12.5). The Hertz equivalent
// radius of two curved surfaces is Johnson's (Contact Mechanics, 1985, sec. 4.2)
// R_e = 1 / (2 sqrt(A B)), with A + B = (k1' + k1'' + k2' + k2'')/2 and
// B - A = (1/2) sqrt((k1'-k1'')^2 + (k2'-k2'')^2 + 2 (k1'-k1'')(k2'-k2'') cos 2psi),
// psi the angle between the principal directions; it is exact for spheres
// (R_e = R1 R2 / (R1 + R2)); the ellipticity factor of the elliptic contact is
// taken as 1.
#pragma once

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace lbdem::dem {

using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;

struct Spheroid {
  V3 x;          // centre (lattice units)
  M3 R;          // body -> lab rotation; column 2 is the symmetry axis
  double a, c;   // equatorial and axial semi-axes
  bool sphere() const { return a == c; }
  V3 axis() const { return R.col(2); }
  M3 shape() const {      // A: (x - X)^T A (x - X) = 1 on the surface
    return R * V3(1 / (a * a), 1 / (a * a), 1 / (c * c)).asDiagonal() * R.transpose();
  }
  M3 shape_inv() const {
    return R * V3(a * a, a * a, c * c).asDiagonal() * R.transpose();
  }
  double bounding_radius() const { return std::max(a, c); }
};

struct Contact {
  bool touching = false;  // delta > 0
  bool ok = true;         // the solve converged to a finite point
  double delta = 0;       // overlap depth (> 0 when touching); a gap estimate otherwise
  double pw = 0;          // s = sqrt(F_max): scale factor at tangency (1 = touching)
  double lambda = 0.5;    // Perram-Wertheim maximiser (warm start for the next step)
  double R_eff = 0;       // Hertz equivalent radius at the contact
  int iterations = 0;
  V3 normal = V3::Zero(); // unit, from A towards B (from the particle into the wall)
  V3 point = V3::Zero();  // contact point (midpoint of the two surface points)
  V3 pA = V3::Zero(), pB = V3::Zero();
};

// Principal curvature radii and directions of a spheroid's surface at point p (on
// or near the surface; the values are those of the point's body-frame direction).
struct Curvature {
  double R1, R2;   // radii along d1 (meridional) and d2 (azimuthal)
  V3 d1, d2;
};

inline Curvature spheroid_curvature(const Spheroid& s, const V3& p) {
  const V3 b = s.R.transpose() * (p - s.x);
  const double a2 = s.a * s.a, c2 = s.c * s.c;
  const double rho2 = b.x() * b.x() + b.y() * b.y();
  const double g = rho2 / (a2 * a2) + b.z() * b.z() / (c2 * c2);
  Curvature k;
  k.R1 = a2 * c2 * g * std::sqrt(g);
  k.R2 = a2 * std::sqrt(g);
  const V3 nb = V3(b.x() / a2, b.y() / a2, b.z() / c2).normalized();
  V3 az = V3::UnitZ().cross(nb);               // azimuthal direction (body frame)
  if (az.norm() < 1e-12) az = V3::UnitX();     // at the pole both radii are equal
  az.normalize();
  k.d2 = s.R * az;
  k.d1 = s.R * nb.cross(az).normalized();
  return k;
}

// Johnson's equivalent radius of two surfaces (k = 1/R; a plane has k = 0).
inline double hertz_radius(double k1a, double k1b, const V3& d1a, double k2a, double k2b,
                           const V3& d2a) {
  const double sum = 0.5 * (k1a + k1b + k2a + k2b);
  const double c = d1a.dot(d2a);
  const double cos2psi = 2 * c * c - 1;
  const double e1 = k1a - k1b, e2 = k2a - k2b;
  const double diff = 0.5 * std::sqrt(std::max(0.0, e1 * e1 + e2 * e2 + 2 * e1 * e2 * cos2psi));
  const double A = 0.5 * (sum - diff), B = 0.5 * (sum + diff);
  return 0.5 / std::sqrt(std::max(A * B, 1e-300));
}

// Roots of (u + t n)^T S (u + t n) = 1; false when the line misses.
inline bool line_roots(const M3& S, const V3& u, const V3& n, double& t_lo, double& t_hi) {
  const V3 Sn = S * n;
  const double qa = n.dot(Sn), qb = u.dot(Sn), qc = u.dot(S * u) - 1;
  const double disc = qb * qb - qa * qc;
  if (disc < 0) return false;
  const double sq = std::sqrt(disc);
  // Stable form of the two roots of qa t^2 + 2 qb t + qc = 0.
  const double q = qb >= 0 ? -(qb + sq) : -(qb - sq);
  double r1 = q / qa, r2 = q != 0 ? qc / q : -r1;
  if (r1 > r2) std::swap(r1, r2);
  t_lo = r1;
  t_hi = r2;
  return true;
}

// Perram-Wertheim function and its first two derivatives at l.
struct PWEval { double F, dF, d2F; V3 z; };
inline PWEval pw_eval(const M3& Ainv, const M3& Binv, const V3& r, double l) {
  const M3 C = (1 - l) * Ainv + l * Binv;
  const Eigen::LDLT<M3> ldlt(C);
  const V3 z = ldlt.solve(r);
  const M3 D = Binv - Ainv;
  const V3 Dz = D * z;
  const double rz = r.dot(z), zDz = z.dot(Dz);
  const V3 w = ldlt.solve(Dz);
  PWEval e;
  e.z = z;
  e.F = l * (1 - l) * rz;
  e.dF = (1 - 2 * l) * rz - l * (1 - l) * zDz;
  e.d2F = -2 * rz - 2 * (1 - 2 * l) * zDz + 2 * l * (1 - l) * Dz.dot(w);
  return e;
}

inline Contact contact_spheres(const V3& xa, double ra, const V3& xb, double rb) {
  Contact k;
  const V3 r = xb - xa;
  const double d = r.norm();
  k.normal = d > 0 ? V3(r / d) : V3::UnitY();
  k.delta = ra + rb - d;
  k.touching = k.delta > 0;
  k.pw = d / (ra + rb);
  k.pA = xa + ra * k.normal;
  k.pB = xb - rb * k.normal;
  k.point = 0.5 * (k.pA + k.pB);
  k.R_eff = ra * rb / (ra + rb);
  return k;
}

// Contact of spheroids A and B; xb is B's centre as seen from A (periodic image
// already applied). lambda0 warm-starts the 1-D solve. sphere_shortcut = false
// forces the general solve for spheres too (tests compare it with the exact result);
// with_radius = false skips the curvature radii (R_eff = 0), e.g. for packing.
inline Contact contact_spheroids(const Spheroid& A, const Spheroid& B, double lambda0 = 0.5,
                                 bool sphere_shortcut = true, bool with_radius = true) {
  if (sphere_shortcut && A.sphere() && B.sphere()) return contact_spheres(A.x, A.a, B.x, B.a);
  Contact k;
  const V3 r = B.x - A.x;
  const M3 Ainv = A.shape_inv(), Binv = B.shape_inv();
  if (r.squaredNorm() == 0) {  // coincident centres: push apart along A's axis
    k.normal = A.axis();
    k.delta = std::sqrt(k.normal.dot(Ainv * k.normal)) + std::sqrt(k.normal.dot(Binv * k.normal));
    k.touching = true;
    k.pw = 0;
    k.point = A.x;
    k.pA = A.x + Ainv * k.normal / std::sqrt(k.normal.dot(Ainv * k.normal));
    k.pB = B.x - Binv * k.normal / std::sqrt(k.normal.dot(Binv * k.normal));
    k.R_eff = std::min(A.c * A.c / A.a, B.c * B.c / B.a);
    return k;
  }
  double lo = 0, hi = 1, l = std::clamp(lambda0, 1e-6, 1 - 1e-6);
  const double scale = r.squaredNorm() / (std::max(A.a, A.c) * std::max(B.a, B.c));
  PWEval e = pw_eval(Ainv, Binv, r, l);
  for (int it = 0; it < 100; ++it) {
    k.iterations = it + 1;
    if (!std::isfinite(e.F)) { k.ok = false; break; }
    if (e.dF > 0) lo = l; else hi = l;
    if (std::fabs(e.dF) <= 1e-14 * scale || hi - lo < 1e-15) break;
    double ln = e.d2F < 0 ? l - e.dF / e.d2F : -1;
    if (!(ln > lo && ln < hi)) ln = 0.5 * (lo + hi);
    l = ln;
    e = pw_eval(Ainv, Binv, r, l);
  }
  k.lambda = l;
  k.pw = std::sqrt(std::max(e.F, 0.0));
  const V3 xc = A.x + (1 - l) * (Ainv * e.z);
  k.normal = e.z.normalized();
  const M3 SA = A.shape(), SB = B.shape();
  double aLo, aHi, bLo, bHi;
  const bool hitA = line_roots(SA, xc - A.x, k.normal, aLo, aHi);
  const bool hitB = line_roots(SB, xc - B.x, k.normal, bLo, bHi);
  if (hitA && hitB) {
    k.delta = aHi - bLo;
    k.pA = xc + aHi * k.normal;
    k.pB = xc + bLo * k.normal;
  } else {
    // Separated and the normal line misses a body: gap estimate from the scale
    // factor (the bodies touch when scaled by s, so the gap is about (s - 1) times
    // the two extents along n).
    const double ha = std::sqrt(k.normal.dot(Ainv * k.normal)), hb = std::sqrt(k.normal.dot(Binv * k.normal));
    k.delta = -(k.pw - 1) * (ha + hb);
    k.pA = A.x + Ainv * k.normal / ha;
    k.pB = B.x - Binv * k.normal / hb;
  }
  k.touching = k.ok && k.delta > 0;
  k.point = 0.5 * (k.pA + k.pB);
  if (!with_radius) return k;
  const Curvature ca = spheroid_curvature(A, k.pA), cb = spheroid_curvature(B, k.pB);
  k.R_eff = hertz_radius(1 / ca.R1, 1 / ca.R2, ca.d1, 1 / cb.R1, 1 / cb.R2, cb.d1);
  return k;
}

// Contact of spheroid A with the plane through `wall_point` whose unit normal m
// points into the fluid (the side A lives on). Exact: the deepest point is the
// support point of A in direction -m.
inline Contact contact_plane(const Spheroid& A, const V3& wall_point, const V3& m) {
  Contact k;
  k.normal = -m;
  const double dist = m.dot(A.x - wall_point);
  if (A.sphere()) {
    k.delta = A.a - dist;
    k.pA = A.x - A.a * m;
    k.R_eff = A.a;
  } else {
    const M3 Ainv = A.shape_inv();
    const V3 d = -m;
    const double h = std::sqrt(d.dot(Ainv * d));
    k.delta = h - dist;
    k.pA = A.x + Ainv * d / h;
    const Curvature ca = spheroid_curvature(A, k.pA);
    k.R_eff = std::sqrt(ca.R1 * ca.R2);  // Johnson's R_e against a plane
  }
  k.pB = k.pA + (k.delta) * m;  // the foot of pA on the plane
  k.point = 0.5 * (k.pA + k.pB);
  k.touching = k.delta > 0;
  k.pw = 1 - k.delta;  // not a PW value here; kept monotonic for callers
  return k;
}

// Separating-axis test of the two bodies' oriented bounding boxes (half extents
// a, a, c along the body axes): true when the boxes are disjoint, so the bodies
// cannot touch. `pad` inflates both boxes (a skin).
inline bool boxes_disjoint(const Spheroid& A, const Spheroid& B, double pad = 0) {
  const V3 ea(A.a + pad, A.a + pad, A.c + pad), eb(B.a + pad, B.a + pad, B.c + pad);
  const M3 Rm = A.R.transpose() * B.R;          // B's axes in A's frame
  const V3 t = A.R.transpose() * (B.x - A.x);   // B's centre in A's frame
  M3 Ab = Rm.cwiseAbs().array() + 1e-12;
  for (int i = 0; i < 3; ++i)
    if (std::fabs(t[i]) > ea[i] + Ab.row(i).dot(eb)) return true;
  for (int j = 0; j < 3; ++j)
    if (std::fabs(t.dot(Rm.col(j))) > ea.dot(Ab.col(j)) + eb[j]) return true;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = ea[i1] * Ab(i2, j) + ea[i2] * Ab(i1, j);
      const double rb = eb[j1] * Ab(i, j2) + eb[j2] * Ab(i, j1);
      if (std::fabs(t[i2] * Rm(i1, j) - t[i1] * Rm(i2, j)) > ra + rb) return true;
    }
  return false;
}

}  // namespace lbdem::dem
