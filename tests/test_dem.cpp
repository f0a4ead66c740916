// DEM: narrow phase (C1, C2, exact spheres, symmetry), contact forces (D1:
// Hertz peak force and contact time, restitution of the damping model, Coulomb
// saturation), conservation (energy without dissipation, linear and angular
// momentum always), thread independence. physics.md section 4 "Contacts".
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <random>

#include "core/dem.hpp"

using namespace lbdem;
using dem::M3;
using dem::V3;

namespace {

M3 random_rotation(std::mt19937_64& g) {
  std::normal_distribution<double> N(0, 1);
  Eigen::Quaterniond q(N(g), N(g), N(g), N(g));
  return q.normalized().toRotationMatrix();
}

// Independent Perram-Wertheim maximum: golden-section search on F(l) with full
// matrix inverses (no shared code with the production solve).
double pw_max(const dem::Spheroid& A, const dem::Spheroid& B) {
  const M3 Ai = A.shape_inv(), Bi = B.shape_inv();
  const V3 r = B.x - A.x;
  auto F = [&](double l) { return l * (1 - l) * r.dot(((1 - l) * Ai + l * Bi).inverse() * r); };
  double lo = 0, hi = 1;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 200; ++it) {
    const double m1 = hi - g * (hi - lo), m2 = lo + g * (hi - lo);
    if (F(m1) < F(m2)) lo = m1; else hi = m2;
  }
  return F(0.5 * (lo + hi));
}

}  // namespace

// C1: aligned (5, 5, 2) spheroids 3.9 apart along the axis or 9.9 sideways
// overlap by 0.1 (to 1e-6); the same for any common rotation of the pair.
TEST(NarrowPhase, C1AlignedOverlap) {
  std::mt19937_64 g(11);
  for (int trial = 0; trial < 20; ++trial) {
    const M3 R = trial == 0 ? M3::Identity() : random_rotation(g);
    for (const V3& sep : {V3(0, 0, 3.9), V3(9.9, 0, 0), V3(0, 9.9, 0)}) {
      const dem::Spheroid A{V3(1, 2, 3), R, 5, 2}, B{V3(1, 2, 3) + R * sep, R, 5, 2};
      const dem::Contact c = dem::contact_spheroids(A, B);
      EXPECT_TRUE(c.touching);
      EXPECT_NEAR(c.delta, 0.1, 1e-6) << "trial " << trial << " sep " << sep.transpose();
      EXPECT_NEAR(c.normal.dot((R * sep).normalized()), 1.0, 1e-9);
    }
  }
}

// C2: at the tangency found by bisection on the Perram-Wertheim function (F = 1)
// the contact algorithm reports delta within 1e-6 of 0, for random orientations.
TEST(NarrowPhase, C2TangencyFromPerramWertheim) {
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> U(0.3, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    const double a1 = 5 * U(g), c1 = 5 * U(g), a2 = 5 * U(g), c2 = 5 * U(g);
    const M3 RA = random_rotation(g), RB = random_rotation(g);
    const V3 u = random_rotation(g).col(0);
    double lo = 0.0, hi = 30.0;  // distance along u: overlapping at lo, apart at hi
    for (int it = 0; it < 200; ++it) {
      const double d = 0.5 * (lo + hi);
      const dem::Spheroid A{V3::Zero(), RA, a1, c1}, B{d * u, RB, a2, c2};
      (pw_max(A, B) < 1 ? lo : hi) = d;
    }
    const dem::Spheroid A{V3::Zero(), RA, a1, c1}, B{0.5 * (lo + hi) * u, RB, a2, c2};
    const dem::Contact c = dem::contact_spheroids(A, B);
    EXPECT_TRUE(c.ok);
    EXPECT_NEAR(c.delta, 0.0, 1e-6) << "trial " << trial;
    EXPECT_NEAR(c.pw, 1.0, 1e-9);
    // Moved 0.01 closer, they overlap; 0.01 apart, they do not.
    dem::Spheroid Bc = B, Bf = B;
    Bc.x -= 0.01 * u;
    Bf.x += 0.01 * u;
    EXPECT_TRUE(dem::contact_spheroids(A, Bc).touching);
    EXPECT_FALSE(dem::contact_spheroids(A, Bf).touching);
  }
}

// The general solve applied to spheres gives the exact distance result.
TEST(NarrowPhase, GeneralSolveMatchesExactSpheres) {
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> U(0.5, 5.0), D(-6, 6);
  for (int trial = 0; trial < 200; ++trial) {
    const double ra = U(g), rb = U(g);
    const V3 xb(D(g), D(g), D(g));
    const dem::Spheroid A{V3::Zero(), random_rotation(g), ra, ra}, B{xb, random_rotation(g), rb, rb};
    const dem::Contact c = dem::contact_spheroids(A, B, 0.5, false);
    if (xb.norm() > ra + rb) continue;  // separated: only the touching overlap is defined exactly
    EXPECT_NEAR(c.delta, ra + rb - xb.norm(), 1e-9);
    EXPECT_NEAR(c.normal.dot(xb.normalized()), 1.0, 1e-12);
    EXPECT_NEAR(c.R_eff, ra * rb / (ra + rb), 1e-9 * ra);
    EXPECT_LT((c.point - (ra - 0.5 * c.delta) * xb.normalized()).norm(), 1e-9);
  }
}

// Swapping the pair flips the normal and keeps the overlap and the contact point.
TEST(NarrowPhase, SwapAntisymmetry) {
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> D(-7, 7);
  int touching = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const dem::Spheroid A{V3::Zero(), random_rotation(g), 5, 2}, B{V3(D(g), D(g), D(g)), random_rotation(g), 4.37, 2.73};
    const dem::Contact ab = dem::contact_spheroids(A, B), ba = dem::contact_spheroids(B, A);
    if (!ab.touching) continue;
    ++touching;
    EXPECT_TRUE(ba.touching);
    EXPECT_LT((ab.normal + ba.normal).norm(), 1e-9);
    EXPECT_NEAR(ab.delta, ba.delta, 1e-9);
    EXPECT_LT((ab.point - ba.point).norm(), 1e-9);
    EXPECT_NEAR(ab.R_eff, ba.R_eff, 1e-9 * ab.R_eff);
  }
  EXPECT_GT(touching, 20);
}

// Curvature radii of a (5, 5, 2) oblate: face 12.5 (both), rim 0.8 and 5
// (physics.md section 3); Hertz radius against a plane = sqrt(R1 R2).
TEST(NarrowPhase, CurvatureRadiiAndPlane) {
  const dem::Spheroid S{V3::Zero(), M3::Identity(), 5, 2};
  const dem::Curvature pole = dem::spheroid_curvature(S, V3(0, 0, 2));
  EXPECT_NEAR(pole.R1, 12.5, 1e-12);
  EXPECT_NEAR(pole.R2, 12.5, 1e-12);
  const dem::Curvature rim = dem::spheroid_curvature(S, V3(5, 0, 0));
  EXPECT_NEAR(rim.R1, 0.8, 1e-12);
  EXPECT_NEAR(rim.R2, 5.0, 1e-12);
  // Plane contact against a brute-force minimum over surface points, random orientations.
  std::mt19937_64 g(9);
  for (int trial = 0; trial < 20; ++trial) {
    const dem::Spheroid A{V3(3, 4.5, 7), random_rotation(g), 5, 2};
    const dem::Contact c = dem::contact_plane(A, V3(0, 0, 0), V3::UnitY());
    double ymin = 1e9;
    for (int i = 0; i <= 400; ++i)
      for (int j = 0; j < 400; ++j) {
        const double th = M_PI * i / 400, ph = 2 * M_PI * j / 400;
        const V3 pb(5 * std::sin(th) * std::cos(ph), 5 * std::sin(th) * std::sin(ph), 2 * std::cos(th));
        ymin = std::min(ymin, (A.x + A.R * pb).y());
      }
    EXPECT_NEAR(c.delta, -ymin, 2e-3);  // the sampled minimum is within ~1e-3 of the true one
    EXPECT_GE(c.delta, -ymin - 1e-12);  // and never below it
    const dem::Curvature k = dem::spheroid_curvature(A, c.pA);
    EXPECT_NEAR(c.R_eff, std::sqrt(k.R1 * k.R2), 1e-12);
  }
}

namespace {

// Head-on or oblique two-body set-up in vacuum (no walls, no periodicity).
struct TwoBody {
  Particles p;
  DemParams prm;
  TwoBody(double r1a, double r2a, double r1b, double r2b, double gap, V3 va, V3 vb, double E = 6.95,
          double damping = 0, double friction = 0, V3 offset = V3::Zero(), M3 RA = M3::Identity(),
          M3 RB = M3::Identity()) {
    p.add(V3(50, 50, 50), Eigen::Quaterniond(RA), r1a, r2a, 1.2);
    p.add(V3(50, 50, 50) + V3(std::max(r1a, r2a) + std::max(r1b, r2b) + gap, 0, 0) + offset,
          Eigen::Quaterniond(RB), r1b, r2b, 1.2);
    p.vx[0] = va.x(); p.vy[0] = va.y(); p.vz[0] = va.z();
    p.vx[1] = vb.x(); p.vy[1] = vb.y(); p.vz[1] = vb.z();
    prm.E = E;
    prm.poisson = 0.3;
    prm.damping = damping;
    prm.friction = friction;
    prm.box = {1000, 1000, 1000};
    prm.periodic = {false, false, false};
    prm.walls = false;
    prm.skin = 1;
  }
  double energy() const {
    double e = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Eigen::Quaterniond q = p.orientation(i);
      const V3 wb = q.conjugate() * p.omega(i);
      e += 0.5 * p.mass[i] * p.velocity(i).squaredNorm() +
           0.5 * (p.I1[i] * (wb.x() * wb.x() + wb.y() * wb.y()) + p.I3[i] * wb.z() * wb.z());
    }
    return e;
  }
};

double hertz_integral() {  // int_0^1 dx / sqrt(1 - x^(5/2)), with x = 1 - u^2
  const int n = 200000;
  double s = 0;
  for (int k = 0; k < n; ++k) {
    const double u = (k + 0.5) / n, x = 1 - u * u;
    s += 2 * u / std::sqrt(1 - std::pow(x, 2.5)) / n;
  }
  return s;
}

}  // namespace

// D1: head-on collision of two spheres (radius 7.48 cells, the alpha = 1 particle
// of the paper; E in lattice units of the paper's scales). Peak force and contact
// time against Hertz theory (Johnson 1985, sec. 11.4) within 2 %.
TEST(ContactForce, D1HertzHeadOn) {
  const double R = 7.48, v = 3e-3;  // relative approach speed 2v
  TwoBody tb(R, R, R, R, 0.5, V3(v, 0, 0), V3(-v, 0, 0));
  Dem d(tb.p, tb.prm);
  double Fmax = 0, t_in = -1, t_out = -1, prev_delta = -1;
  for (int t = 0; t < 4000 && t_out < 0; ++t) {
    d.advance(1.0);
    const double delta = 2 * R - (tb.p.x[1] - tb.p.x[0]);
    if (!d.contacts().empty()) Fmax = std::max(Fmax, d.contacts()[0].force.norm());
    // positions after step t+1; interpolate the crossings of delta = 0
    if (prev_delta <= 0 && delta > 0) t_in = t + 1 - delta / (delta - prev_delta);
    if (prev_delta > 0 && delta <= 0) t_out = t + 1 - delta / (delta - prev_delta);
    prev_delta = delta;
  }
  const double m = tb.p.mass[0], ms = m / 2, Rs = R / 2, Es = tb.prm.E / (2 * (1 - 0.09));
  const double vrel = 2 * v;
  const double dmax = std::pow(15 * ms * vrel * vrel / (16 * Es * std::sqrt(Rs)), 0.4);
  const double F_theory = 4.0 / 3.0 * Es * std::sqrt(Rs) * std::pow(dmax, 1.5);
  const double tc_theory = 2 * hertz_integral() * dmax / vrel;
  ASSERT_GT(t_out, 0);
  std::printf("D1 Hertz: peak force / theory %.5f, contact time / theory %.5f (%.1f steps)\n",
              Fmax / F_theory, (t_out - t_in) / tc_theory, tc_theory);
  EXPECT_NEAR(Fmax / F_theory, 1.0, 0.02);
  EXPECT_NEAR((t_out - t_in) / tc_theory, 1.0, 0.02);
  EXPECT_GT(tc_theory, 30);  // the collision is resolved by many steps
  // Without damping the rebound speed equals the approach speed (energy, below).
  EXPECT_NEAR(tb.p.vx[1] - tb.p.vx[0], vrel, 0.01 * vrel);
}

// D1: the damping model gives its documented restitution (dem_force.hpp) within 1 %.
TEST(ContactForce, D1RestitutionOfDampingModel) {
  for (double cn : {0.1, 0.5}) {
    const double e_ref = dem::restitution_coefficient(cn);
    // approach speeds of the paper's shear flow (gamma_dot r* ~ 3e-4 per step) and 10x
    // that with 4 DEM sub-steps
    for (double v : {2e-4, 1e-3, 3e-3}) {
      const double R = 7.48;
      TwoBody tb(R, R, R, R, 0.5, V3(v, 0, 0), V3(-v, 0, 0), 6.95, cn);
      if (v > 2e-3) tb.prm.substeps = 4;
      Dem d(tb.p, tb.prm);
      for (int t = 0; t < 12000; ++t) d.advance(1.0);
      const double e = (tb.p.vx[1] - tb.p.vx[0]) / (2 * v);
      std::printf("D1 restitution c_n %.2f v %.0e: %.5f, reference %.5f\n", cn, v, e, e_ref);
      EXPECT_NEAR(e / e_ref, 1.0, 0.01) << "c_n " << cn << " v " << v;
    }
  }
  // The documented values (docs/validation.md) and a physical range.
  EXPECT_GT(dem::restitution_coefficient(0.5), 0.05);
  EXPECT_LT(dem::restitution_coefficient(0.5), 0.6);
  EXPECT_NEAR(dem::restitution_coefficient(0.0), 1.0, 1e-4);
}

// D1: a sliding contact saturates at mu_s F_n exactly: a fixed sphere pressed into
// the bottom wall while the wall moves tangentially.
TEST(ContactForce, D1CoulombSaturation) {
  Particles p;
  p.add(V3(20, 7.48 - 0.05, 20), Eigen::Quaterniond::Identity(), 7.48, 7.48, 1.2, Motion::Fixed);
  DemParams prm;
  prm.E = 6.95; prm.friction = 0.27; prm.damping = 0.5;
  prm.box = {100, 100, 100};
  prm.wall_u_bottom = 1e-3;
  Dem d(p, prm);
  bool slid = false;
  for (int t = 0; t < 2000; ++t) {
    d.compute_forces(1.0);
    ASSERT_EQ(d.contacts().size(), 1u);
    const ContactRecord& c = d.contacts()[0];
    const double Fn = c.force.dot(c.normal), Ft = (c.force - Fn * c.normal).norm();
    EXPECT_LE(Ft, 0.27 * Fn * (1 + 1e-14));
    if (c.sliding) {
      slid = true;
      EXPECT_NEAR(Ft / Fn, 0.27, 1e-14);
      // the friction on the particle points along the wall's motion
      EXPECT_GT(p.cfx[0], 0);
    }
  }
  EXPECT_TRUE(slid);
}

// Newton's third law and the torque balance about the contact point, for
// spheroid pairs with friction.
TEST(ContactForce, ThirdLawAndTorqueBalance) {
  std::mt19937_64 g(21);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    TwoBody tb(5, 2, 4.37, 2.73, -1.0, V3(1e-3, 2e-4, 0), V3(-1e-3, 0, 3e-4), 6.95, 0.5, 0.27,
               V3(0, 1.5, -1.0), random_rotation(g), random_rotation(g));
    tb.p.wx[0] = 1e-3; tb.p.wz[1] = -2e-3;
    Dem d(tb.p, tb.prm);
    for (int t = 0; t < 3; ++t) d.advance(1.0);
    d.compute_forces(1.0);
    if (d.contacts().empty()) continue;
    ++checked;
    const ContactRecord& c = d.contacts()[0];
    const V3 F0(tb.p.cfx[0], tb.p.cfy[0], tb.p.cfz[0]), F1(tb.p.cfx[1], tb.p.cfy[1], tb.p.cfz[1]);
    EXPECT_LT((F0 + F1).norm(), 1e-15 * F0.norm() + 1e-300);
    V3 Tc = V3::Zero();  // total torque about the contact point
    for (int i = 0; i < 2; ++i)
      Tc += V3(tb.p.ctx[i], tb.p.cty[i], tb.p.ctz[i]) +
            (tb.p.position(i) - c.point).cross(V3(tb.p.cfx[i], tb.p.cfy[i], tb.p.cfz[i]));
    EXPECT_LT(Tc.norm(), 1e-12 * F0.norm() * 5);
  }
  EXPECT_GT(checked, 10);
}

// Energy: without damping and friction, a collision keeps the kinetic energy to
// integrator order (second: the error shrinks about 4x when dt halves). Cases where
// the contact force is the gradient of a potential: spheres off-centre, and
// oblate spheroids face to face. (For general spheroid orientations the Hertz
// force with a varying R_eff is not conservative; docs/validation.md reports the
// measured energy change.)
TEST(ContactForce, EnergyConservedToSecondOrder) {
  struct Case { double a, c; V3 offset; };
  for (const Case& k : {Case{7.48, 7.48, V3(0, 6.0, 2.0)}, Case{5, 2, V3::Zero()}}) {
    const M3 R = Eigen::AngleAxisd(M_PI / 2, V3::UnitY()).toRotationMatrix();  // axis along x
    double err[2];
    for (int level = 0; level < 2; ++level) {
      const double dt = level == 0 ? 1.0 : 0.5;
      const double gap = 0.3 - (k.a == k.c ? 0 : 2 * (k.a - k.c));
      TwoBody tb(k.a, k.c, k.a, k.c, gap, V3(4e-3, 0, 0), V3(-4e-3, 0, 0), 6.95, 0, 0, k.offset, R, R);
      const double E0 = tb.energy();
      Dem d(tb.p, tb.prm);
      bool touched = false;
      for (int t = 0; t < int(3000 / dt); ++t) {
        d.advance(dt);
        touched |= !d.contacts().empty();
      }
      ASSERT_TRUE(touched);
      ASSERT_TRUE(d.contacts().empty());
      err[level] = std::fabs(tb.energy() / E0 - 1);
    }
    EXPECT_LT(err[0], 1e-3);
    const double order = std::log2(err[0] / err[1]);
    // at least second order (the exit phase relative to the steps can make the
    // observed order higher, never lower)
    EXPECT_GT(order, 1.5) << err[0] << " " << err[1];
    std::printf("energy error a=%g c=%g: dt=1 %.3e, dt=1/2 %.3e, order %.2f\n", k.a, k.c, err[0], err[1], order);
  }
}

// Linear and angular momentum of a cluster of colliding spheroids (with damping and
// friction) are conserved to round-off.
TEST(ContactForce, MomentumConservedToRoundOff) {
  std::mt19937_64 g(8);
  std::uniform_real_distribution<double> U(-1, 1);
  Particles p;
  for (int i = 0; i < 27; ++i) {
    const V3 x(40 + 11 * (i % 3) + U(g), 40 + 11 * ((i / 3) % 3) + U(g), 40 + 11 * (i / 9) + U(g));
    p.add(x, Eigen::Quaterniond(random_rotation(g)), 5, 2, 1.2);
    const V3 toward = (V3(51, 51, 51) - x) * 2e-4;
    p.vx[i] = toward.x() + 1e-3 * U(g); p.vy[i] = toward.y() + 1e-3 * U(g); p.vz[i] = toward.z() + 1e-3 * U(g);
    p.wx[i] = 1e-3 * U(g); p.wy[i] = 1e-3 * U(g); p.wz[i] = 1e-3 * U(g);
  }
  DemParams prm;
  prm.E = 6.95;
  prm.box = {1000, 1000, 1000};
  prm.periodic = {false, false, false};
  prm.walls = false;
  auto momenta = [&](V3& P, V3& L) {
    P.setZero(); L.setZero();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Eigen::Quaterniond q = p.orientation(i);
      const V3 Lb = V3(p.I1[i], p.I1[i], p.I3[i]).cwiseProduct(q.conjugate() * p.omega(i));
      P += p.mass[i] * p.velocity(i);
      L += p.mass[i] * p.position(i).cross(p.velocity(i)) + q * Lb;
    }
  };
  V3 P0, L0, P, L;
  momenta(P0, L0);
  Dem d(p, prm);
  long contacts = 0;
  for (int t = 0; t < 3000; ++t) {
    d.advance(1.0);
    contacts += long(d.contacts().size());
  }
  momenta(P, L);
  EXPECT_GT(contacts, 100);
  double pscale = 0, lscale = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    pscale += p.mass[i] * 1e-3;
    lscale += p.mass[i] * 60 * 1e-3;
  }
  EXPECT_LT((P - P0).norm() / pscale, 1e-13);
  EXPECT_LT((L - L0).norm() / lscale, 1e-12);
}

// The same forces, bit for bit, at 1 and 2 threads.
TEST(Dem, ThreadCountDoesNotChangeForces) {
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    std::mt19937_64 g(2);
    std::uniform_real_distribution<double> U(0, 1);
    Particles p;
    for (int i = 0; i < 200; ++i)
      p.add(V3(60 * U(g), 5 + 40 * U(g), 60 * U(g)), Eigen::Quaterniond(random_rotation(g)), 5, 2, 1.2);
    DemParams prm;
    prm.E = 6.95;
    prm.box = {60, 50, 60};
    Dem d(p, prm);
    for (int t = 0; t < 20; ++t) d.advance(1.0);
    std::vector<double> out = p.x;
    out.insert(out.end(), p.cfx.begin(), p.cfx.end());
    out.insert(out.end(), p.ctz.begin(), p.ctz.end());
    return out;
  };
  const std::vector<double> a = run(1), b = run(2);
  omp_set_num_threads(omp_get_num_procs());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << i;
}

// The coupled step with contacts (fluid + coupling + DEM, a small dense sheared
// suspension touching the walls) gives the same bits at 1 and 2 threads and keeps
// every overlap small (Hertz contacts at the paper's stiffness: below 2 % of r*);
// every contact satisfies G1 and every sample S2 (physics.md section 4).
#include "core/coupling.hpp"
#include "core/packing.hpp"
#include "core/rheology.hpp"
TEST(Dem, CoupledSuspensionThreadsBitwiseAndOverlapsSmall) {
  auto run = [](int threads, double& worst) {
    omp_set_num_threads(threads);
    const int nx = 64, ny = 40, nz = 32;
    const double shear = 4e-4;  // faster than the paper so that contacts happen in 300 steps
    Fluid<double> fl(couette_params(nx, ny, nz, 1.0, shear));
    fl.initialise([&](int, int y, int) { return couette_state(y, ny, shear); });
    PackingSpec sp;
    sp.box = {double(nx), double(ny), double(nz)};
    sp.r1 = 5; sp.r2 = 2; sp.n = 60; sp.gap = 0.0;  // phi = 0.31
    const PackingResult pr = pack_spheroids(sp);
    EXPECT_TRUE(pr.ok);
    Particles p;
    for (std::size_t i = 0; i < pr.x.size(); ++i) {
      p.add(pr.x[i], pr.q[i], 5, 2, 1.2);
      p.vx[i] = shear * (p.y[i] - 0.5 * ny);
      p.wz[i] = -0.5 * shear;
    }
    ParticleCoupling<double> c(fl, p);
    DemParams prm;
    prm.E = 6.944;
    prm.box = {double(nx), double(ny), double(nz)};
    prm.wall_u_bottom = -0.5 * shear * ny;
    prm.wall_u_top = 0.5 * shear * ny;
    Dem d(p, prm);
    c.set_dem(&d);
    worst = 0;
    long contacts = 0;
    const double rs = std::cbrt(5.0 * 5 * 2);
    for (int t = 0; t < 300; ++t) {
      c.step();
      for (const ContactRecord& k : d.contacts()) {
        worst = std::max(worst, k.delta);
        // physics.md G1: R_d = |r_ij| / (2 r*) within [r2/r*, r1/r*] up to the overlap
        if (k.j >= 0) {
          EXPECT_GE(k.rij.norm() / (2 * rs), (2 * 2 - k.delta) / (2 * rs) - 1e-12);
          EXPECT_LE(k.rij.norm() / (2 * rs), 5 / rs + 1e-12);
        }
      }
      contacts += long(d.contacts().size());
      // physics.md S2: repulsive contacts give tr Sigma^c < 0
      if (!d.contacts().empty()) {
        RheologySample rsmp;
        rheology_sample(rsmp, Sym6{}, p, &d.contacts(), double(nx) * ny * nz, rs);
        EXPECT_LT(rsmp.contact[0] + rsmp.contact[1] + rsmp.contact[2], 0.0);
      }
    }
    EXPECT_GT(contacts, 0);
    std::vector<double> out = p.x;
    out.insert(out.end(), p.y.begin(), p.y.end());
    out.insert(out.end(), p.qx.begin(), p.qx.end());
    out.insert(out.end(), p.cfx.begin(), p.cfx.end());
    return out;
  };
  double w1, w2;
  const std::vector<double> a = run(1, w1), b = run(2, w2);
  omp_set_num_threads(omp_get_num_procs());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << i;
  EXPECT_LT(w1, 0.02 * std::cbrt(5.0 * 5 * 2));
  std::printf("coupled suspension: largest overlap %.3g (r* = %.3f)\n", w1, std::cbrt(50.0));
}

// Stress: a head-on collision at high speed (v_rel = 0.1 lattice units, 30x the
// shear-flow approach speeds) is still resolved by the LB step: the rebound speed
// (no damping) is the approach speed within 1 %, and the peak overlap stays below
// 20 % of the radius (Hertz theory: 15 %).
TEST(ContactForce, HighSpeedHeadOnStaysResolved) {
  const double R = 7.48, v = 0.05;
  TwoBody tb(R, R, R, R, 0.5, V3(v, 0, 0), V3(-v, 0, 0));
  Dem d(tb.p, tb.prm);
  double dmax = 0;
  for (int t = 0; t < 400; ++t) {
    d.advance(1.0);
    for (const ContactRecord& c : d.contacts()) dmax = std::max(dmax, c.delta);
  }
  ASSERT_TRUE(std::isfinite(tb.p.vx[0]));
  EXPECT_NEAR((tb.p.vx[1] - tb.p.vx[0]) / (2 * v), 1.0, 0.01);
  EXPECT_LT(dmax, 0.2 * R);
  std::printf("high-speed head-on: peak overlap %.3f (%.1f %% of r)\n", dmax, 100 * dmax / R);
}
