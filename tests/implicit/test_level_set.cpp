#include "semform/implicit/level_set.h"
#include "semform/nurbs/construction.h"
#include "test_util.h"

#include <cstdio>
#include <functional>
#include <random>

using namespace semform;
using namespace semform::implicit;
using semform::test::kPi;
using semform::test::nearRel;
using semform::test::throwsInputError;

namespace {

/// RMS of (sampled - exact) signed distance over random points within two
/// voxels of the surface, and the worst error.
struct ErrorStats {
  double rms = 0, worst = 0;
};

ErrorStats sdfError(const LevelSet& ls, const std::function<Vec3(std::mt19937&)>& nearSurface,
                    const std::function<double(const Vec3&)>& exact, int samples = 4000) {
  std::mt19937 rng(31);
  double sum = 0, worst = 0;
  int n = 0;
  for (int k = 0; k < samples; ++k) {
    const Vec3 p = nearSurface(rng);
    const double e = exact(p);
    if (std::abs(e) > 2 * ls.voxelSize())
      continue;
    const double d = ls.distance(p) - e;
    sum += d * d;
    worst = std::max(worst, std::abs(d));
    ++n;
  }
  EXPECT_GT(n, samples / 10);
  const ErrorStats st{std::sqrt(sum / std::max(n, 1)), worst};
  std::printf("  sdf error: rms %.4g h, worst %.4g h over %d samples\n", st.rms / ls.voxelSize(),
              st.worst / ls.voxelSize(), n);
  return st;
}

double boxSdf(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  const Vec3 c = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  const Vec3 q = (p - c).cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

} // namespace

TEST(LevelSet, SphereDistancesAndVolume) {
  const double R = 1.0, h = R / 50;
  const LevelSet ls = sampleBrep(nurbs::makeSphere(R, 1e-9), {h}, "sphere");
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> T(-2 * h, 2 * h);
  const auto st = sdfError(
      ls, [&](std::mt19937& g) { return Vec3(Vec3(N(g), N(g), N(g)).normalized() * (R + T(g))); },
      [&](const Vec3& p) { return p.norm() - R; });
  EXPECT_LT(st.rms, 0.1 * h);
  EXPECT_TRUE(nearRel(ls.volume(), 4.0 / 3.0 * kPi * R * R * R, 0.005));
  EXPECT_TRUE(nearRel(ls.area(), 4 * kPi * R * R, 0.01));
  EXPECT_LT(ls.distance(Vec3::Zero()), 0);  // interior tiles: inside
  EXPECT_GT(ls.distance(Vec3(5, 0, 0)), 0); // background outside
  EXPECT_LE(ls.tessellationError(), h / 20 + 1e-15);
}

TEST(LevelSet, CylinderTorusBoxDistances) {
  const double h = 0.05;
  std::uniform_real_distribution<double> U(0, 1);
  {
    const double r = 1.0, H = 2.0;
    const LevelSet ls = sampleBrep(nurbs::makeCylinder(r, H, 1e-9), {h}, "cyl");
    const auto exact = [&](const Vec3& p) {
      const double dr = std::hypot(p.x(), p.y()) - r, dz = std::abs(p.z() - H / 2) - H / 2;
      return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0)) + std::min(std::max(dr, dz), 0.0);
    };
    const auto st = sdfError(
        ls, [&](std::mt19937& g) { return Vec3(2.4 * U(g) - 1.2, 2.4 * U(g) - 1.2, 2.4 * U(g) - 0.2); }, exact, 40000);
    EXPECT_LT(st.rms, 0.1 * h) << "cylinder";
    EXPECT_TRUE(nearRel(ls.volume(), kPi * r * r * H, 0.005));
  }
  {
    const double R = 3, r = 1;
    const LevelSet ls = sampleBrep(nurbs::makeTorus(R, r, 1e-9), {h}, "torus");
    const auto exact = [&](const Vec3& p) { return std::hypot(std::hypot(p.x(), p.y()) - R, p.z()) - r; };
    const auto st = sdfError(
        ls, [&](std::mt19937& g) { return Vec3(8.4 * U(g) - 4.2, 8.4 * U(g) - 4.2, 2.4 * U(g) - 1.2); }, exact, 60000);
    EXPECT_LT(st.rms, 0.1 * h) << "torus";
    EXPECT_TRUE(nearRel(ls.volume(), 2 * kPi * kPi * R * r * r, 0.005));
  }
  {
    const Vec3 size(2, 1.5, 1);
    const LevelSet ls = sampleBrep(nurbs::makeBox(size, 1e-9), {h}, "box");
    const auto st = sdfError(
        ls, [&](std::mt19937& g) { return Vec3(2.4 * U(g) - 0.2, 1.9 * U(g) - 0.2, 1.4 * U(g) - 0.2); },
        [&](const Vec3& p) { return boxSdf(p, Vec3::Zero(), size); }, 40000);
    EXPECT_LT(st.rms, 0.1 * h) << "box";
    EXPECT_TRUE(nearRel(ls.volume(), 3.0, 0.005));
  }
}

TEST(LevelSet, FaceIdsNameTheClosestFace) {
  const nurbs::Brep box = nurbs::makeBox(Vec3(2, 2, 2), 1e-9);
  const LevelSet ls = sampleBrep(box, {0.05}, "box");
  EXPECT_EQ(ls.faceId(Vec3(1, 1, 2.02)), box.findFace("end"));
  EXPECT_EQ(ls.faceId(Vec3(1, 1, -0.03)), box.findFace("start"));
  EXPECT_EQ(ls.faceId(Vec3(2.04, 1, 1)), box.findFace("lateral"));
  EXPECT_EQ(ls.faceId(Vec3(1, 1, 1)), -1); // deep inside: no narrow-band voxel
  EXPECT_GT(ls.activeVoxelCount(), 0u);
  EXPECT_GT(ls.memoryBytes(), 0u);
}

TEST(LevelSet, BadVoxelSizesAndBudgetsAreRefusedBeforeAllocating) {
  const nurbs::Brep s = nurbs::makeSphere(1, 1e-9);
  EXPECT_TRUE(throwsInputError([&] { sampleBrep(s, {0.0}, "s"); }, "voxel_size", "positive"));
  EXPECT_TRUE(throwsInputError([&] { sampleBrep(s, {-1.0}, "s"); }, "voxel_size", "positive"));
  EXPECT_TRUE(throwsInputError([&] { sampleBrep(s, {NAN}, "s"); }, "voxel_size", "positive"));
  EXPECT_TRUE(throwsInputError([&] { sampleBrep(s, {5.0}, "s"); }, "voxel_size", "larger than feature 's'"));
  SamplingOptions o;
  o.voxelSize = 1e-4;
  o.memoryBudget = 64u << 20;
  EXPECT_TRUE(throwsInputError([&] { sampleBrep(s, o, "s"); }, "memory", "MiB, more than the budget of 64 MiB"));
  EXPECT_GT(estimateSamplingBytes(s, o), o.memoryBudget);
  EXPECT_GT(physicalMemoryBytes(), 0u);
}

// The exact tier's share of the memory pre-flight is counted pair by pair:
// nothing for features that cannot meet, each mesh's part near the other
// for features that do, both whole for a seam (a blend on its parent).
TEST(LevelSet, TheExactTiersMemoryIsCountedForThePairsThatCanMeet) {
  const nurbs::Brep a = nurbs::makeCylinder(2, 10, 1e-9);
  const nurbs::Brep far = a.transformed(Eigen::Affine3d(Eigen::Translation3d(50, 0, 0)));
  const nurbs::Brep near = a.transformed(Eigen::Affine3d(Eigen::Translation3d(3, 0, 0)));
  const nurbs::Brep above = a.transformed(Eigen::Affine3d(Eigen::Translation3d(0, 0, 9)));
  const double h = 0.5;
  EXPECT_EQ(exactTierTransientBytes({&a, &far}, h), 0.0);
  const double sideBySide = exactTierTransientBytes({&a, &near}, h);
  const double endToEnd = exactTierTransientBytes({&a, &above}, h);
  EXPECT_GT(sideBySide, 0.0);
  EXPECT_GT(endToEnd, 0.0);
  EXPECT_LT(endToEnd, sideBySide); // a 1 mm overlap at the ends: little of either surface in the other's box
  const double seam = exactTierTransientBytes({&a, &above}, h, {0, 1});
  EXPECT_GT(seam, sideBySide); // a seam: both refined whole, at the finest figures
  // The far pair adds nothing to a model: the largest pair counts.
  EXPECT_EQ(exactTierTransientBytes({&a, &near, &far}, h), sideBySide);
}
