#include "semform/nurbs/basis.h"
#include "semform/nurbs/knot_vector.h"
#include "test_util.h"

#include <random>

using namespace semform::nurbs;
using semform::test::throwsInputError;

TEST(KnotVector, NurbsBookExample2_3Basis) {
  // The NURBS Book Ex. 2.3: U = {0,0,0,1,2,3,4,4,5,5,5}, p = 2, u = 5/2:
  // N_{2,2} = 1/8, N_{3,2} = 6/8, N_{4,2} = 1/8 on span 4.
  const KnotVector kv({0, 0, 0, 1, 2, 3, 4, 4, 5, 5, 5}, 2);
  const int span = kv.findSpan(2.5);
  EXPECT_EQ(span, 4);
  double N[3];
  basisFunctions(kv, span, 2.5, N);
  EXPECT_NEAR(N[0], 1.0 / 8, 1e-15);
  EXPECT_NEAR(N[1], 6.0 / 8, 1e-15);
  EXPECT_NEAR(N[2], 1.0 / 8, 1e-15);
  // Derivatives (Ex. 2.4): N'_{2,2} = -1/2, N'_{3,2} = 0, N'_{4,2} = 1/2; second: 1, -2, 1.
  double D[9];
  basisFunctionDerivatives(kv, span, 2.5, 2, D);
  EXPECT_NEAR(D[3], -0.5, 1e-15);
  EXPECT_NEAR(D[4], 0.0, 1e-15);
  EXPECT_NEAR(D[5], 0.5, 1e-15);
  EXPECT_NEAR(D[6], 1.0, 1e-14);
  EXPECT_NEAR(D[7], -2.0, 1e-14);
  EXPECT_NEAR(D[8], 1.0, 1e-14);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(basisFunction(kv, 2 + i, 2.5), N[i], 1e-15);
}

TEST(KnotVector, PartitionOfUnityAndDerivativesSumToZero) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> U01(0, 1);
  for (int p = 1; p <= 5; ++p) {
    std::vector<double> k(static_cast<std::size_t>(p + 1), 0.0);
    double x = 0;
    for (int i = 0; i < 6; ++i)
      k.push_back(x += 0.1 + U01(rng));
    for (int i = 0; i < p; ++i)
      k.push_back(k.back());
    const KnotVector kv(k, p);
    for (int s = 0; s < 50; ++s) {
      const double u = kv.domainStart() + U01(rng) * (kv.domainEnd() - kv.domainStart());
      const int span = kv.findSpan(u);
      std::vector<double> D(static_cast<std::size_t>(2 * (p + 1)));
      basisFunctionDerivatives(kv, span, u, 1, D.data());
      double sum = 0, dsum = 0;
      for (int j = 0; j <= p; ++j) {
        sum += D[static_cast<std::size_t>(j)];
        dsum += D[static_cast<std::size_t>(p + 1 + j)];
        EXPECT_NEAR(basisFunction(kv, span - p + j, u), D[static_cast<std::size_t>(j)], 1e-13);
      }
      EXPECT_NEAR(sum, 1.0, 1e-14);
      EXPECT_NEAR(dsum, 0.0, 1e-11);
    }
  }
}

TEST(KnotVector, SpanAtDomainEndsAndMultiplicity) {
  const KnotVector kv({0, 0, 0, 0.5, 0.5, 1, 1, 1}, 2);
  EXPECT_EQ(kv.findSpan(0.0), 2);
  EXPECT_EQ(kv.findSpan(1.0), 4);
  EXPECT_EQ(kv.findSpan(0.5), 4);
  EXPECT_EQ(kv.multiplicity(0.5), 2);
  EXPECT_EQ(kv.multiplicity(0.3), 0);
  EXPECT_TRUE(kv.isClamped());
  EXPECT_EQ(kv.basisCount(), 5u);
  const auto g = kv.greville();
  ASSERT_EQ(g.size(), 5u);
  EXPECT_DOUBLE_EQ(g[2], 0.5);
}

TEST(KnotVector, RejectsEveryInvalidRuleNamingTheItem) {
  EXPECT_TRUE(throwsInputError([] { KnotVector({0, 0, 1, 1}, 0); }, "degree", "at least 1"));
  EXPECT_TRUE(throwsInputError([] { KnotVector({0, 0, 1}, 1); }, "knots", "at least 4"));
  EXPECT_TRUE(throwsInputError([] { KnotVector({0, 0, 0.7, 0.5, 1, 1}, 1); }, "knots[3]", "non-decreasing"));
  EXPECT_TRUE(throwsInputError([] { KnotVector({0, 0, std::nan(""), 1, 1}, 1); }, "knots[2]", "finite"));
  EXPECT_TRUE(throwsInputError([] { KnotVector({0, 0, INFINITY, 1, 1}, 1); }, "knots[2]", "finite"));
  EXPECT_TRUE(throwsInputError([] { KnotVector({0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1}, 2); }, "knots[3]", "multiplicity 3"));
  EXPECT_TRUE(throwsInputError([] { KnotVector({0, 0, 0, 0, 1, 1, 1}, 2); }, "knots[0]", "more than degree + 1"));
  EXPECT_TRUE(throwsInputError([] { KnotVector({1, 1, 1, 1, 1, 1}, 2); }, "knots", "domain"));
  const KnotVector kv({0, 0, 0, 1, 1, 1}, 2);
  EXPECT_TRUE(throwsInputError([&] { kv.checkControlPointCount(4); }, "control_points", "expected 3"));
  EXPECT_NO_THROW(kv.checkControlPointCount(3));
  // Degree must be below the control point count.
  const KnotVector k2({0, 0, 1, 1}, 1);
  EXPECT_NO_THROW(k2.checkControlPointCount(2));
}
