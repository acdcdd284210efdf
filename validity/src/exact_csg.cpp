// Booleans on the exact tier's certified tessellations (CGAL's
// Polygon_mesh_processing corefinement): a translation unit of its own, as
// the corefinement templates are the heaviest CGAL code semform compiles.
// CGAL's corefinement is used rather than a hand-written mesh boolean: its
// predicates are exact and it handles coplanar and touching triangles.

#include "exact_solid_impl.h"

#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <algorithm>
#include <cmath>
#include <map>

namespace semform::validity {

namespace {
using cgal::Mesh;
using cgal::Point;
namespace PMP = CGAL::Polygon_mesh_processing;

/// The solid's CGAL mesh (built with it), to be consumed by a boolean; null
/// when the tessellation is not a closed manifold (the booleans need meshes
/// that bound a volume).
std::optional<Mesh> meshOf(const ExactSolid::Impl& m) {
  if (!m.side)
    return std::nullopt;
  return m.mesh;
}
} // namespace

std::optional<CsgPieces> piecesAfter(const ExactSolid& base, const std::vector<CsgStep>& steps) {
  if (base.selfIntersects())
    return std::nullopt;
  const std::optional<Mesh> baseMesh = meshOf(*base.impl_);
  if (!baseMesh)
    return std::nullopt;
  std::optional<Mesh> result = baseMesh;
  double e = base.errorBound();
  try {
    for (const CsgStep& s : steps) {
      if (s.solid->selfIntersects())
        return std::nullopt;
      std::optional<Mesh> tool = meshOf(*s.solid->impl_);
      if (!tool)
        return std::nullopt;
      e = std::max(e, s.solid->errorBound());
      const auto np = PMP::parameters::throw_on_self_intersection(true);
      bool ok = false;
      if (!s.additive) {
        ok = PMP::corefine_and_compute_difference(*result, *tool, *result, np, np);
      } else {
        // Only its part inside the base is the base's material again.
        Mesh within = *baseMesh, part;
        ok = PMP::corefine_and_compute_intersection(*tool, within, part, np, np) &&
             PMP::corefine_and_compute_union(*result, part, *result, np, np);
      }
      if (!ok)
        return std::nullopt; // the result would not be a closed manifold
    }
  } catch (const PMP::Corefinement::Self_intersection_exception&) {
    return std::nullopt;
  }
  // Pieces: surface components by signed volume (a cavity's shell is
  // negative) and area, by the divergence theorem about the box centre.
  auto comp = result->add_property_map<Mesh::Face_index, std::size_t>("f:piece", 0).first;
  const std::size_t n = PMP::connected_components(*result, comp);
  std::vector<double> volume(n, 0.0), area(n, 0.0);
  const CGAL::Bbox_3 bb = CGAL::Polygon_mesh_processing::bbox(*result);
  const Vec3 c(0.5 * (bb.xmin() + bb.xmax()), 0.5 * (bb.ymin() + bb.ymax()), 0.5 * (bb.zmin() + bb.zmax()));
  for (const auto f : result->faces()) {
    std::array<Vec3, 3> p;
    int k = 0;
    for (const auto vtx : CGAL::vertices_around_face(result->halfedge(f), *result)) {
      const Point& q = result->point(vtx);
      p[static_cast<std::size_t>(k++)] = Vec3(q.x(), q.y(), q.z()) - c;
    }
    volume[comp[f]] += p[0].dot(p[1].cross(p[2])) / 6.0;
    area[comp[f]] += 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
  }
  CsgPieces out;
  for (std::size_t k = 0; k < n; ++k) {
    if (!(volume[k] > 0))
      continue;
    if (2 * volume[k] / area[k] > 2 * e)
      ++out.significant;
    else
      ++out.ambiguous;
  }
  return out;
}

} // namespace semform::validity
