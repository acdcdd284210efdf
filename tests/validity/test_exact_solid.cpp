// ExactSolid — the exact tier's inside / outside and distance queries —
// against closed forms: a point farther than twice the error bound from the
// true surface is classified as the closed form says, and distances are
// within the bound. Sphere, cylinder, torus, and a skinned freeform checked
// against its exact NURBS lateral face.

#include "exact_solid.h"
#include "semform/nurbs/construction.h"
#include "semform/nurbs/primitives.h"

#include <cmath>
#include <functional>
#include <gtest/gtest.h>
#include <random>

using namespace semform;
using namespace semform::nurbs;
using semform::validity::ExactSolid;

namespace {

/// Signed distance, negative inside.
using Sdf = std::function<double(const Vec3&)>;

/// Random points in `box` (fixed seed) and a shell of points at ±3 error
/// bounds around surface samples `onSurface` (with outward normals).
void expectAgrees(const ExactSolid& s, const Sdf& f, const Box3& box, const char* what) {
  const double eb = s.errorBound();
  ASSERT_GT(eb, 0) << what;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> ux(box.lo.x(), box.hi.x()), uy(box.lo.y(), box.hi.y()),
      uz(box.lo.z(), box.hi.z());
  int decided = 0, inside = 0;
  for (int k = 0; k < 4000; ++k) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    const double d = f(p);
    if (std::abs(d) <= 2 * eb)
      continue; // within the bound: either answer is right
    ++decided;
    inside += d < 0;
    EXPECT_EQ(s.contains(p), d < 0) << what << " at (" << p.transpose() << "), signed distance " << d;
    if (k % 8 == 0) {
      EXPECT_NEAR(s.distance(p), std::abs(d), eb) << what << " at (" << p.transpose() << ")";
    }
  }
  EXPECT_GT(decided, 3000) << what;
  EXPECT_GT(inside, 100) << what << ": the box hardly meets the solid";
}

/// Points 3 error bounds off the surface, both sides, along the exact normal.
void expectShell(const ExactSolid& s, const std::vector<std::pair<Vec3, Vec3>>& onSurface, const char* what) {
  const double eb = s.errorBound();
  for (const auto& [p, n] : onSurface) {
    EXPECT_TRUE(s.contains(p - 3 * eb * n)) << what << " just inside (" << p.transpose() << ")";
    EXPECT_FALSE(s.contains(p + 3 * eb * n)) << what << " just outside (" << p.transpose() << ")";
  }
}

Box3 boxOf(const Vec3& lo, const Vec3& hi) {
  Box3 b;
  b.extend(lo);
  b.extend(hi);
  return b;
}

} // namespace

TEST(ExactSolid, SphereAgainstItsClosedForm) {
  const Brep b = makeSphere(10, 1e-6);
  const ExactSolid s(b, 0.01);
  expectAgrees(
      s, [](const Vec3& p) { return p.norm() - 10; }, boxOf(Vec3::Constant(-12), Vec3::Constant(12)), "sphere");
  std::vector<std::pair<Vec3, Vec3>> shell;
  for (int k = 0; k < 50; ++k) {
    const double t = 0.3 + 2.5 * k / 50.0, ph = 0.7 * k;
    const Vec3 n(std::sin(t) * std::cos(ph), std::sin(t) * std::sin(ph), std::cos(t));
    shell.emplace_back(10 * n, n);
  }
  expectShell(s, shell, "sphere");
}

TEST(ExactSolid, CylinderAgainstItsClosedForm) {
  const Brep b = makeCylinder(5, 20, 1e-6);
  const ExactSolid s(b, 0.01);
  const Sdf f = [](const Vec3& p) {
    // Exact signed distance of a finite cylinder (radius 5, z from 0 to 20).
    const double dr = std::hypot(p.x(), p.y()) - 5, dz = std::abs(p.z() - 10) - 10;
    const double outside = std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
    return outside > 0 ? outside : std::max(dr, dz);
  };
  expectAgrees(s, f, boxOf(Vec3(-7, -7, -2), Vec3(7, 7, 22)), "cylinder");
  std::vector<std::pair<Vec3, Vec3>> shell;
  for (int k = 0; k < 40; ++k) {
    const double a = 0.9 * k;
    const Vec3 n(std::cos(a), std::sin(a), 0);
    shell.emplace_back(5 * n + Vec3(0, 0, 0.5 + 19 * k / 40.0), n);
  }
  shell.emplace_back(Vec3(1, 2, 20), Vec3::UnitZ());
  shell.emplace_back(Vec3(-2, 1, 0), -Vec3::UnitZ());
  expectShell(s, shell, "cylinder");
}

TEST(ExactSolid, TorusAgainstItsClosedForm) {
  const Brep b = makeTorus(12, 4, 1e-6);
  const ExactSolid s(b, 0.01);
  const Sdf f = [](const Vec3& p) { return std::hypot(std::hypot(p.x(), p.y()) - 12, p.z()) - 4; };
  expectAgrees(s, f, boxOf(Vec3(-17, -17, -5), Vec3(17, 17, 5)), "torus");
  std::vector<std::pair<Vec3, Vec3>> shell;
  for (int k = 0; k < 60; ++k) {
    const double u = 0.37 * k, v = 1.1 * k;
    const Vec3 c(12 * std::cos(u), 12 * std::sin(u), 0);
    const Vec3 n(std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v));
    shell.emplace_back(c + 4 * n, n);
  }
  expectShell(s, shell, "torus");
}

TEST(ExactSolid, SkinnedFreeformAgainstItsExactSurface) {
  // A loft through three circles of radii 6, 9, 5 at z = 0, 8, 16: inside
  // when within the exact lateral surface's radius at that height (its
  // closest point, and the side of its outward normal), between the caps.
  const std::vector<NurbsCurve> secs{makeCircle(Vec3(0, 0, 0), Vec3::UnitZ(), 6),
                                     makeCircle(Vec3(0, 0, 8), Vec3::UnitZ(), 9),
                                     makeCircle(Vec3(0, 0, 16), Vec3::UnitZ(), 5)};
  const Brep b = skin(secs, 2, 1e-6);
  const ExactSolid s(b, 0.01);
  const BrepFace& lateral = b.faces()[static_cast<std::size_t>(b.findFace("lateral"))];
  const Sdf f = [&](const Vec3& p) {
    const auto cp = lateral.surface.closestPoint(p);
    const double side = (p - cp.point).dot(lateral.outwardNormal(cp.u, cp.v)) > 0 ? 1.0 : -1.0;
    const double dl = side * (p - cp.point).norm();
    const double dz = std::max(-p.z(), p.z() - 16); // caps at z = 0 and 16
    return dz > 0 && dl > 0 ? std::hypot(dz, dl) : std::max(dl, dz);
  };
  // Away from the rim circles, where the two-part distance above is exact.
  expectAgrees(s, f, boxOf(Vec3(-10, -10, 1), Vec3(10, 10, 15)), "skin");
  std::vector<std::pair<Vec3, Vec3>> shell;
  for (int k = 1; k < 40; ++k) {
    const double u = lateral.surface.uStart() + (lateral.surface.uEnd() - lateral.surface.uStart()) * k / 40.0;
    const double v =
        lateral.surface.vStart() + (lateral.surface.vEnd() - lateral.surface.vStart()) * (k % 9 + 0.5) / 9.5;
    shell.emplace_back(lateral.surface.point(u, v), lateral.outwardNormal(u, v));
  }
  expectShell(s, shell, "skin");
}

/// A circle of radius r about (R, 0, 0) in the xz plane revolved about z:
/// a torus, or for r > R a spindle torus whose tube passes through the axis
/// (which makeTorus refuses).
Brep revolvedCircle(double R, double r) {
  const NurbsCurve c = makeCircle(Vec3(R, 0, 0), Vec3::UnitY(), r, Vec3::UnitX());
  return Brep::fromFaces({{makeRevolvedSurface(c, Vec3::Zero(), Vec3::UnitZ(), 2 * M_PI), "lateral", false}}, 1e-6);
}

TEST(ExactSolid, SelfIntersectionDecidedCoarseToFine) {
  // Tori about the z axis (R 5): the tube's inner sides come within
  // 2 (R - r) of each other across the axis. An ordinary torus is settled
  // on a coarse mesh; a hole of 0.1 (r 4.95, closer than twice the coarse
  // meshes' error bounds) is decided on the fine one: no self-intersection;
  // a tube reaching 0.05 past the axis (r 5.05, a spindle torus) meets
  // itself, near the axis.
  EXPECT_FALSE(ExactSolid(revolvedCircle(5, 3), 0.01).selfIntersects());
  EXPECT_FALSE(ExactSolid(revolvedCircle(5, 4.95), 0.01).selfIntersects());
  Vec3 at = Vec3::Constant(1e9);
  const ExactSolid spindle(revolvedCircle(5, 5.05), 0.01);
  EXPECT_TRUE(spindle.selfIntersects(&at));
  EXPECT_LT(std::hypot(at.x(), at.y()), 1.0) << at.transpose();
  // Asked again (solids are cached per feature shape): the same answer, not recomputed.
  Vec3 again = Vec3::Zero();
  EXPECT_TRUE(spindle.selfIntersects(&again));
  EXPECT_EQ(again, at);
}

namespace {
Brep placedAt(const Brep& b, const Vec3& at, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.translate(at);
  T.rotate(R);
  return b.transformed(T);
}
} // namespace

// The pieces a solid falls into after cutters and additions in precedence
// order (CGAL corefinement on the certified tessellations), against what
// the closed forms say: a bar cut through is two pieces, cut to 0.2 of its
// bottom one; a round cutter through it two; a bridge added after the cut
// joins them again, added before the cut it is cut away too.
TEST(ExactSolid, PiecesAfterCuttersAndAdditionsInPrecedenceOrder) {
  const double tol = 0.025;
  const ExactSolid bar(makeBox(Vec3(40, 10, 10), 1e-9), tol);
  const ExactSolid through(placedAt(makeBox(Vec3(2, 20, 20), 1e-9), Vec3(19, -5, -5)), tol);
  const ExactSolid shallow(placedAt(makeBox(Vec3(2, 20, 20), 1e-9), Vec3(19, -5, 0.2)), tol);
  const Eigen::Matrix3d toY = Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitX()).toRotationMatrix();
  const ExactSolid round(placedAt(makeCylinder(6, 20, 1e-9), Vec3(20, -5, 5), toY), tol);
  const ExactSolid bridge(placedAt(makeBox(Vec3(16, 2, 2), 1e-9), Vec3(12, 4, 4)), tol);
  const auto pieces = [&](const std::vector<validity::CsgStep>& steps) {
    const auto p = validity::piecesAfter(bar, steps);
    EXPECT_TRUE(p.has_value());
    EXPECT_EQ(p ? p->ambiguous : -1, 0);
    return p ? p->significant : -1;
  };
  EXPECT_EQ(pieces({}), 1);
  EXPECT_EQ(pieces({{&through, false}}), 2);
  EXPECT_EQ(pieces({{&shallow, false}}), 1);
  EXPECT_EQ(pieces({{&round, false}}), 2);
  EXPECT_EQ(pieces({{&round, false}, {&bridge, true}}), 1);
  EXPECT_EQ(pieces({{&bridge, true}, {&round, false}}), 2);
  const ExactSolid round2(placedAt(makeCylinder(6, 20, 1e-9), Vec3(31, -5, 5), toY), tol);
  EXPECT_EQ(pieces({{&through, false}, {&round2, false}}), 3);
}
