// The exact solids: membership, distances, self-intersection (CGAL; the
// booleans are in exact_csg.cpp).

#include "exact_solid_impl.h"

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/box_intersection_d.h>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>

namespace semform::validity {

using cgal::K;
using cgal::Mesh;
using cgal::Point;
using cgal::Primitive;

ExactSolid::ExactSolid(const nurbs::Brep& brep, double tolerance) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.brep = brep;
  m.tolerance = tolerance;
  m.tri = nurbs::tessellate(brep, {tolerance});
  std::vector<Mesh::Vertex_index> v;
  for (const auto& p : m.tri.vertices) {
    v.push_back(m.mesh.add_vertex(Point(p.x(), p.y(), p.z())));
    m.bounds.extend(p);
  }
  if (const double area = nurbs::meshArea(m.tri); area > 0)
    m.meanThickness = 2 * std::abs(nurbs::meshVolume(m.tri)) / area;
  m.bounds.lo -= Vec3::Constant(m.tri.errorBound);
  m.bounds.hi += Vec3::Constant(m.tri.errorBound);
  bool manifold = nurbs::isClosedManifold(m.tri);
  for (std::size_t t = 0; t < m.tri.triangles.size() && manifold; ++t) {
    const auto& tr = m.tri.triangles[t];
    const auto f = m.mesh.add_face(v[static_cast<std::size_t>(tr[0])], v[static_cast<std::size_t>(tr[1])],
                                   v[static_cast<std::size_t>(tr[2])]);
    if (f == Mesh::null_face())
      manifold = false;
    else
      m.faceOf.push_back(m.tri.faceIds[t]);
  }
  if (!manifold)
    return; // windingNumber on the mesh decides instead (slower, still certified away from the surface)
  m.tree.emplace(faces(m.mesh).first, faces(m.mesh).second, m.mesh);
  m.tree->build();
  m.tree->accelerate_distance_queries();
  m.side.emplace(*m.tree);
  // Build everything lazy now, so that concurrent queries only read.
  (void)m.tree->squared_distance(Point(0, 0, 0));
  (void)(*m.side)(Point(0, 0, 0));
}

ExactSolid::~ExactSolid() = default;

double ExactSolid::distance(const Vec3& p) const {
  const Impl& m = *impl_;
  if (!m.tree)
    return nurbs::distanceToMesh(m.tri, p);
  return std::sqrt(m.tree->squared_distance(Point(p.x(), p.y(), p.z())));
}

bool ExactSolid::near(const Vec3& p, double r) const {
  const Impl& m = *impl_;
  const nurbs::Box3& b = m.bounds;
  if ((p.array() < b.lo.array() - r).any() || (p.array() > b.hi.array() + r).any())
    return false;
  if (!m.tree)
    return nurbs::distanceToMesh(m.tri, p) <= r;
  // A box query stops at the first triangle it meets (a distance query
  // must find the closest one): the cube holds the ball of radius r.
  return m.tree->do_intersect(CGAL::Bbox_3(p.x() - r, p.y() - r, p.z() - r, p.x() + r, p.y() + r, p.z() + r));
}

bool ExactSolid::contains(const Vec3& p) const {
  const Impl& m = *impl_;
  const nurbs::Box3& b = m.bounds;
  if ((p.array() < b.lo.array()).any() || (p.array() > b.hi.array()).any())
    return false;
  if (!m.tree)
    return nurbs::containsPoint(m.tri, p);
  const Point q(p.x(), p.y(), p.z());
  // Far from the mesh (no triangle in the cube around the error band, a
  // query that stops at the first hit), the mesh's side decides; only near
  // it is the closest point needed.
  const double band = 2 * m.tri.errorBound + 1e-12;
  const auto hit = m.tree->any_intersected_primitive(
      CGAL::Bbox_3(p.x() - band, p.y() - band, p.z() - band, p.x() + band, p.y() + band, p.z() + band));
  if (!hit)
    return (*m.side)(q) == CGAL::ON_BOUNDED_SIDE;
  // The closest point, searched from a hint within the band (the triangle
  // the box met): the search then only opens nodes that near, where one
  // from CGAL's own hint opened dozens of a rod's long side strips.
  const auto& ht = m.tri.triangles[static_cast<std::size_t>(hit->idx())];
  const auto corner = [&](int k) {
    const Vec3& v = m.tri.vertices[static_cast<std::size_t>(ht[static_cast<std::size_t>(k)])];
    return Point(v.x(), v.y(), v.z());
  };
  const Point hint = K().construct_projected_point_3_object()(K::Triangle_3(corner(0), corner(1), corner(2)), q);
  const auto [closest, face] = m.tree->closest_point_and_primitive(q, std::make_pair(hint, *hit));
  const double d = std::sqrt(CGAL::squared_distance(q, closest));
  if (d > band)
    return (*m.side)(q) == CGAL::ON_BOUNDED_SIDE;
  // Within the tessellation's error band: ask the exact face, from the
  // parameters of the mesh's closest point (barycentric in its triangle's
  // corner parameters) — within the error bound of the exact closest point,
  // so Newton needs no global search.
  const auto t = static_cast<std::size_t>(face.idx());
  const auto& bf = m.brep.faces()[static_cast<std::size_t>(m.faceOf[t])];
  const auto& tr = m.tri.triangles[t];
  const Vec3 v0 = m.tri.vertices[static_cast<std::size_t>(tr[0])], v1 = m.tri.vertices[static_cast<std::size_t>(tr[1])],
             v2 = m.tri.vertices[static_cast<std::size_t>(tr[2])];
  const Vec3 x(closest.x(), closest.y(), closest.z());
  const Vec3 n = (v1 - v0).cross(v2 - v0);
  const double n2 = n.squaredNorm();
  const double w1 = n2 > 0 ? (x - v0).cross(v2 - v0).dot(n) / n2 : 0;
  const double w2 = n2 > 0 ? (v1 - v0).cross(x - v0).dot(n) / n2 : 0;
  const auto& uv = m.tri.cornerUV[t];
  const nurbs::Vec2 start = (1 - w1 - w2) * uv[0] + w1 * uv[1] + w2 * uv[2];
  const auto cp = bf.surface.closestPointFrom(p, start.x(), start.y());
  return (p - cp.point).dot(bf.outwardNormal(cp.u, cp.v)) < 0;
}

namespace {

/// Whether two triangles of `mesh` that share no vertex come within `gap`
/// of each other, or two that share one fold onto each other (normals more
/// than 120° apart): the places where the surface the mesh stands for may
/// meet itself. CGAL's box intersection finds the candidate pairs (boxes
/// grown by gap / 2), its exact-predicate triangle distance decides them.
bool nearMiss(const nurbs::Brep& brep, const nurbs::TriangleMesh& mesh, double gap) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::size_t, CGAL::Box_intersection_d::ID_EXPLICIT>;
  const auto vertex = [&](std::size_t t, int k) {
    return mesh.vertices[static_cast<std::size_t>(mesh.triangles[t][static_cast<std::size_t>(k)])];
  };
  std::vector<Box> boxes;
  boxes.reserve(mesh.triangles.size());
  const double g = 0.5 * gap;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    nurbs::Box3 b;
    for (int k = 0; k < 3; ++k)
      b.extend(vertex(t, k));
    boxes.emplace_back(CGAL::Bbox_3(b.lo.x() - g, b.lo.y() - g, b.lo.z() - g, b.hi.x() + g, b.hi.y() + g, b.hi.z() + g),
                       t);
  }
  bool found = false;
  const auto triangle = [&](std::size_t t) {
    const auto pt = [&](int k) {
      const Vec3 p = vertex(t, k);
      return Point(p.x(), p.y(), p.z());
    };
    return K::Triangle_3(pt(0), pt(1), pt(2));
  };
  // Per triangle: its parameter box and the map from parameter steps to
  // world steps (the triangle's own affine map, J = E U^-1).
  struct Chart {
    nurbs::Vec2 lo, hi;
    Eigen::Matrix<double, 3, 2> J = Eigen::Matrix<double, 3, 2>::Zero();
  };
  std::vector<Chart> chart(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& uv = mesh.cornerUV[t];
    Chart& c = chart[t];
    c.lo = uv[0].cwiseMin(uv[1]).cwiseMin(uv[2]);
    c.hi = uv[0].cwiseMax(uv[1]).cwiseMax(uv[2]);
    Eigen::Matrix2d U;
    U.col(0) = uv[1] - uv[0];
    U.col(1) = uv[2] - uv[0];
    Eigen::Matrix<double, 3, 2> E;
    E.col(0) = vertex(t, 1) - vertex(t, 0);
    E.col(1) = vertex(t, 2) - vertex(t, 0);
    if (std::abs(U.determinant()) > 0)
      c.J = E * U.inverse();
  }
  // Per triangle: how far along the surface it lies from each side of its
  // face's parameter domain (VMin, UMax, VMax, UMin).
  std::vector<std::array<double, 4>> toSide(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& srf = brep.faces()[static_cast<std::size_t>(mesh.faceIds[t])].surface;
    const Chart& c = chart[t];
    toSide[t] = {
        (c.J * nurbs::Vec2(0, c.lo.y() - srf.vStart())).norm(), (c.J * nurbs::Vec2(srf.uEnd() - c.hi.x(), 0)).norm(),
        (c.J * nurbs::Vec2(0, srf.vEnd() - c.hi.y())).norm(), (c.J * nurbs::Vec2(c.lo.x() - srf.uStart(), 0)).norm()};
  }
  // Two triangles a short way apart along the surface (within
  // `surfaceNear`) are neighbours on it, not distant parts of it meeting:
  // on one face, their parameter gap mapped by either triangle's map; on
  // two faces (or across a seam), through the B-rep edge joining them. A
  // surface that turns through a half turn within that length has a
  // curvature radius below the gap, which the curvature limits judge.
  const double surfaceNear = 4 * gap;
  const auto neighbours = [&](std::size_t s, std::size_t t) {
    const int fs = mesh.faceIds[s], ft = mesh.faceIds[t];
    if (fs == ft) {
      const nurbs::Vec2 d = (chart[s].lo - chart[t].hi).cwiseMax(chart[t].lo - chart[s].hi).cwiseMax(0.0);
      if (std::max((chart[s].J * d).norm(), (chart[t].J * d).norm()) <= surfaceNear)
        return true;
    }
    for (const auto& e : brep.edges()) {
      const auto side0 = static_cast<std::size_t>(e.side0), side1 = static_cast<std::size_t>(e.side1);
      if ((e.face0 == fs && e.face1 == ft && toSide[s][side0] + toSide[t][side1] <= surfaceNear) ||
          (e.face0 == ft && e.face1 == fs && toSide[t][side0] + toSide[s][side1] <= surfaceNear))
        return true;
    }
    return false;
  };
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const Box& a, const Box& b) {
    if (found)
      return; // CGAL's scan cannot be stopped; the rest is only box tests
    const std::size_t s = a.info(), t = b.info();
    int shared = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        shared += mesh.triangles[s][static_cast<std::size_t>(i)] == mesh.triangles[t][static_cast<std::size_t>(j)];
    if (shared > 0) {
      const Vec3 ns = (vertex(s, 1) - vertex(s, 0)).cross(vertex(s, 2) - vertex(s, 0));
      const Vec3 nt = (vertex(t, 1) - vertex(t, 0)).cross(vertex(t, 2) - vertex(t, 0));
      found = ns.dot(nt) < -0.5 * ns.norm() * nt.norm();
      return;
    }
    found = !neighbours(s, t) && CGAL::squared_distance(triangle(s), triangle(t)) <= gap * gap;
  });
  return found;
}

} // namespace

bool ExactSolid::selfIntersects(Vec3* where) const {
  Impl& m = *impl_;
  std::call_once(m.selfOnce, [&] { m.self = findSelfIntersection(); });
  if (m.self && where)
    *where = *m.self;
  return m.self.has_value();
}

std::optional<Vec3> ExactSolid::findSelfIntersection() const {
  const Impl& m = *impl_;
  if (!m.tree)
    return std::nullopt; // no closed manifold mesh to test (the B-rep check reported it)
  // Coarse to fine, at the resolution the geometry needs. Every point S(u, v)
  // of a face lies within a tessellation's error bound e of its mesh at the
  // same parameters; two parts of the B-rep that meet bring their triangles
  // within 2e of each other. So a coarse certified mesh with no two
  // triangles that share no vertex within 2e (and no folded pair) certifies
  // the B-rep free of self-intersection; otherwise a finer one decides, down
  // to the exact tier's mesh, tested as before (CGAL's exact self-intersection
  // test). Folds smaller than a coarse cell are not seen at that level; the
  // curvature limits are what catches a surface that turns that sharply.
  for (const double coarser : {16.0, 4.0}) {
    const nurbs::TriangleMesh c = nurbs::tessellate(m.brep, {coarser * m.tolerance});
    if (c.triangles.size() >= m.tri.triangles.size() / 2 || !nurbs::isClosedManifold(c))
      break; // no cheaper than the exact tier's own mesh
    if (!nearMiss(m.brep, c, 2 * c.errorBound))
      return std::nullopt;
  }
  namespace PMP = CGAL::Polygon_mesh_processing;
  if (!PMP::does_self_intersect(m.mesh))
    return std::nullopt;
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(faces(m.mesh), m.mesh, std::back_inserter(pairs));
  Vec3 c = Vec3::Zero();
  if (!pairs.empty())
    for (auto v : vertices_around_face(m.mesh.halfedge(pairs[0].first), m.mesh)) {
      const Point& p = m.mesh.point(v);
      c += Vec3(p.x(), p.y(), p.z()) / 3.0;
    }
  return c;
}

bool ExactSolid::crossesSheets(const nurbs::Box3& box, const Vec3& p, const Vec3& n, double offset, double slack,
                               double alongside) const {
  const Impl& m = *impl_;
  if (!box.meets(m.bounds))
    return false;
  slack += m.tri.errorBound;
  static const double parallel = std::cos(10 * std::acos(-1.0) / 180); // within 10°
  const auto crosses = [&](std::size_t t) {
    const auto& tr = m.tri.triangles[t];
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    Vec3 v[3];
    for (int k = 0; k < 3; ++k) {
      v[k] = m.tri.vertices[static_cast<std::size_t>(tr[static_cast<std::size_t>(k)])];
      const double s = (v[k] - p).dot(n);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
    if (std::max(hi, -lo) <= alongside) {
      // Alongside the plane within `alongside` and about parallel to it (within 10°).
      const Vec3 nt = (v[1] - v[0]).cross(v[2] - v[0]);
      if (std::abs(nt.dot(n)) >= parallel * nt.norm())
        return false;
    }
    return (lo <= offset + slack && hi >= offset - slack) || (lo <= -offset + slack && hi >= -offset - slack);
  };
  if (!m.tree) {
    // No AABB tree (not a closed manifold): every triangle whose box meets the query's.
    for (std::size_t t = 0; t < m.tri.triangles.size(); ++t) {
      nurbs::Box3 tb;
      for (int k = 0; k < 3; ++k)
        tb.extend(m.tri.vertices[static_cast<std::size_t>(m.tri.triangles[t][k])]);
      if (tb.meets(box) && crosses(t))
        return true;
    }
    return false;
  }
  thread_local std::vector<Primitive::Id> hits;
  hits.clear();
  m.tree->all_intersected_primitives(
      CGAL::Bbox_3(box.lo.x(), box.lo.y(), box.lo.z(), box.hi.x(), box.hi.y(), box.hi.z()), std::back_inserter(hits));
  for (const auto& f : hits)
    if (crosses(static_cast<std::size_t>(f.idx())))
      return true;
  return false;
}

double ExactSolid::meanThickness() const {
  return impl_->meanThickness;
}
double ExactSolid::errorBound() const {
  return impl_->tri.errorBound;
}
const nurbs::Brep& ExactSolid::brep() const {
  return impl_->brep;
}
const nurbs::TriangleMesh& ExactSolid::mesh() const {
  return impl_->tri;
}
const nurbs::Box3& ExactSolid::bounds() const {
  return impl_->bounds;
}

} // namespace semform::validity
