#include "semform/nurbs/construction.h"
#include "semform/nurbs/interpolation.h"
#include "semform/nurbs/primitives.h"
#include "test_util.h"

using namespace semform::nurbs;
using semform::test::kPi;
using semform::test::nearRel;
using semform::test::throwsInputError;

namespace {
NurbsCurve polygon(const std::vector<Vec3>& pts) {
  std::vector<Vec3> P = pts;
  P.push_back(pts.front());
  std::vector<double> U{0, 0};
  for (std::size_t i = 1; i + 1 < P.size(); ++i)
    U.push_back(static_cast<double>(i) / static_cast<double>(P.size() - 1));
  U.insert(U.end(), {1, 1});
  return NurbsCurve(1, U, P);
}
double shoelace(const std::vector<Vec3>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& q = p[i];
    const auto& r = p[(i + 1) % p.size()];
    a += q.x() * r.y() - r.x() * q.y();
  }
  return 0.5 * std::abs(a);
}
std::vector<std::string> roles(const Brep& b) {
  std::vector<std::string> r;
  for (const auto& f : b.faces())
    r.push_back(f.role);
  return r;
}
} // namespace

TEST(Construction, ExtrudedPolygonVolumeIsAreaTimesHeight) {
  const std::vector<Vec3> pts{Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(5, 2, 0), Vec3(2, 4, 0), Vec3(-1, 2, 0)};
  const Brep b = extrude(polygon(pts), Vec3(0, 0, 1), 3.0, 0.0, 1e-9);
  EXPECT_TRUE(nearRel(b.volume(), shoelace(pts) * 3.0, 1e-12));
  EXPECT_EQ(roles(b), (std::vector<std::string>{"start", "end", "lateral"}));
  // Oblique direction: same volume per unit height along z.
  const Brep o = extrude(polygon(pts), Vec3(1, 0, 1), 3.0 * std::sqrt(2.0), 0.0, 1e-9);
  EXPECT_TRUE(nearRel(o.volume(), shoelace(pts) * 3.0, 1e-12));
}

TEST(Construction, TaperedSquareAndCircleAreFrusta) {
  const double a = 4, h = 2, taper = 10;
  const Brep sq =
      extrude(polygon({Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(a, a, 0), Vec3(0, a, 0)}), Vec3::UnitZ(), h, taper, 1e-9);
  const double b = a - 2 * h * std::tan(taper * kPi / 180);
  EXPECT_TRUE(nearRel(sq.volume(), h / 3 * (a * a + b * b + a * b), 1e-12));
  const double r = 3;
  const Brep cone = extrude(makeCircle(Vec3::Zero(), Vec3::UnitZ(), r), Vec3::UnitZ(), h, taper, 1e-9);
  const double r1 = r - h * std::tan(taper * kPi / 180);
  EXPECT_TRUE(nearRel(cone.volume(), kPi * h * (r * r + r * r1 + r1 * r1) / 3, 1e-10));
}

TEST(Construction, ExtrudedInterpolatedOutlineMatchesItsEnclosedArea) {
  // An interpolated closed outline: its enclosed area by Green's theorem on
  // the exact curve (independent quadrature) times the height.
  InterpolationOptions o;
  o.closed = true;
  const NurbsCurve c =
      interpolate({Vec3(0, 0, 0), Vec3(15, -3, 0), Vec3(30, 0, 0), Vec3(30, 20, 0), Vec3(0, 20, 0)}, o);
  double area = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double u = (i + 0.5) / n;
    const auto d = c.derivatives(u, 1);
    area += 0.5 * (d[0].x() * d[1].y() - d[0].y() * d[1].x()) / n;
  }
  const Brep b = extrude(c, Vec3::UnitZ(), 8.0, 0.0, 1e-9);
  EXPECT_TRUE(nearRel(b.volume(), std::abs(area) * 8.0, 1e-8));
}

TEST(Construction, RevolvedRectangleSector) {
  const double a = 1, bb = 3, h = 2, angle = 90;
  const NurbsCurve prof = polygon({Vec3(a, 0, 0), Vec3(bb, 0, 0), Vec3(bb, 0, h), Vec3(a, 0, h)});
  const Brep s = revolve(prof, Vec3::Zero(), Vec3::UnitZ(), angle, 1e-9);
  EXPECT_TRUE(nearRel(s.volume(), 0.5 * (angle * kPi / 180) * (bb * bb - a * a) * h, 1e-11));
  EXPECT_EQ(roles(s), (std::vector<std::string>{"lateral", "start", "end"}));
  const Brep full = revolve(prof, Vec3::Zero(), Vec3::UnitZ(), 360, 1e-9);
  EXPECT_EQ(full.faces().size(), 1u);
  EXPECT_TRUE(nearRel(full.volume(), kPi * (bb * bb - a * a) * h, 1e-11));
}

TEST(Construction, SweepAlongLineIsACylinderAndTwistKeepsVolume) {
  const NurbsCurve circle = makeCircle(Vec3::Zero(), Vec3::UnitZ(), 1.0);
  const NurbsCurve line(1, {0, 0, 1, 1}, {Vec3(0, 0, 0), Vec3(0, 0, 5)});
  const Brep s = sweep(circle, line, 0.0, 1e-9);
  EXPECT_TRUE(nearRel(s.volume(), kPi * 5, 1e-10));
  // Twisted: the lateral face skins rotated sections, an approximation of
  // the true sweep (here a cylinder again) to about 1e-5.
  const Brep t = sweep(circle, line, 90.0, 1e-9);
  EXPECT_TRUE(nearRel(t.volume(), kPi * 5, 1e-4));
  EXPECT_EQ(roles(s), (std::vector<std::string>{"start", "end", "lateral"}));
}

TEST(Construction, SweepAlongArcFollowsPappus) {
  // Profile: circle of radius 0.5 in the xz plane centred at (4, 0, 0),
  // swept a quarter turn about z: V = A · (R θ) (Pappus), up to the skinning
  // approximation of the sweep.
  const NurbsCurve prof = makeCircle(Vec3(4, 0, 0), Vec3::UnitY(), 0.5, Vec3::UnitX());
  const NurbsCurve path = makeArc(Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), 4.0, 0.0, kPi / 2);
  const Brep s = sweep(prof, path, 0.0, 1e-6);
  EXPECT_TRUE(nearRel(s.volume(), kPi * 0.25 * 4.0 * kPi / 2, 1e-4));
}

TEST(Construction, SkinOfTwoCirclesIsAFrustum) {
  const NurbsCurve c0 = makeCircle(Vec3::Zero(), Vec3::UnitZ(), 2.0);
  const NurbsCurve c1 = makeCircle(Vec3(0, 0, 3), Vec3::UnitZ(), 1.0);
  const Brep r = ruledSolid(c0, c1, 1e-9);
  EXPECT_TRUE(nearRel(r.volume(), kPi * 3 * (4 + 2 + 1) / 3, 1e-10));
  // Three sections of a cylinder of radius 1 lofted with degree 2: a cylinder.
  const Brep cyl = skin({makeCircle(Vec3::Zero(), Vec3::UnitZ(), 1), makeCircle(Vec3(0, 0, 1), Vec3::UnitZ(), 1),
                         makeCircle(Vec3(0, 0, 2), Vec3::UnitZ(), 1)},
                        2, 1e-9);
  EXPECT_TRUE(nearRel(cyl.volume(), 2 * kPi, 1e-10));
  EXPECT_EQ(roles(cyl), (std::vector<std::string>{"first", "last", "lateral"}));
  // Sections of different degrees are made compatible.
  const NurbsCurve sq(1, {0, 0, 0.25, 0.5, 0.75, 1, 1},
                      {Vec3(-1, -1, 3), Vec3(1, -1, 3), Vec3(1, 1, 3), Vec3(-1, 1, 3), Vec3(-1, -1, 3)});
  EXPECT_GT(skin({c0, sq}, 1, 1e-9).volume(), 0);
}

TEST(Construction, CoonsPatchInterpolatesItsBoundary) {
  InterpolationOptions q2;
  q2.degree = 2;
  const NurbsCurve c0 = interpolate({Vec3(0, 0, 0), Vec3(1, 0, 0.3), Vec3(2, 0, 0)}, q2);
  const NurbsCurve c1 = interpolate({Vec3(0, 2, 0), Vec3(1, 2, -0.4), Vec3(2, 2, 0)}, q2);
  const NurbsCurve d0 = interpolate({Vec3(0, 0, 0), Vec3(0, 1, 0.5), Vec3(0, 2, 0)}, q2);
  const NurbsCurve d1 = interpolate({Vec3(2, 0, 0), Vec3(2, 1, 0.2), Vec3(2, 2, 0)}, q2);
  const NurbsSurface s = coonsPatch(c0, c1, d0, d1, 1e-9);
  for (int i = 0; i <= 20; ++i) {
    const double t = i / 20.0;
    EXPECT_LT((s.point(t, 0) - c0.point(t)).norm(), 1e-12);
    EXPECT_LT((s.point(t, 1) - c1.point(t)).norm(), 1e-12);
    EXPECT_LT((s.point(0, t) - d0.point(t)).norm(), 1e-12);
    EXPECT_LT((s.point(1, t) - d1.point(t)).norm(), 1e-12);
  }
  // Four straight lines: the Coons patch is the bilinear patch.
  const NurbsCurve l0(1, {0, 0, 1, 1}, {Vec3(0, 0, 0), Vec3(1, 0, 0)}),
      l1(1, {0, 0, 1, 1}, {Vec3(0, 1, 0), Vec3(1, 1, 1)});
  const NurbsCurve m0(1, {0, 0, 1, 1}, {Vec3(0, 0, 0), Vec3(0, 1, 0)}),
      m1(1, {0, 0, 1, 1}, {Vec3(1, 0, 0), Vec3(1, 1, 1)});
  EXPECT_LT((coonsPatch(l0, l1, m0, m1, 1e-9).point(0.5, 0.5) - Vec3(0.5, 0.5, 0.25)).norm(), 1e-15);
  EXPECT_TRUE(throwsInputError([&] { coonsPatch(c0, c1, d1, d0, 1e-9); }, "corners", "(0,0)"));
}

TEST(Construction, EveryConstructionIsWatertight) {
  InterpolationOptions o;
  o.closed = true;
  const NurbsCurve outline =
      interpolate({Vec3(0, 0, 0), Vec3(15, -3, 0), Vec3(30, 0, 0), Vec3(30, 20, 0), Vec3(0, 20, 0)}, o);
  const NurbsCurve circle = makeCircle(Vec3::Zero(), Vec3::UnitX(), 1.0);
  const NurbsCurve path = interpolate({Vec3(0, 0, 0), Vec3(10, 4, 1), Vec3(20, 0, 3), Vec3(30, -3, 3)});
  const NurbsCurve prof = polygon({Vec3(1, 0, 0), Vec3(3, 0, 0), Vec3(2, 0, 2)});
  const std::vector<Brep> solids{extrude(outline, Vec3::UnitZ(), 8, 5, 1e-9),
                                 revolve(prof, Vec3::Zero(), Vec3::UnitZ(), 120, 1e-9), sweep(circle, path, 30, 1e-9),
                                 skin({makeCircle(Vec3::Zero(), Vec3::UnitZ(), 3),
                                       outline.transformed(Eigen::Affine3d(Eigen::Translation3d(-15, -10, 4)))
                                           .transformed(Eigen::Affine3d(Eigen::Scaling(0.2))),
                                       makeCircle(Vec3(0, 0, 2), Vec3::UnitZ(), 1)},
                                      2, 1e-9)};
  for (const auto& b : solids) {
    const auto rep = Brep::checkWatertight(b.faces(), 1e-9);
    EXPECT_TRUE(rep.watertight) << (rep.problems.empty() ? "" : rep.problems[0]);
    EXPECT_GT(b.volume(), 0);
  }
}

TEST(Construction, RejectsBadProfilesAndArguments) {
  const NurbsCurve open = interpolate({Vec3(0, 0, 0), Vec3(1, 1, 0), Vec3(2, 0, 0), Vec3(3, 1, 0)});
  EXPECT_TRUE(throwsInputError([&] { extrude(open, Vec3::UnitZ(), 1, 0, 1e-6); }, "profile", "not closed"));
  InterpolationOptions o;
  o.closed = true;
  const NurbsCurve warped = interpolate({Vec3(0, 0, 0), Vec3(2, 0, 0.5), Vec3(2, 2, 0), Vec3(0, 2, 0.5)}, o);
  EXPECT_TRUE(throwsInputError([&] { extrude(warped, Vec3::UnitZ(), 1, 0, 1e-6); }, "profile", "not planar"));
  const NurbsCurve sq = polygon({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)});
  EXPECT_TRUE(throwsInputError([&] { extrude(sq, Vec3::UnitX(), 1, 0, 1e-6); }, "direction", "plane"));
  EXPECT_TRUE(throwsInputError([&] { extrude(sq, Vec3::UnitZ(), -1, 0, 1e-6); }, "distance"));
  EXPECT_TRUE(throwsInputError([&] { extrude(sq, Vec3::UnitZ(), 10, 60, 1e-6); }, "taper", "inside out"));
  const NurbsCurve crossing = polygon({Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(1, 0, 1), Vec3(-1, 0, 1)});
  EXPECT_TRUE(throwsInputError([&] { revolve(crossing, Vec3::Zero(), Vec3::UnitZ(), 360, 1e-6); }, "profile",
                               "crosses the axis"));
  EXPECT_TRUE(throwsInputError([&] { revolve(sq, Vec3::Zero(), Vec3::UnitZ(), 360, 1e-6); }, "axis", "plane"));
  // A U-shaped (non star-shaped) outline cannot be capped without trimming.
  const NurbsCurve u = polygon({Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(3, 3, 0), Vec3(2, 3, 0), Vec3(2, 0.2, 0),
                                Vec3(1, 0.2, 0), Vec3(1, 3, 0), Vec3(0, 3, 0)});
  EXPECT_TRUE(throwsInputError([&] { extrude(u, Vec3::UnitZ(), 1, 0, 1e-6); }, "profile", "star-shaped"));
  EXPECT_TRUE(throwsInputError([&] { skin({sq}, 1, 1e-6); }, "sections", "at least 2"));
  EXPECT_TRUE(
      throwsInputError([&] { sweep(sq, makeCircle(Vec3::Zero(), Vec3::UnitY(), 3), 0, 1e-6); }, "path", "closed"));
}
