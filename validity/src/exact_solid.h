#pragma once

// Internal: exact point membership for one feature's solid (CGAL inside,
// kept out of this header).

#include "semform/nurbs/brep.h"
#include "semform/nurbs/tessellation.h"

#include <memory>

namespace semform::validity {

using nurbs::Vec3;

/// A feature's exact B-rep with a certified tessellation and CGAL's AABB
/// tree over it. Membership is decided by CGAL's exact-predicate
/// `Side_of_triangle_mesh` where the point is farther from the mesh than
/// twice the tessellation's certified error bound (the mesh and the NURBS
/// solid then agree), and on the NURBS faces themselves closer in (closest
/// point on the exact face, side of its outward normal). Thread-safe.
class ExactSolid {
public:
  /// Tessellates `brep` with error bound `tolerance` (model units).
  ExactSolid(const nurbs::Brep& brep, double tolerance);
  ~ExactSolid();

  /// Whether p lies inside the solid.
  bool contains(const Vec3& p) const;
  /// Distance from p to the solid's surface (through the tessellation, so
  /// within errorBound() of the exact distance).
  double distance(const Vec3& p) const;
  /// Whether the tessellation passes within the cube of half-side r
  /// around p (so within r·√3 of p; every point within r is caught):
  /// cheaper than distance() when only nearness matters.
  bool near(const Vec3& p, double r) const;
  /// Whether the tessellation intersects itself (CGAL's exact
  /// self-intersection test over non-adjacent triangles); `where` gets a
  /// point of the first intersecting pair found.
  bool selfIntersects(Vec3* where = nullptr) const;
  double errorBound() const;
  const nurbs::Brep& brep() const;
  const nurbs::TriangleMesh& mesh() const;
  /// Bounding box of the tessellation, grown by its error bound.
  const nurbs::Box3& bounds() const;

  struct Impl;

private:
  std::unique_ptr<Impl> impl_;
};

} // namespace semform::validity
