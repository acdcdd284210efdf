#include "semform/nurbs/curve.h"
#include "semform/nurbs/primitives.h"
#include "test_util.h"

#include <random>

using namespace semform::nurbs;
using semform::test::kPi;
using semform::test::nearRel;
using semform::test::throwsInputError;

namespace {
NurbsCurve cubicBezierTwistedCubic() {
  // C(t) = (t, t^2, t^3) on [0, 1] as a cubic Bézier (monomial -> Bernstein).
  return NurbsCurve(3, {0, 0, 0, 0, 1, 1, 1, 1},
                    {Vec3(0, 0, 0), Vec3(1.0 / 3, 0, 0), Vec3(2.0 / 3, 1.0 / 3, 0), Vec3(1, 1, 1)});
}

NurbsCurve randomRationalCurve(std::mt19937& rng) {
  std::uniform_real_distribution<double> X(-5, 5), W(0.3, 3);
  std::vector<Vec3> P;
  std::vector<double> w;
  for (int i = 0; i < 7; ++i) {
    P.emplace_back(X(rng), X(rng), X(rng));
    w.push_back(W(rng));
  }
  return NurbsCurve(3, {0, 0, 0, 0, 0.2, 0.5, 0.5, 1, 1, 1, 1}, P, w);
}
} // namespace

TEST(Curve, RationalCircleIsExact) {
  const double r = 3.7;
  const NurbsCurve c = makeCircle(Vec3(1, 2, 3), Vec3(0.2, -0.3, 1.0), r);
  for (int i = 0; i <= 1000; ++i) {
    const double u = i / 1000.0;
    EXPECT_TRUE(nearRel((c.point(u) - Vec3(1, 2, 3)).norm(), r, 1e-12)) << "u = " << u;
    EXPECT_TRUE(nearRel(c.curvature(u), 1 / r, 1e-10)) << "u = " << u;
  }
  EXPECT_TRUE(nearRel(c.arcLength(), 2 * kPi * r, 1e-12));
  EXPECT_TRUE(c.isClosed(1e-12));
}

TEST(Curve, QuarterCircleCliExampleValues) {
  // The CLI.md example: quarter circle, weights (1, √2/2, 1).
  const NurbsCurve c(2, {0, 0, 0, 1, 1, 1}, {Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)}, {1, std::sqrt(0.5), 1});
  const auto d = c.derivatives(0.0, 2);
  EXPECT_NEAR(d[0].x(), 1.0, 1e-15);
  // C'(0) = 2 w1/w0 (P1 - P0) = (0, √2, 0).
  EXPECT_NEAR(d[1].y(), std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(d[1].x(), 0.0, 1e-14);
  EXPECT_NEAR(c.point(0.5).norm(), 1.0, 1e-15);
  EXPECT_NEAR(c.point(0.5).x(), c.point(0.5).y(), 1e-15);
}

TEST(Curve, CurvatureAndTorsionOfTwistedCubic) {
  const NurbsCurve c = cubicBezierTwistedCubic();
  for (double t : {0.0, 0.3, 0.5, 0.9, 1.0}) {
    const Vec3 d1(1, 2 * t, 3 * t * t), d2(0, 2, 6 * t), d3(0, 0, 6);
    const double k = d1.cross(d2).norm() / std::pow(d1.norm(), 3);
    const double tau = d1.cross(d2).dot(d3) / d1.cross(d2).squaredNorm();
    EXPECT_TRUE(nearRel(c.curvature(t), k, 1e-12));
    EXPECT_TRUE(nearRel(c.torsion(t), tau, 1e-12));
    EXPECT_NEAR((c.point(t) - Vec3(t, t * t, t * t * t)).norm(), 0, 1e-15);
  }
}

TEST(Curve, RationalDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(7);
  const NurbsCurve c = randomRationalCurve(rng);
  for (double u : {0.1, 0.35, 0.7}) {
    const auto d = c.derivatives(u, 3);
    const double h = 1e-5;
    const Vec3 fd1 = (c.point(u + h) - c.point(u - h)) / (2 * h);
    const Vec3 fd2 = (c.point(u + h) - 2 * c.point(u) + c.point(u - h)) / (h * h);
    EXPECT_LT((d[1] - fd1).norm(), 1e-6 * std::max(1.0, d[1].norm()));
    EXPECT_LT((d[2] - fd2).norm(), 1e-3 * std::max(1.0, d[2].norm()));
  }
}

TEST(Curve, KnotInsertionAndRefinementKeepTheShape) {
  std::mt19937 rng(99);
  const NurbsCurve c = randomRationalCurve(rng);
  const NurbsCurve c1 = c.withKnotInserted(0.3, 2);
  const NurbsCurve c2 = c.refined({0.1, 0.1, 0.5, 0.75, 0.9});
  EXPECT_EQ(c1.controlPointCount(), c.controlPointCount() + 2);
  EXPECT_EQ(c2.controlPointCount(), c.controlPointCount() + 5);
  for (int i = 0; i <= 400; ++i) {
    const double u = i / 400.0;
    EXPECT_LT((c1.point(u) - c.point(u)).norm(), 1e-12);
    EXPECT_LT((c2.point(u) - c.point(u)).norm(), 1e-12);
  }
  EXPECT_TRUE(throwsInputError([&] { c.withKnotInserted(0.5, 2); }, "knot", "exceed the degree"));
  EXPECT_TRUE(throwsInputError([&] { c.withKnotInserted(1.5); }, "knot", "outside"));
}

TEST(Curve, SplitSegmentReverseElevate) {
  std::mt19937 rng(5);
  const NurbsCurve c = randomRationalCurve(rng);
  const auto [a, b] = c.split(0.42);
  EXPECT_DOUBLE_EQ(a.domainEnd(), 0.42);
  EXPECT_DOUBLE_EQ(b.domainStart(), 0.42);
  for (int i = 0; i <= 100; ++i) {
    const double u = i / 100.0;
    const Vec3 p = c.point(u);
    const Vec3 q = u <= 0.42 ? a.point(u) : b.point(u);
    EXPECT_LT((p - q).norm(), 1e-12);
    EXPECT_LT((c.reversed().point(1.0 - u) - p).norm(), 1e-12);
  }
  const NurbsCurve e = c.degreeElevated(2);
  EXPECT_EQ(e.degree(), 5);
  for (int i = 0; i <= 100; ++i)
    EXPECT_LT((e.point(i / 100.0) - c.point(i / 100.0)).norm(), 1e-10);
  EXPECT_TRUE(nearRel(a.arcLength() + b.arcLength(), c.arcLength(), 1e-11));
}

TEST(Curve, ClosestPointIsRobust) {
  const NurbsCurve circle = makeCircle(Vec3::Zero(), Vec3::UnitZ(), 2.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> X(-6, 6);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p(X(rng), X(rng), X(rng));
    const auto cp = circle.closestPoint(p);
    const Vec3 radial(p.x(), p.y(), 0);
    const double expect = std::hypot(radial.norm() - 2.0, p.z());
    EXPECT_NEAR(cp.distance, expect, 1e-9) << p.transpose();
  }
  // Beyond the ends: clamped to the domain.
  const NurbsCurve line(1, {0, 0, 1, 1}, {Vec3(0, 0, 0), Vec3(1, 0, 0)});
  const auto cp = line.closestPoint(Vec3(3, 1, 0));
  EXPECT_DOUBLE_EQ(cp.u, 1.0);
  EXPECT_NEAR(cp.distance, std::sqrt(5.0), 1e-15);
}

TEST(Curve, RejectsBadDataNamingTheItem) {
  const std::vector<double> k{0, 0, 0, 1, 1, 1};
  const std::vector<Vec3> P{Vec3(0, 0, 0), Vec3(1, 1, 0), Vec3(2, 0, 0)};
  EXPECT_TRUE(throwsInputError([&] { NurbsCurve(2, k, P, {1, 0, 1}); }, "weights[1]", "positive"));
  EXPECT_TRUE(throwsInputError([&] { NurbsCurve(2, k, P, {1, -2, 1}); }, "weights[1]", "positive"));
  EXPECT_TRUE(throwsInputError([&] { NurbsCurve(2, k, P, {1, 1, std::nan("")}); }, "weights[2]", "finite"));
  EXPECT_TRUE(throwsInputError([&] { NurbsCurve(2, k, P, {1, 1}); }, "weights", "expected 3"));
  EXPECT_TRUE(throwsInputError([&] { NurbsCurve(2, k, {P[0], P[0], P[0]}); }, "control_points", "coincide"));
  EXPECT_TRUE(throwsInputError(
      [&] {
        NurbsCurve(2, k, {P[0], Vec3(0, NAN, 0), P[2]});
      },
      "control_points[1]", "finite"));
  EXPECT_TRUE(throwsInputError([&] { NurbsCurve(2, k, {P[0], P[1]}); }, "control_points", "expected 3"));
  EXPECT_TRUE(throwsInputError([&] { NurbsCurve(2, {0, 0, 0, 2, 1, 1, 1}, {P[0], P[1], P[2], P[0]}); }, "knots[4]"));
  const NurbsCurve c(2, k, P);
  EXPECT_TRUE(throwsInputError([&] { c.checkParameter(1.5); }, "u", "outside the knot domain"));
  EXPECT_TRUE(throwsInputError([&] { c.checkParameter(NAN); }, "u", "finite"));
}
