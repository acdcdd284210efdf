#include "semform/kernel/point_solver.h"
#include "test_util.h"

#include <random>

using namespace semform;
using K = PointConstraint::Kind;

namespace {
PointConstraint fix(const std::string& id, int p, const Vec3& at) {
  PointConstraint c;
  c.id = id;
  c.kind = K::Fix;
  c.points = {p};
  c.at = at;
  return c;
}
PointConstraint dist(const std::string& id, int p, int q, double d) {
  PointConstraint c;
  c.id = id;
  c.kind = K::Distance;
  c.points = {p, q};
  c.value = d;
  return c;
}
PointConstraint angle(const std::string& id, int p, int v, int q, double a) {
  PointConstraint c;
  c.id = id;
  c.kind = K::Angle;
  c.points = {p, v, q};
  c.value = a;
  return c;
}
PointConstraint plane(const std::string& id, std::vector<int> pts, const Vec3& n) {
  PointConstraint c;
  c.id = id;
  c.kind = K::Plane;
  c.points = std::move(pts);
  c.hasNormal = true;
  c.normal = n;
  return c;
}
std::vector<double> valuesOf(const PointSystem& s) {
  std::vector<double> v;
  for (const auto& c : s.constraints)
    v.push_back(c.value);
  return v;
}

/// Triangle a (fixed), b on the x axis, c above: sides ab, bc, ca.
PointSystem triangle(double ab, double bc, double ca) {
  PointSystem s;
  s.names = {"a", "b", "c"};
  s.prototype = {Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(1, 3, 0)};
  s.constraints = {fix("fa", 0, Vec3::Zero()), dist("ab", 0, 1, ab), dist("bc", 1, 2, bc), dist("ca", 2, 0, ca),
                   plane("pl", {0, 1, 2}, Vec3::UnitZ())};
  return s;
}
} // namespace

TEST(PointSolver, TriangleFromThreeSides) {
  PointSystem s = triangle(4, 3.1622776601683795, 3.1622776601683795);
  const auto proto = valuesOf(s);
  s.constraints[1].value = 5;
  s.constraints[2].value = 4;
  s.constraints[3].value = 3;
  const auto r = solvePoints(s, proto);
  ASSERT_EQ(r.status, PointSolveStatus::Solved) << r.message;
  EXPECT_NEAR((r.points[1] - r.points[0]).norm(), 5, 1e-9);
  EXPECT_NEAR((r.points[2] - r.points[1]).norm(), 4, 1e-9);
  EXPECT_NEAR((r.points[2] - r.points[0]).norm(), 3, 1e-9);
  // Same side as the prototype (c above the ab line): no mirror flip.
  EXPECT_GT((r.points[1] - r.points[0]).cross(r.points[2] - r.points[0]).z(), 0);
  // Rotation about a within the plane stays open: 1 degree of freedom.
  EXPECT_EQ(r.degreesOfFreedom, 1);
}

TEST(PointSolver, SquareFromSidesAndRightAngles) {
  PointSystem s;
  s.names = {"a", "b", "c", "d"};
  s.prototype = {Vec3(0, 0, 0), Vec3(10, 0.5, 0), Vec3(9, 11, 0), Vec3(-0.5, 9, 0)};
  s.constraints = {fix("fa", 0, Vec3::Zero()),
                   fix("fb_dir", 1, Vec3(10, 0, 0)),
                   dist("bc", 1, 2, 10),
                   angle("ra", 1, 0, 3, 90),
                   angle("rb", 0, 1, 2, 90),
                   dist("ad", 0, 3, 10),
                   plane("pl", {0, 1, 2, 3}, Vec3::UnitZ())};
  // Prototype values: what the prototype measures (it need not satisfy them).
  const std::vector<double> proto{0, 0, 10.5, 90, 90, 9.01, 0};
  const auto r = solvePoints(s, proto);
  ASSERT_EQ(r.status, PointSolveStatus::Solved) << r.message;
  EXPECT_LT((r.points[2] - Vec3(10, 10, 0)).norm(), 1e-8);
  EXPECT_LT((r.points[3] - Vec3(0, 10, 0)).norm(), 1e-8);
  EXPECT_EQ(r.degreesOfFreedom, 0);
}

TEST(PointSolver, UnderConstrainedPointsKeepPrototypePositions) {
  PointSystem s;
  s.names = {"a", "b", "free"};
  s.prototype = {Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(7, 8, 9)};
  s.constraints = {fix("fa", 0, Vec3::Zero()), dist("ab", 0, 1, 5)};
  const auto r = solvePoints(s, std::vector<double>{0, 3});
  ASSERT_EQ(r.status, PointSolveStatus::Solved) << r.message;
  EXPECT_LT((r.points[2] - Vec3(7, 8, 9)).norm(), 1e-12);
  // b moves straight out along ab: the closest configuration to the prototype.
  EXPECT_LT((r.points[1] - Vec3(5, 0, 0)).norm(), 1e-9);
  EXPECT_EQ(r.degreesOfFreedom, 3 * 3 - 4);
  // A class with no constraints is its prototype.
  PointSystem empty;
  empty.names = {"p"};
  empty.prototype = {Vec3(1, 2, 3)};
  const auto e = solvePoints(empty, std::vector<double>{});
  EXPECT_EQ(e.status, PointSolveStatus::Solved);
  EXPECT_EQ(e.points[0], Vec3(1, 2, 3));
}

TEST(PointSolver, RedundantButConsistentIsAWarning) {
  PointSystem s = triangle(4, 3.1622776601683795, 3.1622776601683795);
  s.constraints.push_back(dist("ab_again", 0, 1, 4)); // implied by ab
  const auto r = solvePoints(s, valuesOf(s));
  ASSERT_EQ(r.status, PointSolveStatus::Solved) << r.message;
  ASSERT_EQ(r.redundant.size(), 1u);
  EXPECT_EQ(r.redundant[0], "ab_again");
}

TEST(PointSolver, ConflictingConstraintsAreNamed) {
  PointSystem s = triangle(4, 3.1622776601683795, 3.1622776601683795);
  const auto proto = valuesOf(s);
  s.constraints.push_back(dist("ab_other", 0, 1, 6)); // contradicts ab = 4
  auto pv = proto;
  pv.push_back(4);
  const auto r = solvePoints(s, pv);
  EXPECT_EQ(r.status, PointSolveStatus::Conflicting) << r.message;
  EXPECT_NE(std::find(r.conflicting.begin(), r.conflicting.end(), "ab_other"), r.conflicting.end()) << r.message;
  EXPECT_NE(r.message.find("ab_other"), std::string::npos);
}

TEST(PointSolver, ImpossibleTriangleReportsResiduals) {
  PointSystem s = triangle(4, 3.1622776601683795, 3.1622776601683795);
  const auto proto = valuesOf(s);
  s.constraints[1].value = 10; // 10 > 2 + 3: no triangle
  s.constraints[2].value = 2;
  s.constraints[3].value = 3;
  const auto r = solvePoints(s, proto);
  EXPECT_NE(r.status, PointSolveStatus::Solved);
  ASSERT_EQ(r.residuals.size(), s.constraints.size());
  double worst = 0;
  for (const auto& c : r.residuals)
    worst = std::max(worst, std::abs(c.residual));
  EXPECT_GT(worst, 1.0);
  EXPECT_FALSE(r.message.empty());
}

TEST(PointSolver, RandomEditsNeverFlipToTheMirror) {
  // A kite whose apex could sit on either side of the axis: 200 random
  // parameter sets within range all keep the prototype's side.
  std::mt19937 rng(2007);
  std::uniform_real_distribution<double> L(6, 14), W(2, 5);
  for (int k = 0; k < 200; ++k) {
    PointSystem s;
    s.names = {"a", "b", "m"};
    s.prototype = {Vec3(0, 0, 0), Vec3(10, 0, 0), Vec3(5, -3, 0)};
    PointConstraint bul;
    bul.id = "bul";
    bul.kind = K::DistanceToLine;
    bul.points = {2, 0, 1};
    bul.value = 3;
    PointConstraint eq;
    eq.id = "mid";
    eq.kind = K::EqualDistance;
    eq.points = {0, 2, 2, 1};
    s.constraints = {fix("fa", 0, Vec3::Zero()), dist("len", 0, 1, 10), bul, eq, plane("pl", {0, 1, 2}, Vec3::UnitZ())};
    const auto proto = valuesOf(s);
    const double len = L(rng), w = W(rng);
    s.constraints[1].value = len;
    s.constraints[2].value = w;
    const auto r = solvePoints(s, proto);
    ASSERT_EQ(r.status, PointSolveStatus::Solved) << r.message;
    const Vec3 ab = r.points[1] - r.points[0], am = r.points[2] - r.points[0];
    EXPECT_LT(ab.cross(am).z(), 0) << "flipped at len " << len << " bulge " << w;
    EXPECT_NEAR(ab.norm(), len, 1e-8);
    EXPECT_NEAR(std::abs(ab.normalized().cross(am).z()), w, 1e-8);
  }
}
