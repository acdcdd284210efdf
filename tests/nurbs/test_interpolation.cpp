#include "semform/nurbs/continuity.h"
#include "semform/nurbs/interpolation.h"
#include "test_util.h"

#include <random>

using namespace semform::nurbs;
using semform::test::throwsInputError;

namespace {
std::vector<Vec3> randomLoop(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> R(0.7, 1.3), Z(-0.2, 0.2);
  std::vector<Vec3> P;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * semform::test::kPi * i / n;
    const double r = 10 * R(rng);
    P.emplace_back(r * std::cos(a), r * std::sin(a), Z(rng));
  }
  return P;
}

/// The parameter at which the interpolant passes closest to q.
double hitError(const NurbsCurve& c, const Vec3& q) {
  return c.closestPoint(q).distance;
}
} // namespace

TEST(Interpolation, OpenCurvesPassThroughEveryPoint) {
  std::mt19937 rng(11);
  for (int p = 1; p <= 5; ++p)
    for (auto kind : {Parameterisation::Chord, Parameterisation::Centripetal}) {
      const auto Q = randomLoop(rng, 9);
      InterpolationOptions o;
      o.degree = p;
      o.parameterisation = kind;
      const NurbsCurve c = interpolate(Q, o);
      EXPECT_EQ(c.degree(), p);
      EXPECT_LT((c.point(0) - Q.front()).norm(), 1e-12);
      EXPECT_LT((c.point(1) - Q.back()).norm(), 1e-12);
      for (const auto& q : Q)
        EXPECT_LT(hitError(c, q), 1e-9) << "degree " << p;
    }
}

TEST(Interpolation, ClosedSeamIsCpMinusOne) {
  std::mt19937 rng(21);
  for (int p = 1; p <= 5; ++p) {
    const auto Q = randomLoop(rng, 8);
    InterpolationOptions o;
    o.degree = p;
    o.closed = true;
    const NurbsCurve c = interpolate(Q, o);
    for (const auto& q : Q)
      EXPECT_LT(hitError(c, q), 1e-9) << "degree " << p;
    EXPECT_LT((c.point(0) - Q[0]).norm(), 1e-11);
    // Periodic parameterisation: derivatives 0..p-1 agree at both ends.
    const auto a = c.derivatives(c.domainStart(), p);
    const auto b = c.derivatives(c.domainEnd(), p);
    for (int k = 0; k < p; ++k) {
      const double scale = std::max(1.0, a[static_cast<std::size_t>(k)].norm());
      EXPECT_LT((a[static_cast<std::size_t>(k)] - b[static_cast<std::size_t>(k)]).norm(), 1e-8 * scale)
          << "degree " << p << " derivative " << k;
    }
    // The p-th derivative generally jumps (the seam is exactly C^(p-1), not more).
    if (p >= 2) {
      const auto rep = curveKnotContinuity(c, c.domainStart());
      EXPECT_GE(static_cast<int>(rep.achieved), std::min(p - 1, 2)) << "degree " << p;
    }
  }
}

TEST(Interpolation, EndTangentsAreHonoured) {
  const std::vector<Vec3> Q{Vec3(0, 0, 0), Vec3(1, 1, 0), Vec3(2, 0, 0), Vec3(3, 1, 0)};
  InterpolationOptions o;
  o.startTangent = Vec3(0, 1, 0);
  o.endTangent = Vec3(1, 0, 0);
  const NurbsCurve c = interpolate(Q, o);
  EXPECT_LT((c.tangent(0) - Vec3(0, 1, 0)).norm(), 1e-12);
  EXPECT_LT((c.tangent(1) - Vec3(1, 0, 0)).norm(), 1e-12);
  for (const auto& q : Q)
    EXPECT_LT(hitError(c, q), 1e-9);
}

TEST(Interpolation, RejectsBadInput) {
  const std::vector<Vec3> Q{Vec3(0, 0, 0), Vec3(1, 1, 0), Vec3(2, 0, 0)};
  InterpolationOptions o;
  EXPECT_TRUE(throwsInputError([&] { interpolate(Q, o); }, "points", "at least 4"));
  o.degree = 6;
  EXPECT_TRUE(throwsInputError([&] { interpolate(Q, o); }, "degree", "1 to 5"));
  o.degree = 2;
  EXPECT_TRUE(throwsInputError([&] { interpolate({Q[0], Q[1], Q[1], Q[2]}, o); }, "points[2]", "coincides"));
  EXPECT_TRUE(throwsInputError([&] { interpolate({Q[0], Vec3(NAN, 0, 0), Q[2]}, o); }, "points[1]", "finite"));
  o.closed = true;
  o.startTangent = Vec3(1, 0, 0);
  EXPECT_TRUE(throwsInputError([&] { interpolate(Q, o); }, "start_tangent", "open"));
}
