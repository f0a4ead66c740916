// Packing generator: phi = 0.40 for every shape of physics.md section 1 in the
// paper channel (300 x 100 x 100 cells, dx = 0.5 um), no overlap (brute-force
// exact check), uniform positions, isotropic orientations (issue 4: <n n> within
// 0.02 of I/3; physics.md G2: half of the Lambert-projected axes inside radius 1,
// within 2 %), reproducible from the seed at any thread count.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "core/packing.hpp"
#include "kernels/dem_narrow.hpp"

using namespace lbdem;

namespace {

struct Shape { double r1, r2; };
// physics.md table, in cells of 0.5 um
constexpr Shape kShapes[] = {{10.0, 4.0}, {8.74, 5.46}, {7.94, 6.34}, {7.48, 7.48}};
constexpr long kN = 717;  // ceil(0.40 V / (4/3 pi r_ref^3)), r_ref = 3.683 um = 7.366 cells

PackingSpec spec(const Shape& s, std::uint64_t seed = 1) {
  PackingSpec sp;
  sp.box = {300, 100, 100};
  sp.r1 = s.r1;
  sp.r2 = s.r2;
  sp.n = kN;
  sp.seed = seed;
  // a guard against a packing that never gets there (about 11 s in release);
  // the ASan + UBSan build runs 20-90x slower, so it gets more wall time
#if defined(__SANITIZE_ADDRESS__)
  sp.max_seconds = 3000;
#else
  sp.max_seconds = 120;
#endif
  return sp;
}

// Largest overlap by brute force over all pairs (minimum image in x, z) and walls.
double brute_max_overlap(const PackingResult& r, const Shape& s) {
  const long n = long(r.x.size());
  double worst = -1e300;
  const double reach = 2 * std::max(s.r1, s.r2);
  std::vector<Eigen::Matrix3d> R(n);
  for (long i = 0; i < n; ++i) R[i] = r.q[i].toRotationMatrix();
  for (long i = 0; i < n; ++i) {
    const dem::Spheroid A{r.x[i], R[i], s.r1, s.r2};
    worst = std::max(worst, dem::contact_plane(A, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY()).delta);
    worst = std::max(worst, dem::contact_plane(A, Eigen::Vector3d(0, 100, 0), -Eigen::Vector3d::UnitY()).delta);
    for (long j = i + 1; j < n; ++j) {
      Eigen::Vector3d d = r.x[j] - r.x[i];
      d.x() -= 300 * std::round(d.x() / 300);
      d.z() -= 100 * std::round(d.z() / 100);
      if (d.squaredNorm() >= reach * reach) continue;
      const dem::Spheroid B{r.x[i] + d, R[j], s.r1, s.r2};
      worst = std::max(worst, dem::contact_spheroids(A, B).delta);
    }
  }
  return worst;
}

}  // namespace

class PackingPhi40 : public ::testing::TestWithParam<int> {};

TEST_P(PackingPhi40, ReachesTargetWithoutOverlapUniformAndIsotropic) {
  const Shape s = kShapes[GetParam()];
  const PackingResult r = pack_spheroids(spec(s));
  ASSERT_TRUE(r.ok) << r.message;
  const double phi = kN * 4.0 / 3.0 * M_PI * s.r1 * s.r1 * s.r2 / 3e6;
  EXPECT_GE(phi, 0.40);
  EXPECT_DOUBLE_EQ(r.phi, phi);
  EXPECT_EQ(r.max_overlap, 0.0);
  EXPECT_LT(brute_max_overlap(r, s), 0.0);  // every pair and wall strictly apart
  std::printf("alpha %.3f: phi %.4f in %.2f s, %ld sweeps\n", s.r2 / s.r1, r.phi, r.seconds, r.sweeps);

  // Orientation: <n n> = I/3 within 0.02 (issue 4); G2: Lambert projection.
  Eigen::Matrix3d nn = Eigen::Matrix3d::Zero();
  long inside = 0;
  for (const auto& q : r.q) {
    Eigen::Vector3d n = q * Eigen::Vector3d::UnitZ();
    nn += n * n.transpose() / double(kN);
    if (n.y() < 0) n = -n;
    const double X = std::sqrt(2 / (1 + n.y())) * n.x(), Z = std::sqrt(2 / (1 + n.y())) * n.z();
    inside += X * X + Z * Z < 1.0;
  }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(nn(a, b), a == b ? 1.0 / 3.0 : 0.0, 0.02) << a << b;
  EXPECT_NEAR(double(inside) / kN, 0.5, 0.01);  // 2 % of 0.5

  // Positions uniform across x and z (6 bins, each within 30 % of the mean: about
  // 3 sigma of a uniform sample of 120 per bin), and across the channel core in y
  // (centres farther than r_max from the walls: 4 bins within 30 %).
  for (int axis : {0, 2}) {
    const double L = axis == 0 ? 300 : 100;
    std::vector<int> bins(6, 0);
    for (const auto& x : r.x) ++bins[std::min(5, int(x[axis] / L * 6))];
    for (int b : bins) EXPECT_NEAR(b / (kN / 6.0), 1.0, 0.3) << "axis " << axis;
  }
  const double rmax = std::max(s.r1, s.r2);
  std::vector<int> ybins(4, 0);
  long core = 0;
  for (const auto& x : r.x)
    if (x.y() > rmax && x.y() < 100 - rmax) {
      ++ybins[std::min(3, int((x.y() - rmax) / (100 - 2 * rmax) * 4))];
      ++core;
    }
  for (int b : ybins) EXPECT_NEAR(b / (core / 4.0), 1.0, 0.3);
}

INSTANTIATE_TEST_SUITE_P(Shapes, PackingPhi40, ::testing::Values(0, 1, 2, 3));

// Same seed: the same packing at 1 and 2 threads; another seed: another packing.
TEST(Packing, ReproducibleFromSeedAtAnyThreadCount) {
  PackingSpec sp = spec(kShapes[1]);
  sp.n = 400;
  omp_set_num_threads(1);
  const PackingResult a = pack_spheroids(sp);
  omp_set_num_threads(2);
  const PackingResult b = pack_spheroids(sp);
  sp.seed = 2;
  const PackingResult c = pack_spheroids(sp);
  omp_set_num_threads(omp_get_num_procs());
  ASSERT_TRUE(a.ok && b.ok && c.ok);
  for (long i = 0; i < sp.n; ++i) {
    ASSERT_EQ(a.x[i], b.x[i]) << i;
    ASSERT_EQ(a.q[i].coeffs(), b.q[i].coeffs()) << i;
  }
  EXPECT_GT((a.x[0] - c.x[0]).norm(), 1e-6);
}

// An unreachable target ends with ok = false and a message, not a hang.
TEST(Packing, UnreachableTargetFailsCleanly) {
  PackingSpec sp = spec(kShapes[3]);
  sp.n = 1400;  // phi = 0.82 of spheres: beyond random close packing
  sp.max_seconds = 5;
  const PackingResult r = pack_spheroids(sp);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.message.empty());
  EXPECT_LT(r.phi, 0.75);
  EXPECT_LT(r.seconds, 30);
}
