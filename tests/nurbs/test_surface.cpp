#include "semform/nurbs/primitives.h"
#include "semform/nurbs/surface.h"
#include "test_util.h"

#include <random>

using namespace semform::nurbs;
using semform::test::kPi;
using semform::test::nearRel;
using semform::test::throwsInputError;

TEST(Surface, BilinearPatchCliExample) {
  const NurbsSurface s(1, 1, {0, 0, 1, 1}, {0, 0, 1, 1},
                       {{Vec3(0, 0, 0), Vec3(0, 1, 0)}, {Vec3(1, 0, 0), Vec3(1, 1, 1)}});
  EXPECT_LT((s.point(0.5, 0.5) - Vec3(0.5, 0.5, 0.25)).norm(), 1e-15);
  Vec3 d[4];
  s.derivatives(0.5, 0.5, 1, d);
  EXPECT_LT((d[2] - Vec3(1, 0, 0.5)).norm(), 1e-15); // S_u
  EXPECT_LT((d[1] - Vec3(0, 1, 0.5)).norm(), 1e-15); // S_v
}

TEST(Surface, SphereCurvaturesAndNormals) {
  const double r = 2.5;
  const NurbsSurface s = makeSphereSurface(Vec3(1, 1, 1), r);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(0.02, 0.98);
  for (int i = 0; i < 100; ++i) {
    const double u = U(rng), v = U(rng);
    const Vec3 p = s.point(u, v);
    EXPECT_TRUE(nearRel((p - Vec3(1, 1, 1)).norm(), r, 1e-12));
    const auto c = s.curvature(u, v);
    EXPECT_TRUE(nearRel(c.gaussian, 1 / (r * r), 1e-9));
    EXPECT_TRUE(nearRel(std::abs(c.mean), 1 / r, 1e-9));
    const Vec3 n = s.normal(u, v);
    EXPECT_NEAR(std::abs(n.dot((p - Vec3(1, 1, 1)).normalized())), 1.0, 1e-12);
  }
  // Poles: the normal is still defined (limit from the interior).
  EXPECT_NEAR(std::abs(s.normal(0.0, 0.3).z()), 1.0, 1e-5);
}

TEST(Surface, CylinderAndTorusCurvature) {
  const NurbsSurface cyl = makeCylinderSurface(Vec3::Zero(), Vec3::UnitZ(), 3.0, 5.0);
  const auto c = cyl.curvature(0.4, 0.3);
  EXPECT_NEAR(c.gaussian, 0.0, 1e-12);
  EXPECT_TRUE(nearRel(std::abs(c.mean), 1.0 / 6.0, 1e-10));
  EXPECT_TRUE(nearRel(std::max(std::abs(c.k1), std::abs(c.k2)), 1.0 / 3.0, 1e-10));
  // Torus: K = cos(phi) / (r (R + r cos(phi))); on the outer equator 1 / (r (R + r)).
  const double R = 5, r = 1;
  const NurbsSurface tor = makeTorusSurface(Vec3::Zero(), Vec3::UnitZ(), R, r);
  // The minor circle starts on its x axis, i.e. at the outer equator (u = 0).
  const auto k = tor.curvature(0.0, 0.37);
  EXPECT_TRUE(nearRel(k.gaussian, 1 / (r * (R + r)), 1e-9));
  const auto k2 = tor.curvature(0.5, 0.37); // inner equator
  EXPECT_TRUE(nearRel(k2.gaussian, -1 / (r * (R - r)), 1e-9));
}

TEST(Surface, RationalDerivativesMatchFiniteDifferences) {
  const NurbsSurface s = makeTorusSurface(Vec3(0.3, 0, 0), Vec3(0.1, 0.2, 1), 4, 1.5);
  const double h = 1e-5;
  for (auto [u, v] : {std::pair{0.13, 0.71}, std::pair{0.45, 0.55}, std::pair{0.9, 0.05}}) {
    Vec3 d[9];
    s.derivatives(u, v, 2, d);
    const Vec3 fu = (s.point(u + h, v) - s.point(u - h, v)) / (2 * h);
    const Vec3 fv = (s.point(u, v + h) - s.point(u, v - h)) / (2 * h);
    const Vec3 fuv =
        (s.point(u + h, v + h) - s.point(u + h, v - h) - s.point(u - h, v + h) + s.point(u - h, v - h)) / (4 * h * h);
    EXPECT_LT((d[3] - fu).norm(), 1e-5 * d[3].norm());
    EXPECT_LT((d[1] - fv).norm(), 1e-5 * d[1].norm());
    EXPECT_LT((d[4] - fuv).norm(), 1e-3 * std::max(1.0, d[4].norm()));
  }
}

TEST(Surface, IsoCurvesRefinementAndClosestPoint) {
  const NurbsSurface s = makeTorusSurface(Vec3::Zero(), Vec3::UnitZ(), 4, 1);
  const NurbsCurve cu = s.isoCurveAtU(0.3), cv = s.isoCurveAtV(0.6);
  const NurbsSurface r = s.refinedU({0.1, 0.33, 0.33}).refinedV({0.6, 0.77});
  for (int i = 0; i <= 20; ++i) {
    const double t = i / 20.0;
    EXPECT_LT((cu.point(t) - s.point(0.3, t)).norm(), 1e-13);
    EXPECT_LT((cv.point(t) - s.point(t, 0.6)).norm(), 1e-13);
    EXPECT_LT((r.point(t, 1 - t) - s.point(t, 1 - t)).norm(), 1e-12);
  }
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> X(-7, 7);
  for (int i = 0; i < 100; ++i) {
    const Vec3 p(X(rng), X(rng), X(rng));
    const double rho = std::hypot(p.x(), p.y());
    const double expect = std::abs(std::hypot(rho - 4, p.z()) - 1);
    EXPECT_NEAR(s.closestPoint(p).distance, expect, 1e-8) << p.transpose();
  }
}

TEST(Surface, GridEvaluationMatchesPointEvaluation) {
  const NurbsSurface s = makeTorusSurface(Vec3(1, 2, 3), Vec3(0.3, 0.1, 1), 4, 1.5);
  std::vector<double> us, vs;
  for (int i = 0; i <= 37; ++i)
    us.push_back(i / 37.0);
  for (int j = 0; j <= 23; ++j)
    vs.push_back(j / 23.0);
  std::vector<Vec3> out(us.size() * vs.size());
  s.evaluateGrid(us, vs, out.data());
  for (std::size_t i = 0; i < us.size(); ++i)
    for (std::size_t j = 0; j < vs.size(); ++j)
      EXPECT_LT((out[i * vs.size() + j] - s.point(us[i], vs[j])).norm(), 1e-13);
  us.push_back(1.5);
  EXPECT_TRUE(throwsInputError([&] { s.evaluateGrid(us, vs, out.data()); }, "us[38]", "outside"));
}

TEST(Surface, RejectsBadData) {
  const std::vector<std::vector<Vec3>> P{{Vec3(0, 0, 0), Vec3(0, 1, 0)}, {Vec3(1, 0, 0), Vec3(1, 1, 1)}};
  EXPECT_TRUE(throwsInputError(
      [&] {
        NurbsSurface(1, 1, {0, 0, 1, 1}, {0, 0, 1, 1}, P, {{1, 1}, {0, 1}});
      },
      "weights[1][0]", "positive"));
  EXPECT_TRUE(throwsInputError(
      [&] {
        NurbsSurface(1, 1, {0, 0, 1, 1}, {0, 0, 1, 0.5}, P);
      },
      "knots_v[3]", "non-decreasing"));
  EXPECT_TRUE(throwsInputError(
      [&] {
        NurbsSurface(1, 1, {0, 0, 1, 1}, {0, 0, 1, 1}, {P[0]});
      },
      "control_points", "rows"));
  EXPECT_TRUE(throwsInputError(
      [&] {
        NurbsSurface(1, 1, {0, 0, 1, 1}, {0, 0, 1, 1}, {{P[0][0], P[0][0]}, {P[0][0], P[0][0]}});
      },
      "control_points", "coincide"));
  const NurbsSurface s(1, 1, {0, 0, 1, 1}, {0, 0, 1, 1}, P);
  EXPECT_TRUE(throwsInputError([&] { s.checkParameters(0.5, 1.5); }, "v", "outside"));
}
