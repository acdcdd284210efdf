#include "semform/nurbs/construction.h"
#include "semform/nurbs/interpolation.h"
#include "semform/nurbs/mesh_io.h"
#include "semform/nurbs/primitives.h"
#include "semform/nurbs/tessellation.h"
#include "test_util.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

using namespace semform::nurbs;
using semform::test::kPi;
using semform::test::nearRel;
using semform::test::throwsInputError;

namespace {
Brep mixedRuled();

std::vector<std::pair<std::string, Brep>> solids() {
  InterpolationOptions o;
  o.closed = true;
  const NurbsCurve outline =
      interpolate({Vec3(0, 0, 0), Vec3(15, -3, 0), Vec3(30, 0, 0), Vec3(30, 20, 0), Vec3(0, 20, 0)}, o);
  return {{"sphere", makeSphere(2.0, 1e-9)},
          {"torus", makeTorus(4.0, 1.0, 1e-9)},
          {"cone", makeCone(2.0, 0.5, 3.0, 1e-9)},
          {"revolved", revolve(NurbsCurve(1, {0, 0, 0.25, 0.5, 0.75, 1, 1},
                                          {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0, 2), Vec3(0, 0, 2), Vec3(0, 0, 0)}),
                               Vec3::Zero(), Vec3::UnitZ(), 360, 1e-9)},
          {"box", makeBox(Vec3(1, 2, 3), 1e-9)},
          {"boss", extrude(outline, Vec3::UnitZ(), 8.0, 5.0, 1e-9)},
          {"ruled rational", mixedRuled()}};
}

/// The side of a boss standing on a freeform: ruled between a polynomial
/// circle (interpolated, weights 1) below and an exact rational one above.
Brep mixedRuled() {
  std::vector<Vec3> ring;
  for (int k = 0; k < 16; ++k)
    ring.push_back(Vec3(8 * std::cos(2 * kPi * k / 16), 8 * std::sin(2 * kPi * k / 16), 0));
  InterpolationOptions o;
  o.closed = true;
  return ruledSolid(interpolate(ring, o), makeCircle(Vec3(0, 0, 10), Vec3::UnitZ(), 8), 1e-6);
}
} // namespace

// A ruling whose end weights differ is a straight line parametrised
// non-affinely: the bound's part from that shrinks only by splitting along
// the ruling (rows). Split across it instead (columns), the lateral face took
// 29 times the columns its circle needs (84 000 triangles for one boss of the
// crowned slab). Within the bound (above), and as many columns as a cylinder.
TEST(Tessellation, ARuledSideBetweenAPolynomialAndARationalCircleIsNotOverRefined) {
  const auto columns = [](const Brep& b) {
    const TriangleMesh m = tessellate(b, {0.025});
    EXPECT_LE(m.errorBound, 0.025);
    const int f = b.findFace("lateral");
    std::set<double> u;
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
      if (m.faceIds[t] == f)
        for (const Vec2& c : m.cornerUV[t])
          u.insert(c.x());
    return u.size();
  };
  const Brep cylinder =
      ruledSolid(makeCircle(Vec3::Zero(), Vec3::UnitZ(), 8), makeCircle(Vec3(0, 0, 10), Vec3::UnitZ(), 8), 1e-6);
  const std::size_t mixed = columns(mixedRuled()), plain = columns(cylinder);
  EXPECT_GT(plain, 8u);
  EXPECT_LE(mixed, 2 * plain) << "mixed " << mixed << ", cylinder " << plain;
}

// Cells over the tolerance are split into the number of parts their bound
// predicts (it falls with the square of a cell's size), so a cylinder's
// circle gets few more chords than the fewest that meet the tolerance:
// n_min = π / acos(1 − tol / r) (chords of a circle deviate by r(1 − cos(π/n))),
// where halving gave up to twice that. Caps and side agree along the circle,
// the mesh stays within the tolerance and watertight.
TEST(Tessellation, ACylindersCircleGetsCloseToTheFewestChordsTheToleranceAllows) {
  for (const auto& [r, tol] : {std::pair{5.0, 5e-4}, std::pair{1.0, 1e-3}, std::pair{20.0, 1e-3}}) {
    const Brep b = makeCylinder(r, 2 * r, 1e-9);
    const TriangleMesh m = tessellate(b, {tol});
    EXPECT_LE(m.errorBound, tol);
    std::string why;
    EXPECT_TRUE(isClosedManifold(m, &why)) << why;
    std::set<std::pair<double, double>> rim; // the distinct mesh vertices on the bottom circle
    for (const Vec3& v : m.vertices)
      if (std::abs(v.z()) < 1e-9 && std::abs(v.head<2>().norm() - r) < 1e-9)
        rim.insert({v.x(), v.y()});
    const double fewest = kPi / std::acos(1 - tol / r);
    EXPECT_GE(static_cast<double>(rim.size()), fewest) << "r " << r;
    EXPECT_LE(static_cast<double>(rim.size()), 1.75 * fewest) << "r " << r << ": " << rim.size() << " chords";
  }
}

TEST(Tessellation, WatertightWithCertifiedBound) {
  for (const auto& [name, b] : solids()) {
    for (double tol : {0.05, 0.005}) {
      const TriangleMesh m = tessellate(b, {tol});
      std::string why;
      EXPECT_TRUE(isClosedManifold(m, &why)) << name << ": " << why;
      EXPECT_LE(m.errorBound, tol) << name;
      ASSERT_EQ(m.faceIds.size(), m.triangles.size());
      // Volume and area of the mesh converge to the exact ones within what
      // the bound allows (|ΔV| <= area · bound, plus second-order slack).
      EXPECT_NEAR(meshVolume(m), b.volume(), 2 * b.area() * m.errorBound + 1e-9) << name;
    }
  }
}

TEST(Tessellation, DenseSamplingStaysWithinTheBound) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> U01(0, 1);
  for (const auto& [name, b] : solids()) {
    const TriangleMesh m = tessellate(b, {0.02});
    for (std::size_t f = 0; f < b.faces().size(); ++f) {
      const NurbsSurface& S = b.faces()[f].surface;
      for (int k = 0; k < 150; ++k) {
        const double u = S.uStart() + U01(rng) * (S.uEnd() - S.uStart());
        const double v = S.vStart() + U01(rng) * (S.vEnd() - S.vStart());
        Vec3 d[4];
        S.derivatives(u, v, 1, d);
        if (d[2].cross(d[1]).norm() < 1e-9)
          continue; // collapsed part: not on the boundary
        EXPECT_LE(distanceToMesh(m, S.point(u, v)), m.errorBound + 1e-12) << name << " face " << f;
      }
    }
    // And the other way: mesh points (triangle centroids) lie near the surface.
    for (std::size_t t = 0; t < m.triangles.size(); t += 7) {
      Vec3 c = Vec3::Zero();
      for (int k = 0; k < 3; ++k)
        c += m.vertices[static_cast<std::size_t>(m.triangles[t][static_cast<std::size_t>(k)])] / 3.0;
      const auto cp = b.faces()[static_cast<std::size_t>(m.faceIds[t])].surface.closestPoint(c);
      EXPECT_LE(cp.distance, m.errorBound + 1e-9) << name;
    }
  }
}

// Each triangle's own bound (its parameter cell's) holds over it: the
// surface at the parameters of points across the triangle lies within it of
// the triangle's point there (on planar cells, whose bound is geometric, of
// the cell's two triangles). The grids split whole rows and columns, so
// most cells end well inside the tolerance: on a freeform boss the
// triangles' bounds average well below the mesh's (the exact overlap tier
// sums them).
TEST(Tessellation, EachTrianglesBoundHoldsOverIt) {
  const double bary[4][3] = {{1.0 / 3, 1.0 / 3, 1.0 / 3}, {0.6, 0.2, 0.2}, {0.2, 0.6, 0.2}, {0.1, 0.3, 0.6}};
  for (const auto& [name, b] : solids()) {
    const TriangleMesh m = tessellate(b, {0.02});
    ASSERT_EQ(m.triangleBounds.size(), m.triangles.size()) << name;
    double sum = 0;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const double e = m.triangleBounds[t];
      sum += e;
      EXPECT_LE(e, m.errorBound * (1 + 1e-6)) << name;
      if (t % 3 != 0)
        continue;
      const BrepFace& face = b.faces()[static_cast<std::size_t>(m.faceIds[t])];
      // The cell's triangles: t and its neighbours in the list on the same face.
      TriangleMesh cell;
      cell.vertices = m.vertices;
      for (std::size_t k = t > 0 ? t - 1 : 0; k <= t + 1 && k < m.triangles.size(); ++k)
        if (m.faceIds[k] == m.faceIds[t])
          cell.triangles.push_back(m.triangles[k]);
      for (const auto& w : bary) {
        Vec2 uv = Vec2::Zero();
        Vec3 p = Vec3::Zero();
        for (std::size_t k = 0; k < 3; ++k) {
          uv += w[k] * m.cornerUV[t][k];
          p += w[k] * m.vertices[static_cast<std::size_t>(m.triangles[t][k])];
        }
        const Vec3 x = face.surface.point(uv.x(), uv.y());
        if ((x - p).norm() > e + 1e-12) {
          EXPECT_LE(distanceToMesh(cell, x), e + 1e-12) << name << " triangle " << t;
        }
      }
    }
    if (name == "boss") {
      EXPECT_LT(sum / static_cast<double>(m.triangles.size()), 0.8 * m.errorBound) << name;
    }
  }
}

// Fine regions (the exact overlap tier's contact meshes): fine where asked,
// coarse elsewhere, still closed, and the fine bound holds at every surface
// point inside the region.
TEST(Tessellation, FineRegionsAreRefinedOnlyWhereAsked) {
  std::mt19937 rng(26);
  std::uniform_real_distribution<double> U01(0, 1);
  for (const auto& [name, b] : solids()) {
    const Box3 box = b.controlBounds();
    Box3 region; // a slab across one end of the solid, a fifth of its length along x
    region.lo = box.lo - Vec3::Constant(1);
    region.hi = box.hi + Vec3::Constant(1);
    region.hi.x() = box.lo.x() + 0.2 * (box.hi.x() - box.lo.x());
    const double fine = 0.0005, coarse = 0.02;
    TessellationOptions o;
    o.tolerance = fine;
    o.coarseTolerance = coarse;
    o.fineRegions = {region};
    const TriangleMesh m = tessellate(b, o);
    const TriangleMesh all = tessellate(b, {fine});
    std::string why;
    EXPECT_TRUE(isClosedManifold(m, &why)) << name << ": " << why;
    EXPECT_LE(m.regionErrorBound, fine) << name;
    EXPECT_LE(m.errorBound, coarse) << name;
    EXPECT_EQ(all.regionErrorBound, all.errorBound) << name << ": no regions, one bound";
    if (name != "box") { // a box's planar faces need no refinement anywhere
      EXPECT_LT(m.triangles.size(), all.triangles.size()) << name;
    }
    EXPECT_NEAR(meshVolume(m), b.volume(), 2 * b.area() * m.errorBound + 1e-9) << name;
    // Surface points in the region are within the fine bound of the mesh.
    int inside = 0;
    for (std::size_t f = 0; f < b.faces().size(); ++f) {
      const NurbsSurface& S = b.faces()[f].surface;
      for (int k = 0; k < 200; ++k) {
        const double u = S.uStart() + U01(rng) * (S.uEnd() - S.uStart());
        const double v = S.vStart() + U01(rng) * (S.vEnd() - S.vStart());
        Vec3 d[4];
        S.derivatives(u, v, 1, d);
        const Vec3 p = S.point(u, v);
        if (d[2].cross(d[1]).norm() < 1e-9 || !region.contains(p))
          continue;
        ++inside;
        EXPECT_LE(distanceToMesh(m, p), m.regionErrorBound + 1e-12) << name << " face " << f;
      }
    }
    EXPECT_GT(inside, 0) << name << ": the region holds part of the surface";
  }
  // A region meeting nothing: coarse everywhere, the same mesh as at the coarse tolerance.
  TessellationOptions o;
  o.tolerance = 0.0005;
  o.coarseTolerance = 0.02;
  Box3 far;
  far.lo = Vec3::Constant(100);
  far.hi = Vec3::Constant(101);
  o.fineRegions = {far};
  const Brep sphere = makeSphere(2.0, 1e-9);
  EXPECT_EQ(tessellate(sphere, o).triangles.size(), tessellate(sphere, {0.02}).triangles.size());
}

TEST(Tessellation, InsideTestAndRayHits) {
  const double r = 2.0;
  const Brep s = makeSphere(r, 1e-9);
  const TriangleMesh m = tessellate(s, {0.01});
  EXPECT_NEAR(windingNumber(m, Vec3(0.3, -0.2, 0.1)), 1.0, 1e-9);
  EXPECT_NEAR(windingNumber(m, Vec3(5, 0, 0)), 0.0, 1e-9);
  EXPECT_TRUE(containsPoint(m, Vec3(0, 0, 1.9)));
  EXPECT_FALSE(containsPoint(m, Vec3(0, 0, 2.1)));
  std::mt19937 rng(8);
  std::normal_distribution<double> N(0, 1);
  for (int i = 0; i < 50; ++i) {
    const Vec3 dir = Vec3(N(rng), N(rng), N(rng)).normalized();
    const Vec3 origin = -10 * dir + Vec3(0.1, 0.05, 0);
    const auto hit = intersectRay(s, m, origin, dir);
    ASSERT_TRUE(hit.has_value());
    EXPECT_TRUE(hit->refined);
    EXPECT_NEAR(hit->point.norm(), r, 1e-10);
  }
  EXPECT_FALSE(intersectRay(s, m, Vec3(10, 10, 10), Vec3(1, 0, 0)).has_value());
  EXPECT_TRUE(throwsInputError([&] { intersectRay(s, m, Vec3::Zero(), Vec3::Zero()); }, "direction"));
  EXPECT_TRUE(throwsInputError([&] { tessellate(s, {0.0}); }, "tolerance"));
}

TEST(Tessellation, MeshFilesAreWrittenAtomically) {
  const TriangleMesh m = tessellate(makeBox(Vec3(1, 1, 1), 1e-9), {0.1});
  const auto dir = std::filesystem::temp_directory_path() / "semform_mesh_test";
  std::filesystem::create_directories(dir);
  for (const char* name : {"box.obj", "box.ply", "box.stl"}) {
    const auto path = (dir / name).string();
    writeMesh(path, m);
    EXPECT_GT(std::filesystem::file_size(path), 100u) << name;
  }
  std::ifstream ply((dir / "box.ply").string());
  std::string line;
  std::getline(ply, line);
  EXPECT_EQ(line, "ply");
  EXPECT_TRUE(throwsInputError([&] { writeMesh((dir / "box.xyz").string(), m); }, "box.xyz", "unknown mesh format"));
  EXPECT_TRUE(
      throwsInputError([&] { writeMesh("/nonexistent-dir/x.obj", m); }, "/nonexistent-dir/x.obj", "cannot create"));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << "leftover temporary " << e.path();
  std::filesystem::remove_all(dir);
}
