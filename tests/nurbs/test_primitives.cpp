#include "semform/nurbs/construction.h"
#include "semform/nurbs/primitives.h"
#include "test_util.h"

using namespace semform::nurbs;
using semform::test::kPi;
using semform::test::nearRel;
using semform::test::throwsInputError;

// Exact area and enclosed volume of the quadric solids from B-rep quadrature
// (divergence theorem), against closed forms, 1e-8 relative or better.

TEST(Primitives, CylinderAreaVolume) {
  const double r = 2.0, h = 7.0;
  const Brep b = makeCylinder(r, h, 1e-9);
  EXPECT_TRUE(nearRel(b.volume(), kPi * r * r * h, 1e-10));
  EXPECT_TRUE(nearRel(b.area(), 2 * kPi * r * h + 2 * kPi * r * r, 1e-10));
}

TEST(Primitives, ConeAndFrustumAreaVolume) {
  for (double r1 : {0.0, 1.5}) {
    const double r0 = 3.0, h = 4.0;
    const Brep b = makeCone(r0, r1, h, 1e-9);
    EXPECT_TRUE(nearRel(b.volume(), kPi * h * (r0 * r0 + r0 * r1 + r1 * r1) / 3, 1e-10)) << r1;
    const double slant = std::hypot(r0 - r1, h);
    EXPECT_TRUE(nearRel(b.area(), kPi * (r0 + r1) * slant + kPi * (r0 * r0 + r1 * r1), 1e-10)) << r1;
  }
}

TEST(Primitives, SphereAreaVolume) {
  const double r = 1.7;
  const Brep b = makeSphere(r, 1e-9);
  EXPECT_TRUE(nearRel(b.volume(), 4.0 / 3.0 * kPi * r * r * r, 1e-10));
  EXPECT_TRUE(nearRel(b.area(), 4 * kPi * r * r, 1e-10));
}

TEST(Primitives, TorusAreaVolume) {
  const double R = 5, r = 1.25;
  const Brep b = makeTorus(R, r, 1e-9);
  EXPECT_TRUE(nearRel(b.volume(), 2 * kPi * kPi * R * r * r, 1e-10));
  EXPECT_TRUE(nearRel(b.area(), 4 * kPi * kPi * R * r, 1e-10));
}

TEST(Primitives, BoxAreaVolume) {
  const Brep b = makeBox(Vec3(2, 3, 5), 1e-9);
  EXPECT_TRUE(nearRel(b.volume(), 30.0, 1e-12));
  EXPECT_TRUE(nearRel(b.area(), 2 * (6 + 10 + 15), 1e-12));
}

TEST(Primitives, ArcsAndBadRadii) {
  const NurbsCurve arc = makeArc(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 2.0, 0.0, 2.0);
  EXPECT_TRUE(nearRel(arc.arcLength(), 4.0, 1e-12));
  EXPECT_LT((arc.point(1.0) - Vec3(2 * std::cos(2.0), 2 * std::sin(2.0), 0)).norm(), 1e-14);
  EXPECT_TRUE(throwsInputError([] { makeSphereSurface(Vec3::Zero(), -1); }, "radius", "positive"));
  EXPECT_TRUE(throwsInputError([] { makeTorusSurface(Vec3::Zero(), Vec3::UnitZ(), 1, 2); }, "minor_radius"));
  EXPECT_TRUE(throwsInputError([] { makeCircle(Vec3::Zero(), Vec3::Zero(), 1); }, "normal"));
}
