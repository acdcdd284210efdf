#include "semform/nurbs/construction.h"
#include "semform/nurbs/continuity.h"
#include "semform/nurbs/primitives.h"
#include "test_util.h"

using namespace semform::nurbs;
using semform::test::kPi;

TEST(Continuity, CurveJoins) {
  // Line into a tangent arc: G1, not G2 (curvature jumps from 0 to 1/r).
  const NurbsCurve line(1, {0, 0, 1, 1}, {Vec3(-1, 0, 0), Vec3(0, 0, 0)});
  const NurbsCurve arc = makeArc(Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(1, 0, 0), 1.0, 0.0, kPi / 2);
  const auto g1 = curveJoinContinuity(line, arc);
  EXPECT_EQ(g1.achieved, Continuity::G1);
  EXPECT_NEAR(g1.maxCurvatureDiff, 1.0, 1e-12);
  // Two arcs of one circle: G2.
  const NurbsCurve a1 = makeArc(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 2, 0, 1);
  const NurbsCurve a2 = makeArc(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 2, 1, 2);
  EXPECT_EQ(curveJoinContinuity(a1, a2).achieved, Continuity::G2);
  // A corner: G0 with the angle reported.
  const NurbsCurve l2(1, {0, 0, 1, 1}, {Vec3(0, 0, 0), Vec3(0, 1, 0)});
  const auto g0 = curveJoinContinuity(line, l2);
  EXPECT_EQ(g0.achieved, Continuity::G0);
  EXPECT_NEAR(g0.maxAngle, kPi / 2, 1e-12);
  // A gap.
  const NurbsCurve l3(1, {0, 0, 1, 1}, {Vec3(0, 0.1, 0), Vec3(0, 1, 0)});
  const auto none = curveJoinContinuity(line, l3);
  EXPECT_EQ(none.achieved, Continuity::None);
  EXPECT_NEAR(none.maxGap, 0.1, 1e-15);
}

TEST(Continuity, CurveKnots) {
  // The quarter-arc joints of a rational circle (double knots) are G2.
  const NurbsCurve c = makeCircle(Vec3::Zero(), Vec3::UnitZ(), 1.5);
  EXPECT_EQ(curveKnotContinuity(c, 0.25).achieved, Continuity::G2);
  EXPECT_EQ(curveKnotContinuity(c, 0.0).achieved, Continuity::G2); // the seam
  // A polygon corner is G0.
  const NurbsCurve poly(1, {0, 0, 0.5, 1, 1}, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0)});
  EXPECT_EQ(curveKnotContinuity(poly, 0.5).achieved, Continuity::G0);
}

TEST(Continuity, SurfaceEdges) {
  // Cylinder lateral meets its caps at 90 degrees: G0.
  const Brep cyl = makeCylinder(1, 2, 1e-9);
  for (const auto& e : cyl.edges()) {
    const auto rep = edgeContinuity(cyl, e);
    if (e.face0 == e.face1) {
      EXPECT_EQ(rep.achieved, Continuity::G2); // seam of the lateral face
    } else {
      EXPECT_EQ(rep.achieved, Continuity::G0);
      EXPECT_NEAR(rep.maxAngle, kPi / 2, 1e-9);
    }
  }
  // A flat strip tangent to a quarter cylinder: G1 but not G2 (curvature 0 vs 1/r).
  const double r = 2.0;
  const NurbsSurface flat(1, 1, {0, 0, 1, 1}, {0, 0, 1, 1},
                          {{Vec3(-3, 0, 0), Vec3(-3, 0, 1)}, {Vec3(0, 0, 0), Vec3(0, 0, 1)}});
  const NurbsCurve arc = makeArc(Vec3(0, r, 0), Vec3(0, -1, 0), Vec3(1, 0, 0), r, 0.0, kPi / 2);
  const NurbsSurface curved = makeRuledSurface(arc, arc.transformed(Eigen::Affine3d(Eigen::Translation3d(0, 0, 1))));
  const auto g1 = surfaceEdgeContinuity(flat, Side::UMax, curved, Side::UMin, true);
  EXPECT_LT(g1.maxGap, 1e-14);
  EXPECT_EQ(g1.achieved, Continuity::G1);
  EXPECT_NEAR(g1.maxCurvatureDiff, 1 / r, 1e-9);
  // Two halves of one cylinder: G2 along the join.
  const NurbsCurve h1 = makeArc(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 1, 0, kPi);
  const NurbsCurve h2 = makeArc(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 1, kPi, 2 * kPi);
  const Eigen::Affine3d up(Eigen::Translation3d(0, 0, 1));
  const NurbsSurface s1 = makeRuledSurface(h1, h1.transformed(up)), s2 = makeRuledSurface(h2, h2.transformed(up));
  EXPECT_EQ(surfaceEdgeContinuity(s1, Side::UMax, s2, Side::UMin, true).achieved, Continuity::G2);
}
