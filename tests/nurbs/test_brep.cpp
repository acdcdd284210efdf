#include "semform/nurbs/brep.h"
#include "semform/nurbs/construction.h"
#include "semform/nurbs/primitives.h"
#include "test_util.h"

using namespace semform::nurbs;
using semform::test::kPi;
using semform::test::nearRel;
using semform::test::throwsInputError;

TEST(Brep, ConstructedSolidsAreWatertightAndOutward) {
  const double tol = 1e-9;
  const std::vector<Brep> solids{makeBox(Vec3(1, 2, 3), tol), makeCylinder(1, 2, tol), makeCone(2, 1, 3, tol),
                                 makeSphere(1, tol), makeTorus(3, 1, tol)};
  for (const auto& b : solids) {
    std::vector<BrepFace> faces = b.faces();
    const auto rep = Brep::checkWatertight(faces, tol);
    EXPECT_TRUE(rep.watertight);
    EXPECT_LE(rep.maxGap, 1e-12);
    EXPECT_GT(b.volume(), 0);
  }
  // Outward normals: on the convex solids every face's normal points away
  // from an interior point.
  for (std::size_t k = 0; k < 4; ++k) {
    const Box3 bb = solids[k].controlBounds();
    const Vec3 c = 0.5 * (bb.lo + bb.hi);
    for (const auto& f : solids[k].faces())
      for (double s : {0.3, 0.5, 0.7}) {
        const double u = f.surface.uStart() + s * (f.surface.uEnd() - f.surface.uStart());
        const double v = f.surface.vStart() + 0.4 * (f.surface.vEnd() - f.surface.vStart());
        EXPECT_GT(f.outwardNormal(u, v).dot(f.surface.point(u, v) - c), 0) << "solid " << k << " face " << f.role;
      }
  }
}

TEST(Brep, FlippedInputIsReorientedConsistently) {
  Brep b = makeCylinder(1, 2, 1e-9);
  std::vector<BrepFace> faces = b.faces();
  faces[0].surface = faces[0].surface.reversedU(); // a cap parameterised the other way
  const Brep c = Brep::fromFaces(faces, 1e-9);
  EXPECT_TRUE(nearRel(c.volume(), kPi * 2, 1e-10));
}

TEST(Brep, OpenShellIsRefusedNamingTheFaceAndSide) {
  const Brep b = makeCylinder(1, 2, 1e-9);
  std::vector<BrepFace> faces = b.faces();
  faces.erase(faces.begin() + 1); // drop the end cap
  const auto rep = Brep::checkWatertight(faces, 1e-9);
  EXPECT_FALSE(rep.watertight);
  ASSERT_FALSE(rep.problems.empty());
  EXPECT_NE(rep.problems[0].find("not shared"), std::string::npos);
  EXPECT_TRUE(throwsInputError([&] { Brep::fromFaces(faces, 1e-9); }, "faces", "open"));
  // A gap larger than the tolerance is an open B-rep too.
  std::vector<BrepFace> moved = b.faces();
  moved[1].surface = moved[1].surface.transformed(Eigen::Affine3d(Eigen::Translation3d(0, 0, 1e-6)));
  EXPECT_FALSE(Brep::checkWatertight(moved, 1e-9).watertight);
  EXPECT_TRUE(Brep::checkWatertight(moved, 1e-5).watertight);
}

TEST(Brep, TransformKeepsVolume) {
  const Brep b = makeTorus(3, 1, 1e-9);
  Eigen::Affine3d T = Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(0.7, Vec3(1, 1, 0).normalized());
  EXPECT_TRUE(nearRel(b.transformed(T).volume(), b.volume(), 1e-11));
  Eigen::Affine3d M(Eigen::Scaling(Vec3(-1, 1, 1)));
  EXPECT_TRUE(nearRel(b.transformed(M).volume(), b.volume(), 1e-11)); // mirror keeps outward orientation
}

// One quadrature pass for both measures gives the closed forms (and what
// area() and volume() give separately).
TEST(Brep, MeasuresTogetherMatchClosedFormsAndTheSeparateOnes) {
  const Brep cyl = makeCylinder(1.5, 2.5, 1e-9);
  const auto m = cyl.measures();
  EXPECT_TRUE(nearRel(m.volume, kPi * 1.5 * 1.5 * 2.5, 1e-12));
  EXPECT_TRUE(nearRel(m.area, 2 * kPi * 1.5 * 2.5 + 2 * kPi * 1.5 * 1.5, 1e-12));
  EXPECT_TRUE(nearRel(m.volume, cyl.volume(), 1e-13));
  EXPECT_TRUE(nearRel(m.area, cyl.area(), 1e-13));
  const Brep torus = makeTorus(3, 1, 1e-9);
  const auto t = torus.measures();
  EXPECT_TRUE(nearRel(t.volume, 2 * kPi * kPi * 3 * 1, 1e-11));
  EXPECT_TRUE(nearRel(t.area, 4 * kPi * kPi * 3 * 1, 1e-11));
}

TEST(Box3, TheOneOverlapTest) {
  Box3 a, b, c, none;
  a.extend(Vec3(0, 0, 0));
  a.extend(Vec3(1, 1, 1));
  b.extend(Vec3(1, 0.5, 0.5)); // touches a's x = 1 face
  b.extend(Vec3(2, 2, 2));
  c.extend(Vec3(1.5, 0, 0)); // 0.5 beyond a in x
  c.extend(Vec3(3, 1, 1));
  EXPECT_TRUE(a.meets(b));
  EXPECT_TRUE(b.meets(a));
  EXPECT_FALSE(a.meets(c));
  EXPECT_FALSE(a.meets(c, 0.49));
  EXPECT_TRUE(a.meets(c, 0.5));
  EXPECT_FALSE(a.meets(none));
  EXPECT_FALSE(none.meets(none, 1e9));
  EXPECT_TRUE(a.contains(Vec3(1, 1, 1)));
  EXPECT_FALSE(a.contains(Vec3(1.2, 0.5, 0.5)));
  EXPECT_TRUE(a.contains(Vec3(1.2, 0.5, 0.5), 0.25));
  EXPECT_FALSE(none.contains(Vec3::Zero(), 1e9));
}
