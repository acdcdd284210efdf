// The one translation unit that includes CGAL.

#include "exact_solid.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <cmath>
#include <optional>

namespace semform::validity {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
using Side = CGAL::Side_of_triangle_mesh<Mesh, K, CGAL::Default, Tree>;
} // namespace

struct ExactSolid::Impl {
  nurbs::Brep brep;
  nurbs::TriangleMesh tri;
  Mesh mesh;
  std::vector<int> faceOf; ///< B-rep face per CGAL face index
  std::optional<Tree> tree;
  std::optional<Side> side; ///< null when the mesh is not a closed manifold
  nurbs::Box3 bounds;
};

ExactSolid::ExactSolid(const nurbs::Brep& brep, double tolerance) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.brep = brep;
  m.tri = nurbs::tessellate(brep, {tolerance});
  std::vector<Mesh::Vertex_index> v;
  for (const auto& p : m.tri.vertices) {
    v.push_back(m.mesh.add_vertex(Point(p.x(), p.y(), p.z())));
    m.bounds.extend(p);
  }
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
  if (!m.tree->do_intersect(
          CGAL::Bbox_3(p.x() - band, p.y() - band, p.z() - band, p.x() + band, p.y() + band, p.z() + band)))
    return (*m.side)(q) == CGAL::ON_BOUNDED_SIDE;
  const auto [closest, face] = m.tree->closest_point_and_primitive(q);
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

bool ExactSolid::selfIntersects(Vec3* where) const {
  const Impl& m = *impl_;
  if (!m.tree)
    return false; // no closed manifold mesh to test (the B-rep check reported it)
  namespace PMP = CGAL::Polygon_mesh_processing;
  if (!PMP::does_self_intersect(m.mesh))
    return false;
  if (where) {
    std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
    PMP::self_intersections(faces(m.mesh), m.mesh, std::back_inserter(pairs));
    if (!pairs.empty()) {
      Vec3 c = Vec3::Zero();
      for (auto v : vertices_around_face(m.mesh.halfedge(pairs[0].first), m.mesh)) {
        const Point& p = m.mesh.point(v);
        c += Vec3(p.x(), p.y(), p.z()) / 3.0;
      }
      *where = c;
    }
  }
  return true;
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
